//! The clock of individual (block) timesteps, as in Phantom and SWIFT: an integer timeline on
//! which every particle's step is a power of two of ticks below dt_max, so that the steps of
//! different particles nest and every coarser step ends on a time the finer ones share.
//!
//! Bin b is a step of 2^b ticks; bin [`MAX_BIN`] is dt_max, and t_end is a whole number of
//! dt_max, so every bin is synchronised at t_end. A larger bin is a longer step.

use std::marker::PhantomData;
use std::sync::atomic::{AtomicU64, Ordering};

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

/// A particle's place on the timeline and its kicked (half-step) state. What follows the pairs
/// on shorter clocks ([`Fine`]) is kept apart, in a table that only the particles with such
/// pairs have a slot in: it was 72 of a clock's 176 B in 3D, and nonzero for 10% of the
/// particles (the median over sedov-3d 56^3 to t = 0.05; 33% at most).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// The particle's slot in the [`FineTable`], or [`NO_SLOT`] (its [`Fine`] is all zero).
    pub slot: u32,
    /// The rates that predict the velocity and internal energy between kicks: the particle's
    /// acceleration and du/dt, less its pairs on shorter clocks (which kick it themselves).
    pub drift_acc: V,
    /// See `drift_acc`.
    pub drift_dudt: f64,
    /// The kinetic work per unit mass of its kicks since its last synchronisation: the sum over
    /// its velocity kicks dv of v_seen . dv, with v_seen the velocity of the evaluation that
    /// gave the kick (what the pair terms' du/dt was computed with; `Exchange::seen`, read
    /// from the force pass's view, not kept here). See `Simulation::exchange`.
    pub work: f64,
    /// Its kinetic energy per unit mass, |v|^2 / 2, at its last synchronisation.
    pub kinetic: f64,
}

impl<V: Vector> Default for Clock<V> {
    fn default() -> Self {
        Clock {
            v_half: V::ZERO,
            u_half: 0.0,
            begin: 0,
            end: 0,
            bin: 0,
            slot: NO_SLOT,
            drift_acc: V::ZERO,
            drift_dudt: 0.0,
            work: 0.0,
            kinetic: 0.0,
        }
    }
}

/// The slot of a clock with no [`Fine`] state in the table.
pub const NO_SLOT: u32 = u32::MAX;

/// What a particle's prediction takes from its pairs on shorter clocks, between their kicks.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound = "V: Vector")]
pub struct Fine<V> {
    /// The opening half of the last kick from pairs on shorter clocks: the predicted velocity
    /// takes it at their next kick, with that kick's closing half and less what the ramp of
    /// `acc` predicted since (as the full velocity of kick–drift–kick takes the opening half
    /// kick at the step's end).
    pub pending_dv: V,
    /// See `pending_dv`: internal energy.
    pub pending_du: f64,
    /// The acceleration of the pairs on shorter clocks at their last kick: the predicted
    /// velocity ramps with it until their next kick, which corrects it.
    pub acc: V,
    /// See `acc`: du/dt.
    pub dudt: f64,
    /// The tick of that last kick.
    pub since: u64,
}

impl<V: Vector> Fine<V> {
    /// Whether it is what a particle without a slot reads: every rate and pending kick +0.0,
    /// bit for bit (`since` is then never read to any effect: it only scales `acc` and
    /// `dudt`, and +0 times a finite span is +0), so that dropping it changes no result.
    pub fn is_zero(&self) -> bool {
        let zero = |x: f64| x.to_bits() == 0;
        (0..V::DIM).all(|k| zero(self.pending_dv.get(k)) && zero(self.acc.get(k)))
            && zero(self.pending_du)
            && zero(self.dudt)
    }
}

/// The [`Fine`] states of the particles that have one, by slot ([`Clock::slot`]). A state that
/// falls back to zero gives its slot up for the next new one (every particle kicked by a pair
/// on a shorter clock gets a state: kept until a re-sort instead, and grown by doubling, the
/// slots of sedov-3d 56^3 reached 9.4 MB, heaptrack).
#[derive(Debug, Default)]
pub struct FineTable<V> {
    slots: Vec<Cell<V>>,
    /// Slots given up, taken again last in first out (the same order on every thread count
    /// and rank: the table is changed in index order, see [`FineTable::apply`]).
    free: Vec<u32>,
}

/// One slot of the table: a [`Fine`] state as the bits of its numbers, so that the pair
/// exchange's threads can each rewrite their own particles' slots in place (every slot is one
/// particle's, and only its own exchange reads or writes it). Relaxed loads and stores of
/// u64 are plain moves.
#[derive(Debug)]
struct Cell<V> {
    /// pending_dv (3), pending_du, acc (3), dudt, since; components beyond `V::DIM` unused.
    bits: [AtomicU64; 9],
    _v: PhantomData<V>,
}

impl<V: Vector> Cell<V> {
    fn new(f: &Fine<V>) -> Self {
        let c = Cell { bits: Default::default(), _v: PhantomData };
        c.store(f);
        c
    }

