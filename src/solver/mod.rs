//! The machinery: a simulation of one scene — the initial particles and h, the integrator step,
//! the relaxation of an evolved h, the global timestep and the checks that stop a run that has
//! gone numerically wrong. Generic over the dimension; the scheme (with its kernel) is chosen at
//! [`build`] and runs behind an object-safe trait (`loops::Passes`), its pair loops monomorphised
//! for it.
//!
//! Files: this one (the simulation and [`Sim`]), `loops.rs` (the pair loops over neighbour lists,
//! generic over the scheme), [`integrate`] (leapfrog and kick–drift–kick), `state.rs` (the
//! complete state out and back in, for checkpoints).

mod growth;
mod individual;
pub mod integrate;
mod loops;
mod state;
pub mod timebins;

use rayon::prelude::*;

use crate::diagnostics;
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::frame::{self, Column, Diagnostics, Frame};
use crate::kernel::{CubicSpline, KernelKind, WendlandC2, WendlandC4};
use crate::neighbours::groups::{fixed_groups, leaf_groups, split_wide};
use crate::neighbours::{NeighbourMethod, Point};
use crate::particles::{Particle, morton_bits, morton_sort, permute};
use crate::physics::{Integrator, Smoothing, schemes};
use crate::scene::{Scene, generate};
use crate::smoothing;
use crate::space::{DVec2, DVec3, V1};
use loops::{MakeRunner, Passes, Work};
pub use state::State;
use timebins::{Clock, FineTable, Timeline};

/// Options of a run that are not part of the scene.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Neighbour search.
    pub neighbours: NeighbourMethod,
    /// Stop after this many steps even if t_end is not reached.
    pub max_steps: Option<u64>,
    /// Re-sort particles in Morton order every this many steps (0: never).
    pub sort_every: u64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { neighbours: NeighbourMethod::Kdtree, max_steps: None, sort_every: 10 }
    }
}

/// Largest number of particles in a group that searches its neighbours together (an octree leaf
/// of the Morton-sorted particles). Results do not depend on it (every test is exact); measured
/// on sedov-3d at 32^3 with individual steps (2 threads, same session, median CPU / wall s):
/// 16 -> 9.5 / 5.5, 32 -> 9.6 / 5.7, 64 -> 10.2 / 5.9.
pub const GROUP_SIZE: usize = 16;

/// dt below this fraction of t_end stops the run (the timestep has collapsed).
pub const DT_FLOOR_FRACTION: f64 = 1e-12;

/// A running simulation, whatever its dimension and scheme.
pub trait Sim: Send {
    /// The scene being run.
    fn scene(&self) -> &Scene;
    /// The name of the scheme it runs.
    fn scheme(&self) -> &'static str;
    /// Advances one step.
    fn step(&mut self) -> Result<()>;
    /// Whether t_end (or max_steps) has been reached.
    fn finished(&self) -> bool;
    /// Simulation time.
    fn time(&self) -> f64;
    /// Steps taken.
    fn steps(&self) -> u64;
    /// Number of particles.
    fn len(&self) -> usize;
    /// Whether there are no particles (never true for a built simulation).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Diagnostics of the current state.
    fn diagnostics(&self) -> Diagnostics;
    /// The diagnostics without the front radius (left 0): one pass over the particles, without
    /// the sort by radius, for the check after each step that no frame is made of.
    fn sums(&self) -> Diagnostics {
        self.diagnostics()
    }
    /// A self-contained copy of the current state for an observer.
    fn frame(&self) -> Frame;
    /// The complete evolving state, from which [`restore`] continues with the same bits.
    fn save_state(&self) -> Result<State>;
}

/// Builds the simulation of `scene`, choosing the instance for its dimension, kernel and scheme.
pub fn build(scene: &Scene, opts: &RunOptions) -> Result<Box<dyn Sim>> {
    match scene.dim {
        1 => Ok(Box::new(Simulation::<V1>::new(scene, opts)?)),
        2 => Ok(Box::new(Simulation::<DVec2>::new(scene, opts)?)),
        3 => Ok(Box::new(Simulation::<DVec3>::new(scene, opts)?)),
        d => Err(Error::input(format!("dim must be 1, 2 or 3 (got {d})"))),
    }
}

