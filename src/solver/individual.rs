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
//!    & Dalla Vecchia 2012, MNRAS 419, 465): its step is cut to end at that neighbour's next
//!    step, its opening kick (and the drift since) corrected to the shorter step.

use std::sync::atomic::{AtomicU8, Ordering};

use rayon::prelude::*;

use super::loops::{LIMIT_BINS, Limiter, Work};
use super::timebins::{Clock, MAX_BIN, Timeline, next_bin, ticks};
use super::{Simulation, integrate};
use crate::error::{Error, Result};
use crate::neighbours::Point;

impl<V: Point> Simulation<V> {
    /// Puts every particle on the timeline `tl` at t = 0, in the bin its criteria allow (a
    /// fraction of it with an energy equation, as the first global step).
    pub(super) fn start_clocks(&mut self, tl: Timeline) -> Result<()> {
        let n = self.particles.len();
        let first = if self.passes.has_energy() { integrate::FIRST_STEP_FRACTION } else { 1.0 };
        let factors = self.scene.physics.timestep_factors();
        let mut dt = vec![0.0; n];
        self.passes.timesteps(&self.particles, &vec![true; n], &factors, &mut dt);
        self.clocks = vec![Clock::default(); n];
        for i in 0..n {
            let b = self.bin(&tl, i, dt[i] * first)?;
            let p = &self.particles[i];
            self.clocks[i].open(&tl, 0, b, p.vel, p.acc, p.u, p.dudt);
        }
        self.timeline = Some(tl);
        Ok(())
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
        self.drift(tl.span(next - self.now));
        let active: Vec<bool> = self.clocks.par_iter().map(|c| c.end == next).collect();
        self.passes.predict(&mut self.particles, &active);

        let bins: Vec<u8> = self.clocks.par_iter().map(|c| c.bin).collect();
        let fastest: Vec<AtomicU8> = (0..n).map(|_| AtomicU8::new(u8::MAX)).collect();
        let wake: Vec<AtomicU8> = (0..n).map(|_| AtomicU8::new(u8::MAX)).collect();
        let limiter = Limiter { bins: &bins, fastest: &fastest, wake: &wake };
        let work = Work { groups: &self.groups, active: Some(&active), limiter: Some(limiter), reuse_search: true };
        self.passes.evaluate(&mut self.particles, self.opts.neighbours, &work);

        // the closing half kick of the active particles, and the scheme's end of their steps
        let mut step_dt = vec![0.0; n];
        self.particles.par_iter_mut().zip(self.clocks.par_iter()).zip(step_dt.par_iter_mut()).zip(active.par_iter()).for_each(
            |(((p, c), dt), &a)| {
                if a {
                    *dt = tl.span(c.end - c.begin);
                    p.vel = c.v_half + p.acc * (0.5 * *dt);
                    if energy {
                        p.u = c.u_half + p.dudt * (0.5 * *dt);
                    }
                }
            },
        );
        self.passes.end_steps(&self.particles, &step_dt);

        // their next steps
        let factors = self.scene.physics.timestep_factors();
        let mut crit = vec![0.0; n];
        self.passes.timesteps(&self.particles, &active, &factors, &mut crit);
        let mut count = 0usize;
        for i in 0..n {
            if !active[i] {
                continue;
            }
            count += 1;
            let wanted = self.bin(&tl, i, crit[i])?;
            let limit = fastest[i].load(Ordering::Relaxed).saturating_add(LIMIT_BINS);
            let c = &mut self.clocks[i];
            let b = next_bin(wanted, limit, c.bin, next);
            let p = &self.particles[i];
            c.open(&tl, next, b, p.vel, p.acc, p.u, p.dudt);
        }

        // wake the inactive particles an active neighbour found too slow
        for i in 0..n {
            let w = wake[i].load(Ordering::Relaxed);
            let c = &mut self.clocks[i];
            if active[i] || w >= c.bin {
                continue;
            }
            let end = c.woken_end(next, w);
            if end >= c.end {
                continue;
            }
            // the opening kick was for the longer step: take back what the shorter one does
            // not get, and from the drift since the step began
            let cut = tl.span(c.end - end);
            let elapsed = tl.span(next - c.begin);
            let p = &mut self.particles[i];
            let dv = p.acc * (0.5 * cut);
            c.v_half -= dv;
            p.pos -= dv * elapsed;
            if energy {
                c.u_half -= p.dudt * (0.5 * cut);
            }
            c.end = end;
            c.bin = w;
        }

        self.now = next;
        self.time = tl.time(next);
        self.step += 1;
        self.updates += count as u64;
        self.active_last = count;
        self.updates_since_sort += count as u64;
        let shortest = self.clocks.iter().map(|c| c.bin).min().unwrap_or(MAX_BIN);
        self.dt_last = tl.span(ticks(shortest));
        if self.opts.sort_every > 0 && self.updates_since_sort >= self.opts.sort_every * n as u64 {
            self.sort();
        }
        self.check()
    }

    /// Drifts every particle by `dt`: the position with its half-kicked velocity; velocity, u
    /// and h with their last rates, and the density with h (rho h^d constant). A predicted h
    /// that is not positive keeps the last one.
    fn drift(&mut self, dt: f64) {
        if dt == 0.0 {
            return;
        }
        let energy = self.passes.has_energy();
        let d = V::DIM as i32;
        self.particles.par_iter_mut().zip(self.clocks.par_iter()).for_each(|(p, c)| {
            p.pos += c.v_half * dt;
            p.vel += p.acc * dt;
            if energy {
                p.u += p.dudt * dt;
            }
            let h = p.h + p.dhdt * dt;
            if h.is_finite() && h > 0.0 {
                p.rho *= (p.h / h).powi(d);
                p.h = h;
            }
        });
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