    #[inline]
    fn load(&self) -> Fine<V> {
        let b = |k: usize| f64::from_bits(self.bits[k].load(Ordering::Relaxed));
        let vector = |at: usize| {
            let mut c = [0.0; 3];
            for (k, x) in c.iter_mut().enumerate().take(V::DIM) {
                *x = b(at + k);
            }
            V::from_slice(&c[..V::DIM])
        };
        Fine {
            pending_dv: vector(0),
            pending_du: b(3),
            acc: vector(4),
            dudt: b(7),
            since: self.bits[8].load(Ordering::Relaxed),
        }
    }

    #[inline]
    fn store(&self, f: &Fine<V>) {
        let put = |k: usize, x: f64| self.bits[k].store(x.to_bits(), Ordering::Relaxed);
        for k in 0..V::DIM {
            put(k, f.pending_dv.get(k));
            put(4 + k, f.acc.get(k));
        }
        put(3, f.pending_du);
        put(7, f.dudt);
        self.bits[8].store(f.since, Ordering::Relaxed);
    }
}

impl<V: Vector> FineTable<V> {
    /// The state of the clock `c` (all zero without a slot).
    #[inline]
    pub fn of(&self, c: &Clock<V>) -> Fine<V> {
        if c.slot == NO_SLOT { Fine::default() } else { self.slots[c.slot as usize].load() }
    }

    /// A pair exchange's new state `f` of clock `c`: rewritten in place if `in_place` (the
    /// exchange's threads, each on its own particles) and `c` holds a slot that `f` keeps;
    /// otherwise returned if the table must take it ([`FineTable::apply`]: it takes or frees a
    /// slot, or, not in place, rewrites one); `None` if the table has nothing to do.
    #[inline]
    pub fn settle(&self, c: &Clock<V>, f: Fine<V>, in_place: bool) -> Option<Fine<V>> {
        let held = c.slot != NO_SLOT;
        let zero = f.is_zero();
        if in_place && held && !zero {
            self.slots[c.slot as usize].store(&f);
            return None;
        }
        (held || !zero).then_some(f)
    }

    /// Sets the state of clock `c`: a zero state gives up its slot, a new nonzero one takes
    /// the last slot given up, or a new one.
    pub fn set(&mut self, c: &mut Clock<V>, f: Fine<V>) {
        let zero = f.is_zero();
        if c.slot != NO_SLOT {
            if zero {
                self.free.push(c.slot);
                c.slot = NO_SLOT;
            } else {
                self.slots[c.slot as usize].store(&f);
            }
        } else if !zero {
            c.slot = match self.free.pop() {
                Some(k) => k,
                None => {
                    let k = u32::try_from(self.slots.len()).expect("fewer than 2^32 - 1 particles");
                    self.slots.push(Cell::new(&f));
                    k
                }
            };
            self.slots[c.slot as usize].store(&f);
        }
    }

    /// The new states of a pair exchange, `(particle, state)` in ascending particle order (by
    /// group), set on `clocks`. The table grows by what it needs, not by doubling.
    pub fn apply(&mut self, clocks: &mut [Clock<V>], states: Vec<Vec<(u32, Fine<V>)>>) {
        let fresh =
            states.iter().flatten().filter(|(x, f)| clocks[*x as usize].slot == NO_SLOT && !f.is_zero()).count();
        // slots given up in this batch serve too, but only after their giver: count them not
        self.slots.reserve_exact(fresh.saturating_sub(self.free.len()));
        for (x, f) in states.into_iter().flatten() {
            self.set(&mut clocks[x as usize], f);
        }
    }

    /// Slots held (the nonzero states).
    pub fn len(&self) -> usize {
        self.slots.len() - self.free.len()
    }

    /// Whether no clock has a slot.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Renumbers the slots in the clocks' order (after a re-sort, so that a sweep over the
    /// clocks reads the table in order), with no slot free.
    pub fn compact(&mut self, clocks: &mut [Clock<V>]) {
        let old = std::mem::take(&mut self.slots);
        self.free = Vec::new();
        self.slots = Vec::with_capacity(clocks.iter().filter(|c| c.slot != NO_SLOT).count());
        for c in clocks.iter_mut() {
            if c.slot != NO_SLOT {
                let f = old[c.slot as usize].load();
                c.slot = NO_SLOT;
                self.set(c, f);
            }
        }
    }

    /// Every clock with its state, in the layout a checkpoint keeps ([`SavedClock`]).
    pub fn save(&self, clocks: &[Clock<V>]) -> Vec<SavedClock<V>> {
        clocks.iter().map(|c| SavedClock::of(c, &self.of(c))).collect()
    }

    /// The clocks and the table of `saved` (slots in order, only for the nonzero states).
    pub fn restore(saved: &[SavedClock<V>]) -> (Vec<Clock<V>>, FineTable<V>) {
        let mut table = FineTable::default();
        let clocks = saved
            .iter()
            .map(|s| {
                let (mut c, f) = s.split();
                table.set(&mut c, f);
                c
            })
            .collect();
        (clocks, table)
    }
}