/// The simulation of `scene` continued from `state` (saved by [`Sim::save_state`] from a run of
/// `scene`), with `opts`.
pub fn restore(scene: &Scene, state: &State, opts: &RunOptions) -> Result<Box<dyn Sim>> {
    match scene.dim {
        1 => Ok(Box::new(Simulation::<V1>::from_state(scene, state, opts)?)),
        2 => Ok(Box::new(Simulation::<DVec2>::from_state(scene, state, opts)?)),
        3 => Ok(Box::new(Simulation::<DVec3>::from_state(scene, state, opts)?)),
        d => Err(Error::input(format!("dim must be 1, 2 or 3 (got {d})"))),
    }
}

/// The scheme's loops for `scene`, monomorphised for its kernel and scheme.
fn passes<V: Point>(scene: &Scene, domain: Domain<V>) -> Box<dyn Passes<V>> {
    let ph = &scene.physics;
    let (spec, eos, hfact) = (&ph.scheme, ph.eos, ph.hfact());
    let make = MakeRunner(domain);
    match ph.kernel {
        KernelKind::M4 => schemes::visit::<V, CubicSpline, _>(spec, eos, hfact, make),
        KernelKind::WendlandC2 => schemes::visit::<V, WendlandC2, _>(spec, eos, hfact, make),
        KernelKind::WendlandC4 => schemes::visit::<V, WendlandC4, _>(spec, eos, hfact, make),
    }
}

/// `groups` fit for `domain`: in a periodic box, too wide a group searches a member at a time
/// ([`split_wide`]).
fn in_domain<V: Point>(
    domain: &Domain<V>,
    particles: &[Particle<V>],
    groups: Vec<std::ops::Range<usize>>,
) -> Vec<std::ops::Range<usize>> {
    if !domain.is_periodic() {
        return groups;
    }
    let pos: Vec<V> = particles.iter().map(|p| p.pos).collect();
    split_wide(domain, &pos, groups)
}

/// The simulation of one scene in dimension `V::DIM`.
pub struct Simulation<V: Point> {
    scene: Scene,
    /// The scene's domain (free space or its periodic box), built once.
    domain: Domain<V>,
    opts: RunOptions,
    /// Particle state; its derivatives always belong to its current positions.
    pub particles: Vec<Particle<V>>,
    passes: Box<dyn Passes<V>>,
    /// The groups of the loops (octree leaves of the last Morton sort).
    groups: Vec<std::ops::Range<usize>>,
    time: f64,
    step: u64,
    dt_last: f64,
    /// Individual stepping: the timeline, each particle's clock, and the current tick.
    timeline: Option<Timeline>,
    clocks: Vec<Clock<V>>,
    /// The clocks' states of their pairs on shorter clocks, for the particles that have them.
    fine: FineTable<V>,
    now: u64,
    /// Particle updates so far (sum over steps of the active particles), and in the last step.
    updates: u64,
    active_last: usize,
    /// Particle updates since the last Morton sort.
    updates_since_sort: u64,
    /// Energy booked to u by individual stepping so far ([`Diagnostics::booked`]).
    booked: f64,
    /// A growing box (`[growth]`): the times of its doublings, how many it has had, and the
    /// energy of the ambient gas they added ([`Diagnostics::added`]).
    schedule: Vec<f64>,
    stage: usize,
    added: f64,
}

