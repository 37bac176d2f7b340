//! Individual (block) timesteps: each particle steps in its own power-of-two bin below dt_max
//! ([`super::timebins`]), by kick–drift–kick on its own step (Springel 2005, MNRAS 364, 1105,
//! sect. 5; Phantom: Price et al. 2018, PASA 35, e031, sect. 2.3.2).
//!
//! A step of the simulation goes to the next tick at which some particle's step ends:
//! 1. every particle drifts there (position with its half-kicked velocity; velocity, u, h and
//!    density predicted from their last rates, and the scheme's pressure from them), so that
//!    the active ones see their neighbours where they are now;
//! 2. the active particles (those whose step ends) get h, density and forces;
//! 3. they take their closing half kick, the scheme's end-of-step switches, a new bin (their
//!    criteria, at most one bin longer, and the Saitoh & Makino (2009, ApJ 697, L99) limiter:
//!    at most 4x the step of any neighbour), and the opening half kick of their next step;
//! 4. an inactive particle that an active neighbour found more than 4x slower is woken (Durier
//!    & Dalla Vecchia 2012, MNRAS 419, 465): its step is cut to end on the grid of the bin the
//!    limiter allows beside that neighbour;
//! 5. the pair exchange ([`Exchange`]): every pair with an active particle is kicked, on both
//!    particles, over the interval of the shorter of their two clocks, so that momentum and
//!    energy pass between particles on different steps as they do on one. The kicks of step 3
//!    gave each active particle its whole acceleration over its own step; the exchange adds
//!    the difference pair by pair, and kicks the inactive neighbours. Measured on sedov-3d at
//!    32^3 to t = 0.05, before the booking of step 6: total-energy change -1.0e-3 (global
//!    stepping -1.6e-3; per-particle kicks without the exchange +1.0e-3, and +9e-3 on
//!    sedov-2d at 128^2 to t = 0.1).
//!    A particle's predicted velocity and u (what its neighbours' forces see) follow the pairs
//!    on shorter clocks with the rate of their last kick, corrected at each of their kicks:
//!    a prediction that lags by one pair interval measured +1.0e-2 on sedov-3d at 16^3, by
//!    half of one +4.9e-3, against -9.7e-4 so.
//!
//! 6. at each of its synchronisations a particle's u takes the difference between the kinetic
//!    work of its kicks since the last one and what they did to |v|^2/2 (the kinetic-work
//!    booking below).
//!
//! A woken particle keeps the opening kicks it had: the exchange gave them to both particles of
//! each pair alike, so cutting them back on one side only (tried) broke momentum conservation
//! (4e-5 on sod-1d, whose energy change it did halve: +4.9e-5 against +8.6e-5).
//!
//! ## Kinetic-work booking
//! The pair terms of du/dt are computed with the velocities v_seen the evaluation saw (the
//! predicted ones), so that sum_i m_i (v_seen,i . a_i + du_i/dt) = 0 over every pair: the
//! internal energy a kick pays for is the work v_seen . dv. The kick itself changes |v|^2/2 by
//! (v_before + dv/2) . dv. The two differ at second order in dt, and they do not cancel over a
//! step when the step length changes while the acceleration is large (a particle entering the
//! shock drops to shorter bins as it is accelerated): with a ~ constant, a kick–drift–kick
//! step loses about m a^2 (dt_old^2 - dt_new^2) / 8. Each particle sums v_seen . dv over its
//! kicks (own and the exchange's, each with the velocity of the evaluation that gave it) and,
//! at its synchronisation, adds to u that work less its change of |v|^2/2 since the last one:
//! kinetic plus internal energy is then conserved to round-off, pair by pair, for any bins.
//! This is the total-energy form of the energy equation (u = e - |v|^2/2 with de/dt = v_seen .
//! a + du/dt), carried per particle. What it books is reported ([`crate::frame::Diagnostics`]
//! `booked`, and on the summary line of a run) since it is the integrator's error that the
//! total energy no longer shows. Measured on sedov-3d at 32^3 to t = 0.05: total-energy change
//! -1.06e-3 before, 2e-13 after (booked +1.06e-3), sL1 0.0652 -> 0.0646, shock radius -2.06% ->
//! -2.05%; at 56^3 -1.05e-3 -> -2e-12, sL1 0.0623 -> 0.0626, shock -1.01% -> -0.99%; sod-1d
//! (720) +8.6e-5 -> 5e-15.

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

