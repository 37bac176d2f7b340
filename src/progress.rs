//! The progress bar of a run, and an estimate of the time left that stays honest when the
//! timestep changes.
//!
//! The bar's own estimate assumes the progress rate since the start; a run whose dt drops 100x
//! midway (a blast reaching dense gas, a cloud collapsing) would show an ETA 100x too short. Here
//! the rate is measured over the last [`ETA_WINDOW_S`] seconds of wall time: the ETA is
//! (1 - f) / (df/dt_wall), f the fraction done (simulated time over t_end, or steps over the
//! step limit, whichever is further).

use std::collections::VecDeque;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use crate::driver::Observer;
use crate::frame::Frame;
use crate::solver::Sim;

/// Wall-clock seconds over which the progress rate is measured.
pub const ETA_WINDOW_S: f64 = 10.0;

/// Samples closer together than this (seconds) are not kept (a fast run steps every millisecond).
const SAMPLE_SPACING_S: f64 = 0.05;

/// Positions of the bar (its resolution).
const BAR_LENGTH: u64 = 1000;

/// The estimate of the time left from the progress over a recent window of wall time.
#[derive(Debug, Clone, Default)]
pub struct Eta {
    /// (wall seconds, fraction done), oldest first, spanning at most the window.
    samples: VecDeque<(f64, f64)>,
}

impl Eta {
    /// Records that `fraction` (0 to 1) of the run was done at `wall_s` seconds, and returns the
    /// estimated seconds left; `None` until the window holds two samples with progress between them.
    pub fn sample(&mut self, wall_s: f64, fraction: f64) -> Option<f64> {
        let keep = self.samples.back().is_none_or(|&(w, _)| wall_s - w >= SAMPLE_SPACING_S);
        if keep {
            self.samples.push_back((wall_s, fraction));
        }
        // keep one sample older than the window, so the rate always spans a full window
        while self.samples.len() > 2 && self.samples.get(1).is_some_and(|&(w, _)| wall_s - w >= ETA_WINDOW_S) {
            self.samples.pop_front();
        }
        let &(w0, f0) = self.samples.front()?;
        let (dw, df) = (wall_s - w0, fraction - f0);
        (dw > 0.0 && df > 0.0).then(|| (1.0 - fraction).max(0.0) * dw / df)
    }
}

/// A duration in seconds for the bar: `42s`, `3m 20s`, `2h 05m`, `3.5 days`, `more than a year`.
pub fn format_seconds(s: f64) -> String {
    if !s.is_finite() || s >= 365.0 * 86_400.0 {
        return "more than a year".to_owned();
    }
    let whole = s.max(0.0).round() as u64;
    match whole {
        0..60 => format!("{whole}s"),
        60..3600 => format!("{}m {:02}s", whole / 60, whole % 60),
        3600..86_400 => format!("{}h {:02}m", whole / 3600, whole / 60 % 60),
        _ => format!("{:.1} days", s / 86_400.0),
    }
}

/// A bar for `name` (hidden if not `shown`).
pub fn bar(name: &str, shown: bool) -> ProgressBar {
    if !shown {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(BAR_LENGTH);
    let style = ProgressStyle::with_template("{prefix:>18} [{bar:30}] {msg} ({elapsed})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(name.to_owned());
    bar
}

/// The progress bar as an observer of a run to `t_end` (or `max_steps`).
pub struct Progress<'a> {
    bar: &'a ProgressBar,
    t_end: f64,
    max_steps: Option<u64>,
    started: Instant,
    eta: Eta,
}

impl<'a> Progress<'a> {
    /// Drives `bar` for a run to `t_end` or `max_steps` steps, whichever comes first.
    pub fn new(bar: &'a ProgressBar, t_end: f64, max_steps: Option<u64>) -> Self {
        Progress { bar, t_end, max_steps, started: Instant::now(), eta: Eta::default() }
    }

    /// The fraction of the run done after `steps` steps at time `time`.
    pub fn fraction(&self, time: f64, steps: u64) -> f64 {
        let by_time = time / self.t_end;
        let by_steps = self.max_steps.map_or(0.0, |m| if m == 0 { 1.0 } else { steps as f64 / m as f64 });
        by_time.max(by_steps).clamp(0.0, 1.0)
    }
}

impl Observer for Progress<'_> {
    fn observe(&mut self, sim: &dyn Sim, _frame: Option<&Frame>) -> crate::Result<()> {
        if self.bar.is_hidden() {
            return Ok(());
        }
        let f = self.fraction(sim.time(), sim.steps());
        let eta = self.eta.sample(self.started.elapsed().as_secs_f64(), f);
        self.bar.set_position((f * BAR_LENGTH as f64) as u64);
        let eta = eta.map_or_else(|| "…".to_owned(), format_seconds);
        self.bar.set_message(format!("step {} t = {:.4}, eta {eta}", sim.steps(), sim.time()));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `eta` one sample every 0.1 s from `from` to `to` seconds at `rate` (fraction per
    /// second), starting at fraction `f`; returns the last estimate and the fraction reached.
    fn feed(eta: &mut Eta, from: f64, to: f64, mut f: f64, rate: f64) -> (Option<f64>, f64) {
        let mut last = None;
        let mut w = from;
        while w <= to + 1e-9 {
            last = eta.sample(w, f);
            w += 0.1;
            f += rate * 0.1;
        }
        (last, f - rate * 0.1)
    }

    #[test]
    fn the_estimate_follows_a_change_of_rate_within_one_window() {
        let mut eta = Eta::default();
        // 1% a second for 20 s: 80 s left at 20%
        let (e, f) = feed(&mut eta, 0.0, 20.0, 0.0, 0.01);
        let e = e.expect("an estimate");
        assert!((e - (1.0 - f) / 0.01).abs() < 1.0, "{e} at {f}");
        // the timestep drops 100x: one window later the estimate is the new rate's, not the old
        let (e, f2) = feed(&mut eta, 20.1, 20.1 + ETA_WINDOW_S + 0.5, f, 1e-4);
        let e = e.expect("an estimate");
        let honest = (1.0 - f2) / 1e-4;
        assert!((e / honest - 1.0).abs() < 0.02, "estimate {e} s, honest {honest} s");
        // a bar driven from the start would have said about (1 - f) / (f / t) = 100 s
        assert!(e > 50.0 * 100.0);
    }

    #[test]
    fn no_estimate_without_progress_and_none_left_at_the_end() {
        let mut eta = Eta::default();
        assert_eq!(eta.sample(0.0, 0.0), None);
        assert_eq!(eta.sample(1.0, 0.0), None);
        assert_eq!(eta.sample(2.0, 1.0), Some(0.0));
    }

    #[test]
    fn durations_are_short_and_readable() {
        assert_eq!(format_seconds(42.4), "42s");
        assert_eq!(format_seconds(200.0), "3m 20s");
        assert_eq!(format_seconds(7500.0), "2h 05m");
        assert_eq!(format_seconds(3.5 * 86_400.0), "3.5 days");
        assert_eq!(format_seconds(1e12), "more than a year");
        assert_eq!(format_seconds(f64::INFINITY), "more than a year");
    }

    #[test]
    fn the_fraction_is_the_further_of_time_and_steps() {
        let bar = ProgressBar::hidden();
        let p = Progress::new(&bar, 2.0, Some(100));
        assert_eq!(p.fraction(0.5, 10), 0.25);
        assert_eq!(p.fraction(0.1, 50), 0.5);
        assert_eq!(Progress::new(&bar, 2.0, None).fraction(4.0, 7), 1.0);
    }
}
