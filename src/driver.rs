//! The one run loop: advances a simulation to its end and hands frames to observers (the
//! recorder, the progress bar, the snapshot writer, verify). Every run of the program and of
//! the tests goes through [`run_until`] (or its shorthands [`run`] and [`run_to_end`]).
//!
//! Besides the solver's per-particle checks, the loop checks the diagnostics of the whole state
//! (energies, momenta, extremes, front radius) at every step: a state whose particles are all
//! finite can still have an infinite kinetic energy (a velocity of 1e300 squares to inf), and such
//! a run must stop with exit 3 rather than end with "energy change NaN".

use crate::error::{Error, Result, Signal};
use crate::frame::{Diagnostics, Frame};
use crate::solver::Sim;

/// Something that watches a run.
pub trait Observer {
    /// Whether it wants the frame of the step just taken (`step` 0 is the initial state; `last`
    /// says the run has reached its end). The driver builds at most one frame a step, shared by
    /// every observer that wants it, and none when no one does.
    fn wants_frame(&self, _step: u64, _last: bool) -> bool {
        false
    }
    /// Called once for the initial state and once after every step, with the frame when
    /// [`Observer::wants_frame`] said so. An error stops the run.
    fn observe(&mut self, sim: &dyn Sim, frame: Option<&Frame>) -> Result<()>;
}

/// The diagnostics that must stay finite, by name (the names appear in the error).
fn checked_diagnostics(d: &Diagnostics) -> [(&'static str, f64); 10] {
    [
        ("kinetic energy", d.kinetic),
        ("internal energy", d.internal),
        ("total energy", d.total),
        ("linear momentum", d.momentum),
        ("angular momentum", d.angular_momentum),
        ("front radius", d.front_radius),
        ("minimum density", d.density_min),
        ("maximum density", d.density_max),
        ("minimum h", d.h_min),
        ("maximum h", d.h_max),
    ]
}

/// [`Error::Diagnostic`] for the first diagnostic of `d` that is not finite.
pub fn check_diagnostics(d: &Diagnostics) -> Result<()> {
    match checked_diagnostics(d).into_iter().find(|(_, v)| !v.is_finite()) {
        Some((quantity, value)) => Err(Error::Diagnostic { step: d.step, time: d.time, quantity, value }),
        None => Ok(()),
    }
}

/// Checks the diagnostics of the current state and shows it to the observers (one shared frame
/// if any of them wants it; its diagnostics are the ones checked, so no second pass is made).
fn notify(sim: &dyn Sim, observers: &mut [&mut dyn Observer]) -> Result<()> {
    let (step, last) = (sim.steps(), sim.finished());
    let frame = observers.iter().any(|o| o.wants_frame(step, last)).then(|| sim.frame());
    match &frame {
        Some(f) => check_diagnostics(&f.diagnostics)?,
        None => check_diagnostics(&sim.sums())?,
    }
    for o in observers.iter_mut() {
        let mine = frame.as_ref().filter(|_| o.wants_frame(step, last));
        o.observe(sim, mine)?;
    }
    Ok(())
}

/// Runs `sim` to its end (t_end or its step limit), showing the observers the initial state and
/// every step. `stop` is asked before each step; when it names a signal the run ends with
/// [`Error::Interrupted`] carrying it, the state left at the last completed step (whoever called
/// writes its outputs from there: snapshot, checkpoint). A numerical failure ends it with that
/// error, after the observers have seen nothing more (the state is not physical).
pub fn run_until(
    sim: &mut dyn Sim,
    observers: &mut [&mut dyn Observer],
    stop: &dyn Fn() -> Option<Signal>,
) -> Result<()> {
    notify(sim, observers)?;
    while !sim.finished() {
        if let Some(signal) = stop() {
            return Err(Error::Interrupted { step: sim.steps(), time: sim.time(), signal });
        }
        sim.step()?;
        notify(sim, observers)?;
    }
    Ok(())
}

/// [`run_until`] with a yes/no `stop`; a yes is reported as Ctrl-C.
pub fn run(sim: &mut dyn Sim, observers: &mut [&mut dyn Observer], stop: &dyn Fn() -> bool) -> Result<()> {
    run_until(sim, observers, &|| stop().then_some(Signal::Interrupt))
}

/// Runs `sim` to its end with no observer.
pub fn run_to_end(sim: &mut dyn Sim) -> Result<()> {
    run(sim, &mut [], &|| false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_diagnostic_is_checked_and_named() {
        let good = Diagnostics { step: 4, time: 0.5, density_min: 1.0, density_max: 2.0, ..Default::default() };
        assert!(check_diagnostics(&good).is_ok());
        for k in 0..checked_diagnostics(&good).len() {
            for bad in [f64::INFINITY, f64::NAN] {
                let mut d = good;
                let field = match k {
                    0 => &mut d.kinetic,
                    1 => &mut d.internal,
                    2 => &mut d.total,
                    3 => &mut d.momentum,
                    4 => &mut d.angular_momentum,
                    5 => &mut d.front_radius,
                    6 => &mut d.density_min,
                    7 => &mut d.density_max,
                    8 => &mut d.h_min,
                    _ => &mut d.h_max,
                };
                *field = bad;
                let name = checked_diagnostics(&good)[k].0;
                match check_diagnostics(&d) {
                    Err(Error::Diagnostic { step: 4, quantity, .. }) => assert_eq!(quantity, name),
                    other => panic!("{name} = {bad}: {other:?}"),
                }
            }
        }
    }
}