/// A clock and its [`Fine`] state as one record: the layout of a checkpoint (the clock of
/// stops before the table), so that the checkpoints of either read alike.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound = "V: Vector")]
pub struct SavedClock<V> {
    v_half: V,
    u_half: f64,
    begin: u64,
    end: u64,
    bin: u8,
    drift_acc: V,
    drift_dudt: f64,
    pending_dv: V,
    pending_du: f64,
    fine_acc: V,
    fine_dudt: f64,
    fine_since: u64,
    work: f64,
    kinetic: f64,
}

impl<V: Vector> SavedClock<V> {
    fn of(c: &Clock<V>, f: &Fine<V>) -> Self {
        SavedClock {
            v_half: c.v_half,
            u_half: c.u_half,
            begin: c.begin,
            end: c.end,
            bin: c.bin,
            drift_acc: c.drift_acc,
            drift_dudt: c.drift_dudt,
            pending_dv: f.pending_dv,
            pending_du: f.pending_du,
            fine_acc: f.acc,
            fine_dudt: f.dudt,
            fine_since: f.since,
            work: c.work,
            kinetic: c.kinetic,
        }
    }

    fn split(&self) -> (Clock<V>, Fine<V>) {
        let c = Clock {
            v_half: self.v_half,
            u_half: self.u_half,
            begin: self.begin,
            end: self.end,
            bin: self.bin,
            slot: NO_SLOT,
            drift_acc: self.drift_acc,
            drift_dudt: self.drift_dudt,
            work: self.work,
            kinetic: self.kinetic,
        };
        let f = Fine {
            pending_dv: self.pending_dv,
            pending_du: self.pending_du,
            acc: self.fine_acc,
            dudt: self.fine_dudt,
            since: self.fine_since,
        };
        (c, f)
    }
}

impl<V: Vector> Clock<V> {
    /// Opens a step of bin `b` at tick `now` from the full velocity `vel` and energy `u` and
    /// their rates `acc`, `dudt` (length, time per the timeline `tl`). Its [`Fine`] state is
    /// the pair exchange's to set, which follows every opening.
    pub fn open(&mut self, tl: &Timeline, now: u64, b: u8, vel: V, acc: V, u: f64, dudt: f64) {
        debug_assert!(now.is_multiple_of(ticks(b)), "a step of bin {b} opened off its grid at tick {now}");
        let half = 0.5 * tl.span(ticks(b));
        self.v_half = vel + acc * half;
        self.u_half = u + dudt * half;
        self.drift_acc = acc;
        self.drift_dudt = dudt;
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

    fn state(x: f64) -> Fine<DVec2> {
        Fine { pending_dv: DVec2::new(x, 0.0), pending_du: 0.0, acc: DVec2::ZERO, dudt: 0.0, since: 7 }
    }

    #[test]
    fn a_fine_state_is_zero_only_when_every_rate_is_plus_zero() {
        assert!(state(0.0).is_zero(), "since alone does not count");
        assert!(!state(-0.0).is_zero(), "-0.0 is kept: a particle without a slot reads +0.0");
        assert!(!state(1e-300).is_zero());
        let f = Fine { dudt: 2.0, ..Fine::<DVec2>::default() };
        assert!(!f.is_zero());
    }

    #[test]
    fn the_table_holds_only_nonzero_states_and_reuses_slots() {
        let mut clocks = vec![Clock::<DVec2>::default(); 4];
        let mut t = FineTable::default();
        t.apply(&mut clocks, vec![vec![(0, state(1.0)), (1, state(0.0))], vec![(2, state(2.0))]]);
        assert_eq!((clocks[0].slot, clocks[1].slot, clocks[2].slot), (0, NO_SLOT, 1));
        assert_eq!((t.len(), t.of(&clocks[2]), t.of(&clocks[1])), (2, state(2.0), Fine::default()));
        // particle 0 falls back to zero and gives its slot to particle 3
        t.apply(&mut clocks, vec![vec![(0, state(0.0))], vec![(3, state(3.0))]]);
        assert_eq!((clocks[0].slot, clocks[3].slot, t.len()), (NO_SLOT, 0, 2));
        assert_eq!(t.of(&clocks[3]), state(3.0));
        // a re-sort: slots in the clocks' order
        clocks.swap(2, 3);
        t.compact(&mut clocks);
        assert_eq!((clocks[2].slot, clocks[3].slot), (0, 1));
        assert_eq!((t.of(&clocks[2]), t.of(&clocks[3])), (state(3.0), state(2.0)));
        // a checkpoint's records and back: the same states on the same clocks
        let saved = t.save(&clocks);
        let (back, table) = FineTable::restore(&saved);
        for (a, b) in clocks.iter().zip(&back) {
            assert_eq!(t.of(a), table.of(b));
            assert_eq!((a.v_half, a.begin, a.end, a.bin), (b.v_half, b.begin, b.end, b.bin));
        }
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