use rayon::prelude::*;

use super::loops::{Exchange, LIMIT_BINS, Limiter, PairClocks, Work};
use super::timebins::{Clock, Fine, FineTable, MAX_BIN, Timeline, next_bin, ticks};
use super::{Simulation, integrate};
use crate::error::{Error, Result};
use crate::neighbours::Point;
use crate::particles::Particle;

impl<V: Point> Simulation<V> {
    /// Puts every particle on the timeline `tl` at t = 0, in the bin its criteria allow (a
    /// fraction of it with an energy equation, as the first global step).
    pub(super) fn start_clocks(&mut self, tl: Timeline) -> Result<()> {
        let n = self.particles.len();
        let first = if self.passes.has_energy() { integrate::FIRST_STEP_FRACTION } else { 1.0 };
        let factors = self.scene.physics.timestep_factors();
        let mut dt = vec![0.0; n];
        let active = vec![true; n];
        self.passes.timesteps(&self.particles, &active, &factors, &mut dt);
        self.clocks = vec![Clock::default(); n];
        self.fine = FineTable::default();
        for i in 0..n {
            let b = self.bin(&tl, i, dt[i] * first)?;
            let p = &self.particles[i];
            let c = &mut self.clocks[i];
            c.open(&tl, 0, b, p.vel, p.acc, p.u, p.dudt);
            // t = 0 is every particle's first synchronisation
            c.kinetic = 0.5 * p.vel.norm2();
        }
        // freed before the exchange, where the set-up's heap peaks (1.4 MB at sedov-3d 56^3)
        drop(dt);
        // the first kicks of the pairs whose particles start in different bins
        let touched: Vec<AtomicBool> = (0..n).map(|_| AtomicBool::new(false)).collect();
        let end: Vec<u64> = self.clocks.iter().map(|c| c.end).collect();
        self.exchange(&tl, &active, &touched, &vec![0; n], &end, 0);
        self.timeline = Some(tl);
        Ok(())
    }

    /// The pair exchange of the kicks at tick `now` (see [`Exchange`]), after the active
    /// particles' own kicks and new steps: every pair kicked on both particles for the interval
    /// of the shorter clock, and each particle's predicted velocity and u set to follow.
    /// `begin`: the start of each particle's step that has just ended (active) or is running;
    /// `end`: the end of each particle's step that is now running.
    fn exchange(
        &mut self,
        tl: &Timeline,
        active: &[bool],
        touched: &[AtomicBool],
        begin: &[u64],
        end: &[u64],
        now: u64,
    ) {
        let n = self.particles.len();
        let energy = self.passes.has_energy();
        let pc = PairClocks { active, touched, begin, end, now, tick: tl.tick };
        let tl = *tl;
        // each kicked particle's kicks applied as the exchange finds them (no buffer of them: it
        // held 17 MB at 56^3 in 3D, heaptrack), returning the energy its kick booked to u (mass
        // x energy / mass), summed below in index order: the same sum for any thread count
        let apply = |x: usize, p: &mut Particle<V>, c: &mut Clock<V>, e: &Exchange<V>, old: &Fine<V>| {
            let a = active[x];
            let mut booked = 0.0;
            // every active particle opened a step, whose state this sets whole; an inactive
            // one's without an energy equation keeps its pending_du (0)
            let mut fine = Fine { pending_du: if a { 0.0 } else { old.pending_du }, ..Fine::default() };
            c.v_half += e.dv_close + e.dv_open;
            if energy {
                c.u_half += e.du_close + e.du_open;
            }
            if energy && !a {
                // what this tick's evaluation saw: its predicted velocity
                c.work += p.vel.dot(e.dv_close + e.dv_open);
            }
            if a {
                // the full velocity has every earlier opening half (in v_half); the pairs
                // on shorter clocks kick it themselves: the prediction ramps with their rate
                let own_open = 0.5 * tl.span(c.end - now);
                p.vel += e.dv_close;
                fine.pending_dv = e.dv_open + e.acc_fine * own_open;
                c.drift_acc -= e.acc_fine;
                if energy {
                    p.u += e.du_close;
                    fine.pending_du = e.du_open + e.dudt_fine * own_open;
                    c.drift_dudt -= e.dudt_fine;
                    // the step's kicks changed |v|^2/2 by what they did, not by the work
                    // v_seen . dv that the pair terms' du/dt paid for: the difference goes
                    // to u, so that kinetic plus internal energy is conserved pair by pair
                    let seen = e.seen;
                    let work = c.work + seen.dot(e.dv_close);
                    let kinetic = 0.5 * p.vel.norm2();
                    let fix = work - (kinetic - c.kinetic);
                    p.u += fix;
                    c.u_half += fix;
                    booked = p.mass * fix;
                    c.kinetic = kinetic;
                    c.work = seen.dot(e.dv_open + p.acc * own_open);
                }
            } else {
                // the pairs' true kicks since their last replace the ramp that predicted them
                let ramped = tl.span(now - old.since);
                p.vel += e.dv_close + old.pending_dv - old.acc * ramped;
                fine.pending_dv = e.dv_open;
                if energy {
                    p.u += e.du_close + old.pending_du - old.dudt * ramped;
                    fine.pending_du = e.du_open;
                }
            }
            fine.acc = e.acc_fine;
            fine.dudt = e.dudt_fine;
            fine.since = now;
            (booked, fine)
        };
        let mut booked = vec![0.0; n];
        let fine = self.passes.exchange(&pc, &mut self.particles, &mut self.clocks, &self.fine, &apply, &mut booked);
        self.fine.apply(&mut self.clocks, fine);
        if energy {
            self.booked += booked.iter().sum::<f64>();
        }
    }