impl<V: Point> Simulation<V> {
    /// Generates the initial particles, iterates h to consistency, deposits the blast and
    /// evaluates the derivatives.
    pub fn new(scene: &Scene, opts: &RunOptions) -> Result<Self> {
        if scene.dim != V::DIM {
            return Err(Error::input(format!("scene dim {} does not match the solver's {}", scene.dim, V::DIM)));
        }
        let init = generate::generate(scene)?;
        let schedule = crate::scene::growth::schedule(scene)
            .map_err(|e| Error::input(format!("scene '{}': growth: {e}", scene.name)))?;
        let domain = scene.domain::<V>();
        let mut passes = passes::<V>(scene, domain);
        let hfact = passes.hfact();
        let mut particles: Vec<Particle<V>> = (0..init.len())
            .map(|i| {
                let h = smoothing::target(hfact, init.mass[i], init.density[i], V::DIM);
                let u = init.u.as_ref().map_or(0.0, |u| u[i]);
                Particle::new(i as u32, V::from_slice(&init.pos[i]), V::from_slice(&init.vel[i]), init.mass[i], h, u)
            })
            .collect();
        // the generated arrays (~110 B a particle in 3D, with their growth slack) would
        // otherwise live through the set-up's passes, raising the allocator's high-water mark
        // (peak RSS of sedov-3d at 56^3: 196 -> 181 MB)
        drop(init);
        let groups = if opts.sort_every > 0 {
            let (perm, keys) = morton_sort(particles.iter().map(|p| p.pos));
            permute(&mut particles, &perm);
            leaf_groups(&keys, V::DIM, morton_bits(V::DIM), GROUP_SIZE)
        } else {
            fixed_groups(particles.len(), GROUP_SIZE)
        };
        let groups = in_domain(&domain, &particles, groups);
        passes.initialise(&mut particles, opts.neighbours, &groups);
        let mut sim = Simulation {
            scene: scene.clone(),
            domain,
            opts: opts.clone(),
            particles,
            passes,
            groups,
            time: 0.0,
            step: 0,
            dt_last: 0.0,
            timeline: None,
            clocks: Vec::new(),
            fine: FineTable::default(),
            now: 0,
            updates: 0,
            active_last: 0,
            booked: 0.0,
            updates_since_sort: 0,
            schedule,
            stage: 0,
            added: 0.0,
        };
        if let Some(blast) = &scene.blast {
            sim.deposit_blast(blast.energy, &V::from_slice(&blast.center), blast.width());
        }
        sim.refresh();
        sim.check()?;
        sim.active_last = sim.particles.len();
        if let Some((_, count)) = scene.physics.stepping.dt_max(sim.stop_time()) {
            if !matches!(sim.passes.smoothing(), Smoothing::NewtonRaphson { .. }) {
                return Err(Error::input(format!(
                    "physics.stepping: individual stepping needs a scheme with Newton–Raphson h (modern or pressure-energy), not {}",
                    sim.passes.name()
                )));
            }
            sim.start_clocks(Timeline::between(0.0, sim.stop_time(), count))?;
        }
        Ok(sim)
    }

    /// Recomputes every derivative (h, density, forces) after the particles were changed by hand
    /// (a test, a custom set-up).
    pub fn refresh(&mut self) {
        // individual stepping keeps the index and the force pass's view: the pair exchange of
        // the first kicks (at t = 0) evaluates the same pairs
        let individual = self.scene.physics.stepping.dt_max(self.scene.t_end).is_some();
        let work = Work { groups: &self.groups, active: None, limiter: None, reuse_search: individual };
        self.passes.evaluate(&mut self.particles, self.opts.neighbours, &work);
    }

    /// Adds `energy` as internal energy around `center`, weighted by W(|r - center|, width h_c)
    /// with h_c the h of the particle nearest the centre (Sedov initial condition).
    fn deposit_blast(&mut self, energy: f64, center: &V, width: f64) {
        let p = &mut self.particles;
        let domain = self.domain;
        let r2 = |q: &Particle<V>| domain.delta(q.pos, *center).norm2();
        let nearest = (0..p.len()).min_by(|&a, &b| r2(&p[a]).total_cmp(&r2(&p[b])));
        let Some(c) = nearest else { return };
        let hc = p[c].h * width;
        let w: Vec<f64> = p.iter().map(|q| self.passes.kernel_w(r2(q).sqrt(), hc)).collect();
        let total: f64 = w.iter().sum();
        for (q, w) in p.iter_mut().zip(w) {
            if w > 0.0 {
                q.u += energy * w / total / q.mass;
            }
        }
    }

