//! The clock of individual (block) timesteps, as in Phantom and SWIFT: an integer timeline on
//! which every particle's step is a power of two of ticks below dt_max, so that the steps of
//! different particles nest and every coarser step ends on a time the finer ones share.
//!
//! Bin b is a step of 2^b ticks; bin [`MAX_BIN`] is dt_max, and t_end is a whole number of
//! dt_max, so every bin is synchronised at t_end. A larger bin is a longer step.

use crate::space::Vector;

/// The bin of a dt_max step: 2^40 ticks, so the shortest step is dt_max / 2^40 ~ 1e-12 dt_max.
pub const MAX_BIN: u8 = 40;

/// The integer timeline of a run, or of one stage of a run whose box grows (tick 0 is then the
/// stage's start).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Timeline {
    /// The time at tick 0.
    pub start: f64,
    /// Length of one tick (time).
    pub tick: f64,
    /// The end of the run (ticks).
    pub end: u64,
    /// The end of the run (time), returned exactly at `end`.
    pub t_end: f64,
}

impl Timeline {
    /// The timeline of a run to `t_end` with `count` steps of dt_max = t_end / count.
    pub fn new(t_end: f64, count: u64) -> Timeline {
        Timeline::between(0.0, t_end, count)
    }

    /// The timeline from `start` to `t_end` with `count` steps of dt_max = (t_end - start) / count.
    pub fn between(start: f64, t_end: f64, count: u64) -> Timeline {
        let end = count << MAX_BIN;
        Timeline { start, tick: (t_end - start) / end as f64, end, t_end }
    }

    /// The time at tick `t` (t_end exactly at the end).
    pub fn time(&self, t: u64) -> f64 {
        if t >= self.end { self.t_end } else { self.start + t as f64 * self.tick }
    }

    /// The length of `ticks` ticks (time).
    pub fn span(&self, ticks: u64) -> f64 {
        ticks as f64 * self.tick
    }

    /// The longest bin whose step is at most `dt` (capped at [`MAX_BIN`]), or `None` if `dt` is
    /// shorter than one tick (or not a number).
    pub fn bin_for(&self, dt: f64) -> Option<u8> {
        if dt.is_nan() || dt < self.tick {
            return None;
        }
        let mut b = (dt / self.tick).log2().floor().clamp(0.0, MAX_BIN as f64) as u8;
        // log2 may round across a power of two: settle on the exact integer answer
        while b < MAX_BIN && self.span(1u64 << (b + 1)) <= dt {
            b += 1;
        }
        while b > 0 && self.span(1u64 << b) > dt {
            b -= 1;
        }
        Some(b)
    }
}

/// Ticks in a step of bin `b`.
pub fn ticks(b: u8) -> u64 {
    1u64 << b
}

/// A particle's place on the timeline and its kicked (half-step) state.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound = "V: Vector")]
pub struct Clock<V> {
    /// The velocity after the opening half kick, v_n + a_n dt/2, which drifts the position.
    pub v_half: V,
    /// The internal energy after the opening half kick (0 without an energy equation).
    pub u_half: f64,
    /// The start of the current step (ticks).
    pub begin: u64,
    /// The end of the current step (ticks).
    pub end: u64,
    /// The current bin (a wake-up may have cut the step short of 2^bin ticks).
    pub bin: u8,
    /// The rates that predict the velocity and internal energy between kicks: the particle's
    /// acceleration and du/dt, less its pairs on shorter clocks (which kick it themselves).
    pub drift_acc: V,
    /// See `drift_acc`.
    pub drift_dudt: f64,
    /// The opening half of the last kick from pairs on shorter clocks: the predicted velocity
    /// takes it at their next kick, with that kick's closing half and less what the ramp of
    /// `fine_acc` predicted since (as the full velocity of kick–drift–kick takes the opening
    /// half kick at the step's end).
    pub pending_dv: V,
    /// See `pending_dv`: internal energy.
    pub pending_du: f64,
    /// The acceleration of the pairs on shorter clocks at their last kick: the predicted
    /// velocity ramps with it until their next kick, which corrects it.
    pub fine_acc: V,
    /// See `fine_acc`: du/dt.
    pub fine_dudt: f64,
    /// The tick of that last kick.
    pub fine_since: u64,
    /// The kinetic work per unit mass of its kicks since its last synchronisation: the sum over
    /// its velocity kicks dv of v_seen . dv, with v_seen the velocity of the evaluation that
    /// gave the kick (what the pair terms' du/dt was computed with; `Exchange::seen`, read
    /// from the force pass's view, not kept here). See `Simulation::exchange`.
    pub work: f64,
    /// Its kinetic energy per unit mass, |v|^2 / 2, at its last synchronisation.
    pub kinetic: f64,
}