    /// The longest bin within `dt` for particle `i`, or the error that stops a collapsed run.
    fn bin(&self, tl: &Timeline, i: usize, dt: f64) -> Result<u8> {
        tl.bin_for(dt).ok_or_else(|| Error::Numerical {
            step: self.step,
            time: self.time,
            particle: self.particles[i].id,
            quantity: "timestep dt (shorter than dt_max / 2^40)",
            value: dt,
        })
    }

    /// One step of individual stepping (see the module documentation).
    pub(super) fn step_individual(&mut self) -> Result<()> {
        let Some(tl) = self.timeline else { return Ok(()) };
        let n = self.particles.len();
        let energy = self.passes.has_energy();
        let next = self.clocks.par_iter().map(|c| c.end).min().unwrap_or(tl.end);
        // what the step reads of the clocks before it changes them, in one sweep (a clock was
        // 200 B in 3D: perf put ~4% of sedov-3d's time at 56^3 in sweeps of single fields):
        // who is active, the bins, and the steps' starts (the pairs' last kicks)
        let mut active = vec![false; n];
        let mut bins = vec![0u8; n];
        let mut begin = vec![0u64; n];
        self.clocks.par_iter().zip(active.par_iter_mut()).zip(bins.par_iter_mut()).zip(begin.par_iter_mut()).for_each(
            |(((c, a), b), s)| {
                *a = c.end == next;
                *b = c.bin;
                *s = c.begin;
            },
        );
        // every particle drifted to `next`, and the inactive ones' derived quantities predicted,
        // in one sweep
        let drift = drifter::<V>(tl.span(next - self.now), energy, &self.fine);
        self.passes.drift_predict(&mut self.particles, &self.clocks, &active, &drift);
        drop(drift);

        let fastest: Vec<AtomicU8> = (0..n).into_par_iter().map(|_| AtomicU8::new(u8::MAX)).collect();
        let wake: Vec<AtomicU8> = (0..n).into_par_iter().map(|_| AtomicU8::new(u8::MAX)).collect();
        let touched: Vec<AtomicBool> = (0..n).into_par_iter().map(|_| AtomicBool::new(false)).collect();
        let limiter = Limiter { bins: &bins, fastest: &fastest, wake: &wake, touched: &touched };
        let work = Work { groups: &self.groups, active: Some(&active), limiter: Some(limiter), reuse_search: true };
        self.passes.evaluate(&mut self.particles, self.opts.neighbours, &work);

        // the closing half kick of the active particles, the scheme's end of their steps and
        // the criteria of their next (one sweep: each is a particle's own)
        let kick = |i: usize, p: &mut Particle<V>, c: &mut Clock<V>| -> f64 {
            if !active[i] {
                return 0.0;
            }
            let dt = tl.span(c.end - c.begin);
            let kick = p.acc * (0.5 * dt);
            if energy {
                // p.vel is still the predicted velocity the force pass saw (its v_seen)
                c.work += p.vel.dot(kick);
            }
            p.vel = c.v_half + kick;
            if energy {
                p.u = c.u_half + p.dudt * (0.5 * dt);
            }
            dt
        };
        let factors = self.scene.physics.timestep_factors();
        let mut crit = vec![0.0; n];
        self.passes.close_steps(&mut self.particles, &mut self.clocks, &kick, &factors, &mut crit);
        // the first active particle (in index order) whose step collapsed stops the run, before
        // any clock opens its next step
        if let Some(i) = (0..n).into_par_iter().find_first(|&i| active[i] && tl.bin_for(crit[i]).is_none()) {
            self.bin(&tl, i, crit[i])?;
        }
        let count = active.par_iter().filter(|&&a| a).count();
        self.clocks.par_iter_mut().zip(self.particles.par_iter()).enumerate().for_each(|(i, (c, p))| {
            // the active test first: bin_for's log2 for every inactive particle's infinite
            // criterion was 3% of sedov-3d's time at 56^3
            if !active[i] {
                return;
            }
            let Some(wanted) = tl.bin_for(crit[i]) else { return };
            let limit = fastest[i].load(Ordering::Relaxed).saturating_add(LIMIT_BINS);
            let b = next_bin(wanted, limit, c.bin, next);
            c.open(&tl, next, b, p.vel, p.acc, p.u, p.dudt);
        });
        // freed before the exchange, where a sparse step's heap peaks (1.4 MB at sedov-3d 56^3)
        drop(crit);

        // wake the inactive particles an active neighbour found too slow (Durier & Dalla
        // Vecchia 2012): the step ends at the first end of a step of the bin the limiter allows
        // beside that neighbour. (Ending it with the neighbour's own next step, tried: 1.7x the
        // particle updates on sedov-3d for the same energy error.)
        // The same sweep reads the steps' ends for the exchange, and the shortest bin.
        let mut end = vec![0u64; n];
        let shortest = self
            .clocks
            .par_iter_mut()
            .zip(wake.par_iter())
            .zip(active.par_iter())
            .zip(end.par_iter_mut())
            .map(|(((c, w), &a), e)| {
                let w = w.load(Ordering::Relaxed);
                if !a && w < c.bin {
                    let woken = c.woken_end(next, w);
                    if woken < c.end {
                        c.end = woken;
                        c.bin = w;
                    }
                }
                *e = c.end;
                c.bin
            })
            .min()
            .unwrap_or(MAX_BIN);

        // every pair on the shorter clock of its two particles (see `Exchange`)
        self.exchange(&tl, &active, &touched, &begin, &end, next);

        self.now = next;
        self.time = tl.time(next);
        self.step += 1;
        self.updates += count as u64;
        self.active_last = count;
        self.updates_since_sort += count as u64;
        self.dt_last = tl.span(ticks(shortest));
        if self.opts.sort_every > 0 && self.updates_since_sort >= self.opts.sort_every * n as u64 {
            self.sort();
        }
        self.check()
    }

