//! The complete evolving state of a simulation, out and back in (for checkpoints): every
//! particle's shared fields and the scheme's own, the groups of the last Morton sort (they come
//! from the keys of that moment and cannot be recomputed later), time, step, the last dt, and
//! under individual stepping the timeline, every particle's clock and the counters. What is not
//! kept is rebuilt identically: the scheme (from the scene) and the neighbour index kept between
//! substeps (candidates come back sorted by index, so the sums do not depend on when it was
//! built; `tests/checkpoint.rs` checks the bits).
//!
//! The state is encoded by [`crate::codec`]; the file around it is [`crate::checkpoint`]'s.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use super::timebins::{FineTable, SavedClock, Timeline};
use super::{RunOptions, Simulation, passes};
use crate::codec;
use crate::error::{Error, Result};
use crate::neighbours::{NeighbourMethod, Point};
use crate::particles::Particle;
use crate::scene::Scene;
use crate::space::Vector;

/// A simulation's complete state: what the run options were, where it is, and the encoded rest
/// (see the module documentation). Restored by [`super::restore`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Dimension.
    pub dim: usize,
    /// The scheme's name.
    pub scheme: String,
    /// Number of particles.
    pub particles: usize,
    /// Steps taken.
    pub step: u64,
    /// Simulation time.
    pub time: f64,
    /// The neighbour search the run used.
    pub neighbours: NeighbourMethod,
    /// The Morton re-sort period the run used (steps; 0: never).
    pub sort_every: u64,
    /// Whether it steps individually.
    pub individual: bool,
    /// The rest, encoded.
    pub bytes: Vec<u8>,
}

impl State {
    /// The run options the state was made with, and `max_steps`.
    pub fn options(&self, max_steps: Option<u64>) -> RunOptions {
        RunOptions { neighbours: self.neighbours, max_steps, sort_every: self.sort_every }
    }
}

/// The encoded part of a [`State`].
#[derive(Serialize, Deserialize)]
#[serde(bound = "V: Vector")]
struct Saved<V> {
    particles: Vec<Particle<V>>,
    /// The scheme's per-particle fields, encoded by the scheme's loops.
    extra: Vec<u8>,
    groups: Vec<Range<usize>>,
    time: f64,
    step: u64,
    dt_last: f64,
    timeline: Option<Timeline>,
    /// Each clock with its state of the pairs on shorter clocks (one record a particle).
    clocks: Vec<SavedClock<V>>,
    now: u64,
    updates: u64,
    active_last: usize,
    updates_since_sort: u64,
    booked: f64,
    /// Doublings of a growing box so far, and the energy they added.
    stage: usize,
    added: f64,
}

impl<V: Point> Simulation<V> {
    /// The complete state (see the module documentation).
    pub fn save_state(&self) -> Result<State> {
        let saved = Saved {
            particles: self.particles.clone(),
            extra: self.passes.save_extra()?,
            groups: self.groups.clone(),
            time: self.time,
            step: self.step,
            dt_last: self.dt_last,
            timeline: self.timeline,
            clocks: self.fine.save(&self.clocks),
            now: self.now,
            updates: self.updates,
            active_last: self.active_last,
            booked: self.booked,
            updates_since_sort: self.updates_since_sort,
            stage: self.stage,
            added: self.added,
        };
        Ok(State {
            dim: V::DIM,
            scheme: self.passes.name().to_owned(),
            particles: self.particles.len(),
            step: self.step,
            time: self.time,
            neighbours: self.opts.neighbours,
            sort_every: self.opts.sort_every,
            individual: self.timeline.is_some(),
            bytes: codec::encode(&saved)?,
        })
    }

    /// The simulation of `scene` in `state` (saved by [`Simulation::save_state`] from a run of
    /// the same scene), to continue with `opts`. A state that does not fit the scene is bad
    /// input.
    pub fn from_state(scene: &Scene, state: &State, opts: &RunOptions) -> Result<Self> {
        let bad = |why: String| Error::input(format!("the saved state does not fit scene '{}': {why}", scene.name));
        if state.dim != V::DIM || scene.dim != V::DIM {
            return Err(bad(format!("dimension {} (scene {}, solver {})", state.dim, scene.dim, V::DIM)));
        }
        let s: Saved<V> = codec::decode(&state.bytes, "the saved state")?;
        let schedule = crate::scene::growth::schedule(scene).map_err(|e| bad(format!("growth: {e}")))?;
        if s.stage > schedule.len() {
            return Err(bad(format!("{} doublings of the box, the scene has {}", s.stage, schedule.len())));
        }
        let domain = Self::stage_domain(scene, s.stage);
        let mut passes = passes::<V>(scene, domain);
        if passes.name() != state.scheme {
            return Err(bad(format!("it was run with scheme {}, the scene has {}", state.scheme, passes.name())));
        }
        let n = s.particles.len();
        if n == 0 || n != state.particles {
            return Err(bad(format!("{n} particles, {} announced", state.particles)));
        }
        if s.groups.first().is_none_or(|g| g.start != 0)
            || s.groups.last().is_none_or(|g| g.end != n)
            || s.groups.windows(2).any(|w| w[0].end != w[1].start)
            || s.groups.iter().any(|g| g.is_empty())
        {
            return Err(bad(format!("its groups do not cover the {n} particles in order")));
        }
        let individual = scene.physics.stepping.dt_max(scene.t_end).is_some();
        if s.timeline.is_some() != individual || s.timeline.is_some() != state.individual {
            return Err(bad("individual stepping in one and not the other".into()));
        }
        if s.clocks.len() != if individual { n } else { 0 } {
            return Err(bad(format!("{} clocks for {n} particles", s.clocks.len())));
        }
        passes.restore_extra(&s.extra, n)?;
        let (clocks, fine) = FineTable::restore(&s.clocks);
        let sim = Simulation {
            scene: scene.clone(),
            domain,
            opts: opts.clone(),
            particles: s.particles,
            passes,
            groups: s.groups,
            time: s.time,
            step: s.step,
            dt_last: s.dt_last,
            timeline: s.timeline,
            clocks,
            fine,
            now: s.now,
            updates: s.updates,
            active_last: s.active_last,
            booked: s.booked,
            updates_since_sort: s.updates_since_sort,
            schedule,
            stage: s.stage,
            added: s.added,
        };
        sim.check()?;
        Ok(sim)
    }
}