impl<V: Vector> Clock<V> {
    /// Opens a step of bin `b` at tick `now` from the full velocity `vel` and energy `u` and
    /// their rates `acc`, `dudt` (length, time per the timeline `tl`).
    pub fn open(&mut self, tl: &Timeline, now: u64, b: u8, vel: V, acc: V, u: f64, dudt: f64) {
        debug_assert!(now.is_multiple_of(ticks(b)), "a step of bin {b} opened off its grid at tick {now}");
        let half = 0.5 * tl.span(ticks(b));
        self.v_half = vel + acc * half;
        self.u_half = u + dudt * half;
        self.drift_acc = acc;
        self.drift_dudt = dudt;
        self.pending_dv = V::ZERO;
        self.pending_du = 0.0;
        self.fine_acc = V::ZERO;
        self.fine_dudt = 0.0;
        self.fine_since = now;
        self.begin = now;
        self.end = now + ticks(b);
        self.bin = b;
    }

    /// The end of this step if a neighbour in bin `b` wakes it at tick `now` (strictly inside
    /// the step): the first tick after `now` where a step of bin `b` from `begin` ends.
    pub fn woken_end(&self, now: u64, b: u8) -> u64 {
        let t = ticks(b);
        self.begin + ((now - self.begin) / t + 1) * t
    }
}

/// The new bin of a particle that has just ended its step at tick `now`: the longest its
/// criteria allow (`wanted`), at most `limit` (its fastest neighbour's bin + the limiter's
/// range), at most one bin longer than `old`, and one whose steps `now` starts (a whole number
/// of them from t = 0), so that every step of a bin ends where the coarser bins' steps may: a
/// step cut short by a wake-up ends on its waker's grid, not its own bin's.
pub fn next_bin(wanted: u8, limit: u8, old: u8, now: u64) -> u8 {
    let mut b = wanted.min(limit).min(MAX_BIN).min(old.saturating_add(1));
    while b > 0 && !now.is_multiple_of(ticks(b)) {
        b -= 1;
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::DVec2;

    #[test]
    fn bins_are_the_longest_power_of_two_that_fits() {
        let tl = Timeline::new(1.0, 16);
        let dt_max = 1.0 / 16.0;
        assert_eq!(tl.bin_for(dt_max), Some(MAX_BIN));
        assert_eq!(tl.bin_for(10.0), Some(MAX_BIN));
        assert_eq!(tl.bin_for(dt_max * 0.5), Some(MAX_BIN - 1));
        assert_eq!(tl.bin_for(dt_max * 0.49), Some(MAX_BIN - 2));
        assert_eq!(tl.bin_for(tl.tick), Some(0));
        assert_eq!(tl.bin_for(tl.tick * 0.9), None);
        assert_eq!(tl.bin_for(f64::NAN), None);
        assert_eq!(tl.time(tl.end), 1.0);
        assert_eq!(tl.end, 16 << MAX_BIN);
    }

    #[test]
    fn a_bin_grows_by_one_only_where_the_longer_step_starts() {
        assert_eq!(next_bin(10, 40, 5, 64), 6);
        assert_eq!(next_bin(10, 40, 5, 32), 5, "32 is not a whole step of bin 6");
        assert_eq!(next_bin(3, 40, 5, 32), 3, "shrinking is always allowed");
        assert_eq!(next_bin(10, 4, 5, 64), 4, "the limiter caps it");
        assert_eq!(next_bin(5, 40, 5, 8), 3, "a step starts on its own bin's grid");
        assert_eq!(next_bin(5, 40, 5, 0), 5, "t = 0 starts every bin");
    }

    #[test]
    fn a_woken_step_ends_at_the_fast_neighbours_next_step() {
        let tl = Timeline::new(1.0, 1);
        let mut c = Clock::<DVec2>::default();
        c.open(&tl, 0, 10, DVec2::ZERO, DVec2::ZERO, 0.0, 0.0);
        assert_eq!(c.end, 1024);
        assert_eq!(c.woken_end(100, 3), 104);
        assert_eq!(c.woken_end(96, 3), 104, "strictly after now");
    }
}