    /// Particles per bin, entry k for a step of dt_max / 2^k (empty under global stepping).
    pub(super) fn timebins(&self) -> Vec<u64> {
        if self.timeline.is_none() {
            return Vec::new();
        }
        let mut out = vec![0u64; MAX_BIN as usize + 1];
        for c in &self.clocks {
            out[(MAX_BIN - c.bin) as usize] += 1;
        }
        while out.len() > 1 && out.last() == Some(&0) {
            out.pop();
        }
        out
    }
}

/// The drift of a particle by `dt` (none if `dt` is 0): the position with its half-kicked
/// velocity; velocity, u and h with their last rates, and the density with h (rho h^d
/// constant). A predicted h that is not positive keeps the last one.
fn drifter<V: Point>(dt: f64, energy: bool, table: &FineTable<V>) -> impl Fn(&mut Particle<V>, &Clock<V>) + Sync {
    let d = V::DIM as i32;
    move |p, c| {
        if dt == 0.0 {
            return;
        }
        p.pos += c.v_half * dt;
        let fine = table.of(c);
        p.vel += (c.drift_acc + fine.acc) * dt;
        if energy {
            p.u += (c.drift_dudt + fine.dudt) * dt;
        }
        let h = p.h + p.dhdt * dt;
        if h.is_finite() && h > 0.0 {
            p.rho *= (p.h / h).powi(d);
            p.h = h;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::Stepping;
    use crate::scene::presets::preset;
    use crate::solver::RunOptions;
    use crate::space::{DVec2, Vector};

    /// Whether particles i and j are within either's support.
    fn near(sim: &Simulation<DVec2>, i: usize, j: usize) -> bool {
        let (p, q) = (&sim.particles[i], &sim.particles[j]);
        let r = (p.pos - q.pos).norm2().sqrt();
        r < 2.0 * p.h.max(q.h) * 1.05
    }

    /// The state after `steps` individual steps of sedov-2d at 1024 particles (free space or
    /// its periodic box) with the force passes recording their pairs up to active `fraction`.
    fn sedov_2d_after(steps: usize, periodic: bool, fraction: f64) -> Vec<[u64; 6]> {
        let mut scene = preset("sedov-2d").expect("preset").with_particles(1024).expect("rescale");
        scene.physics.stepping = Stepping::Individual { dt_max: None };
        if periodic {
            scene.boundary = crate::scene::Boundary::Periodic { lo: Vec::new(), hi: Vec::new() };
        }
        let mut sim = Simulation::<DVec2>::new(&scene, &RunOptions::default()).expect("build");
        sim.passes.set_record_fraction(fraction);
        for _ in 0..steps {
            sim.step_individual().expect("step");
        }
        sim.particles.iter().map(|p| [p.pos.x, p.pos.y, p.vel.x, p.vel.y, p.u, p.h].map(f64::to_bits)).collect()
    }

    /// The pair exchange walks the pairs a sparse force pass recorded, and tests a busy pass's
    /// candidate lists again (the inactive partners through the groups whose lists hold them):
    /// the two must kick the same pairs in the same order, so a run recording at every activity
    /// and one never recording are bitwise the same. A recording pass also builds the views of
    /// only the particles in its groups' candidate lists (an unread view is NaN): a view that
    /// one of its pairs read and it did not build would show here.
    #[test]
    fn recorded_pairs_and_candidate_lists_kick_the_same_pairs() {
        for periodic in [false, true] {
            let (recorded, tested) = (sedov_2d_after(60, periodic, 1.0), sedov_2d_after(60, periodic, 0.0));
            let differ = recorded.iter().zip(&tested).filter(|(a, b)| a != b).count();
            assert_eq!(differ, 0, "periodic {periodic}: {differ} particles differ");
        }
    }

    #[test]
    fn gas_at_rest_overtaken_by_the_shock_is_woken() {
        let mut scene = preset("sedov-2d").expect("preset").with_particles(1024).expect("rescale");
        scene.physics.stepping = Stepping::Individual { dt_max: None };
        let mut sim = Simulation::<DVec2>::new(&scene, &RunOptions::default()).expect("build");
        let mut woken_at_rest = 0;
        for _ in 0..200 {
            let before = sim.clocks.clone();
            let speed: Vec<f64> = sim.particles.iter().map(|p| p.vel.norm2().sqrt()).collect();
            sim.step_individual().expect("step");
            let now = sim.now;
            for (i, (b, a)) in before.iter().zip(&sim.clocks).enumerate() {
                if b.end == now || a.end == b.end {
                    continue; // active, or left alone
                }
                // woken: the same step, cut short to a bin LIMIT_BINS above an active
                // neighbour's that was more than LIMIT_BINS bins faster
                assert_eq!(a.begin, b.begin, "particle {i}: a woken step keeps its start");
                assert!(a.end < b.end && a.end > now, "particle {i}: woken to end in ({now}, {})", b.end);
                assert!(a.bin < b.bin && a.bin >= LIMIT_BINS, "particle {i}: bin {} -> {}", b.bin, a.bin);
                assert!(a.end.is_multiple_of(ticks(a.bin)), "particle {i}: the woken step ends on its bin's grid");
                let waker = a.bin - LIMIT_BINS;
                assert!(
                    before.iter().enumerate().any(|(j, c)| c.end == now && c.bin == waker && near(&sim, i, j)),
                    "particle {i}: no active neighbour in bin {waker}"
                );
                if speed[i] < 1e-3 {
                    woken_at_rest += 1;
                }
            }
            if woken_at_rest > 0 && sim.time > 0.02 {
                break;
            }
        }
        assert!(woken_at_rest > 0, "no particle at rest was woken by the arriving shock");
    }
}