    /// Relaxes an evolved h toward hfact (m / rho)^(1/d), using the last density.
    fn relax_h(&mut self) {
        let Smoothing::Evolve { relaxation, reset_every } = self.passes.smoothing() else {
            return;
        };
        let reset = reset_every > 0 && self.step.is_multiple_of(reset_every);
        let zeta = if reset { 1.0 } else { relaxation };
        if zeta == 0.0 {
            return;
        }
        let hfact = self.passes.hfact();
        for p in &mut self.particles {
            p.h = smoothing::relax(p.h, hfact, p.mass, p.rho, p.neighbours, V::DIM, zeta);
        }
    }

    /// Stops the run, naming step, particle and quantity, if the state is unphysical.
    fn check(&self) -> Result<()> {
        let energy = self.passes.has_energy();
        let fail = |p: &Particle<V>, quantity: &'static str, value: f64| Error::Numerical {
            step: self.step,
            time: self.time,
            particle: p.id,
            quantity,
            value,
        };
        // the first faulty particle in index order, its first faulty quantity (one parallel
        // pass: done serially it was 1.3% of perf's samples of sedov-3d at 56^3, the other
        // thread idle meanwhile)
        let fault = |p: &Particle<V>| -> Option<(&'static str, f64)> {
            for k in 0..V::DIM {
                if !p.pos.get(k).is_finite() {
                    return Some(("position", p.pos.get(k)));
                }
                if !p.vel.get(k).is_finite() {
                    return Some(("velocity", p.vel.get(k)));
                }
            }
            if !(p.h.is_finite() && p.h > 0.0) {
                return Some(("smoothing length h", p.h));
            }
            if !(p.rho.is_finite() && p.rho > 0.0) {
                return Some(("density", p.rho));
            }
            if !p.pressure.is_finite() {
                return Some(("pressure", p.pressure));
            }
            if energy && !(p.u.is_finite() && p.u >= 0.0) {
                return Some(("internal energy u", p.u));
            }
            None
        };
        if let Some((p, quantity, value)) =
            self.particles.par_iter().find_map_first(|p| fault(p).map(|(q, v)| (p, q, v)))
        {
            return Err(fail(p, quantity, value));
        }
        self.check_periodic_reach()
    }

    /// In a periodic box, stops the run once a group's search reached half the box (its
    /// nearest copies of a neighbour are then not the only ones within reach): the particle
    /// with the largest h is named, since its support is what grew.
    fn check_periodic_reach(&self) -> Result<()> {
        let half = self.domain.half_shortest();
        let reach = self.passes.take_widest_reach();
        if reach < half {
            return Ok(());
        }
        let widest = self.particles.iter().max_by(|a, b| a.h.total_cmp(&b.h)).expect("a search was made");
        Err(Error::Numerical {
            step: self.step,
            time: self.time,
            particle: widest.id,
            quantity: "smoothing length h (a search reached half the periodic box: make the box larger or the particles denser)",
            value: widest.h,
        })
    }

    /// Re-sorts the particles (and everything kept per particle) in Morton order.
    fn sort(&mut self) {
        let (perm, keys) = morton_sort(self.particles.iter().map(|p| p.pos));
        permute(&mut self.particles, &perm);
        permute(&mut self.clocks, &perm);
        // the table read in the clocks' new order, without the states that fell back to zero
        self.fine.compact(&mut self.clocks);
        self.passes.permute(&perm);
        self.groups =
            in_domain(&self.domain, &self.particles, leaf_groups(&keys, V::DIM, morton_bits(V::DIM), GROUP_SIZE));
        self.updates_since_sort = 0;
    }

    fn max_steps_reached(&self) -> bool {
        self.opts.max_steps.is_some_and(|m| self.step >= m)
    }
}

impl<V: Point> Sim for Simulation<V> {
    fn scene(&self) -> &Scene {
        &self.scene
    }

    fn scheme(&self) -> &'static str {
        self.passes.name()
    }

    fn step(&mut self) -> Result<()> {
        if self.finished() {
            return Ok(());
        }
        if self.timeline.is_some() {
            self.step_individual()?;
            return self.grow_if_due();
        }
        let factors = self.scene.physics.timestep_factors();
        let energy = self.passes.has_energy();
        let (dt_crit, limiter) = self.passes.timestep(&self.particles, &factors);
        let mut dt = dt_crit;
        if self.dt_last > 0.0 {
            dt = dt.min(integrate::MAX_DT_GROWTH * self.dt_last);
        } else if energy {
            dt *= integrate::FIRST_STEP_FRACTION;
        }
        let stop = self.stop_time();
        let remaining = stop - self.time;
        // land on t_end (or a doubling of the box) exactly rather than overshoot or leave a sliver
        if dt >= remaining || remaining - dt < 1e-6 * dt {
            dt = remaining;
        }
        if !(dt.is_finite() && dt >= DT_FLOOR_FRACTION * self.scene.t_end) && dt < remaining {
            return Err(Error::Numerical {
                step: self.step,
                time: self.time,
                particle: self.particles[limiter].id,
                quantity: "timestep dt (collapsed below its floor)",
                value: dt,
            });
        }
        let method = self.opts.neighbours;
        match self.scene.physics.integrator {
            Integrator::Leapfrog => {
                let (passes, work) =
                    (&mut self.passes, Work { groups: &self.groups, active: None, limiter: None, reuse_search: false });
                integrate::leapfrog_step(&mut self.particles, dt, energy, |p| {
                    passes.evaluate(p, method, &work);
                    Ok(())
                })?;
                self.relax_h();
                self.refresh();
            }
            Integrator::Kdk => {
                self.relax_h();
                let (passes, work) =
                    (&mut self.passes, Work { groups: &self.groups, active: None, limiter: None, reuse_search: false });
                integrate::kdk_step(&mut self.particles, dt, energy, |p| {
                    passes.evaluate(p, method, &work);
                    Ok(())
                })?;
            }
        }
        self.passes.end_step(&self.particles, dt);
        self.time = if dt == remaining { stop } else { self.time + dt };
        self.step += 1;
        self.dt_last = dt;
        self.updates += self.particles.len() as u64;
        if self.opts.sort_every > 0 && self.step.is_multiple_of(self.opts.sort_every) {
            self.sort();
        }
        self.check()?;
        self.grow_if_due()
    }

    fn finished(&self) -> bool {
        self.time >= self.scene.t_end || self.max_steps_reached()
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn steps(&self) -> u64 {
        self.step
    }
    fn len(&self) -> usize {
        self.particles.len()
    }

    fn diagnostics(&self) -> Diagnostics {
        let mut d = self.sums();
        d.front_radius = diagnostics::front_radius(&self.particles, diagnostics::FRONT_MASS_FRACTION);
        d
    }

    fn sums(&self) -> Diagnostics {
        let mut d = diagnostics::sums(&self.particles, &self.scene.physics.eos, self.passes.has_energy());
        d.step = self.step;
        d.time = self.time;
        d.dt = self.dt_last;
        d.active_fraction = self.active_last as f64 / self.particles.len().max(1) as f64;
        d.updates = self.updates;
        d.booked = self.booked;
        d.added = self.added;
        d
    }

    fn frame(&self) -> Frame {
        let p = &self.particles;
        let col = |field, values| Column { field, values };
        let mut columns = vec![
            col(frame::DENSITY, p.iter().map(|q| q.rho).collect()),
            col(frame::PRESSURE, p.iter().map(|q| q.pressure).collect()),
            col(frame::H, p.iter().map(|q| q.h).collect()),
            col(frame::SPEED, p.iter().map(|q| q.vel.norm2().sqrt()).collect()),
        ];
        if self.passes.has_energy() {
            columns.push(col(frame::U, p.iter().map(|q| q.u).collect()));
        }
        columns.extend(self.passes.columns());
        Frame {
            dim: V::DIM,
            ids: p.iter().map(|q| q.id).collect(),
            positions: p.iter().map(|q| q.pos.to3()).collect(),
            velocities: p.iter().map(|q| q.vel.to3()).collect(),
            masses: p.iter().map(|q| q.mass).collect(),
            columns,
            diagnostics: self.diagnostics(),
            timebins: self.timebins(),
        }
    }

    fn save_state(&self) -> Result<State> {
        Simulation::save_state(self)
    }
}
