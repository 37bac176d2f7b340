//! The simulation loop: initial h, the evaluation of derivatives (neighbour search, density,
//! EOS, forces), the integrator step, h relaxation, and the checks that stop a run that has gone
//! numerically wrong. Generic over the dimension and the kernel; [`build`] picks the
//! monomorphised instance for a scene and hands it out as a [`Sim`] trait object.

use std::marker::PhantomData;

use rayon::prelude::*;

use crate::diagnostics;
use crate::error::{Error, Result};
use crate::frame::{self, Column, Diagnostics, Frame};
use crate::hsolve;
use crate::integrate::{self, Integrator};
use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2, WendlandC4};
use crate::neighbours::{self, NeighbourList, NeighbourMethod};
use crate::particles::Particles;
use crate::physics::{ForceForm, HMethod, Physics, Switch, Viscosity, density, force, viscosity};
use crate::scene::{Scene, generate};
use crate::space::{DVec2, DVec3, V1, Vector};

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

/// dt below this fraction of t_end stops the run (the timestep has collapsed).
pub const DT_FLOOR_FRACTION: f64 = 1e-12;
/// Iterations allowed for the initial smoothing lengths.
const INITIAL_H_ITERATIONS: usize = 60;
/// Convergence of the initial smoothing lengths, max |dh / h|.
const INITIAL_H_TOLERANCE: f64 = 1e-4;

/// A running simulation, whatever its dimension and kernel.
pub trait Sim: Send {
    /// The scene being run.
    fn scene(&self) -> &Scene;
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
    /// A self-contained copy of the current state for an observer.
    fn frame(&self) -> Frame;
}

/// Builds the simulation of `scene`, choosing the instance for its dimension and kernel.
pub fn build(scene: &Scene, opts: &RunOptions) -> Result<Box<dyn Sim>> {
    fn with_kernel<V: Vector>(scene: &Scene, opts: &RunOptions) -> Result<Box<dyn Sim>> {
        Ok(match scene.physics.kernel {
            KernelKind::M4 => Box::new(Simulation::<V, CubicSpline>::new(scene, opts)?),
            KernelKind::WendlandC2 => Box::new(Simulation::<V, WendlandC2>::new(scene, opts)?),
            KernelKind::WendlandC4 => Box::new(Simulation::<V, WendlandC4>::new(scene, opts)?),
        })
    }
    match scene.dim {
        1 => with_kernel::<V1>(scene, opts),
        2 => with_kernel::<DVec2>(scene, opts),
        3 => with_kernel::<DVec3>(scene, opts),
        d => Err(Error::input(format!("dim must be 1, 2 or 3 (got {d})"))),
    }
}

/// The simulation of one scene in dimension `V::DIM` with kernel `K`.
pub struct Simulation<V: Vector, K: Kernel> {
    scene: Scene,
    physics: Physics,
    opts: RunOptions,
    /// Particle state; its derivatives always belong to its current positions.
    pub particles: Particles<V>,
    time: f64,
    step: u64,
    dt_last: f64,
    _kernel: PhantomData<K>,
}

impl<V: Vector, K: Kernel> Simulation<V, K> {
    /// Generates the initial particles, iterates h to consistency and evaluates the derivatives.
    pub fn new(scene: &Scene, opts: &RunOptions) -> Result<Self> {
        if scene.dim != V::DIM {
            return Err(Error::input(format!("scene dim {} does not match the solver's {}", scene.dim, V::DIM)));
        }
        let init = generate::generate(scene)?;
        let physics = scene.physics();
        let d = V::DIM as f64;
        let h: Vec<f64> =
            init.mass.iter().zip(&init.density).map(|(m, rho)| physics.hfact * (m / rho).powf(1.0 / d)).collect();
        let pos = init.pos.iter().map(|x| V::from_slice(x)).collect();
        let vel = init.vel.iter().map(|x| V::from_slice(x)).collect();
        let particles = Particles::new(pos, vel, init.mass, h, init.u);
        let mut sim = Simulation {
            scene: scene.clone(),
            physics,
            opts: opts.clone(),
            particles,
            time: 0.0,
            step: 0,
            dt_last: 0.0,
            _kernel: PhantomData,
        };
        if opts.sort_every > 0 {
            sim.particles.sort_morton();
        }
        if sim.physics.viscosity.switch() != Switch::None {
            sim.particles.alpha = vec![sim.physics.viscosity.initial_alpha(); sim.particles.len()];
        }
        sim.initial_h();
        if let Some(blast) = &scene.blast {
            sim.deposit_blast(blast.energy, &V::from_slice(&blast.center));
        }
        evaluate::<V, K>(&mut sim.particles, &sim.physics, opts.neighbours);
        sim.check()?;
        Ok(sim)
    }

    /// Iterates h = hfact (m / rho(h))^(1/d) to consistency. Growth per iteration is limited so
    /// that an isolated particle (whose h has no fixed point) stays bounded.
    fn initial_h(&mut self) {
        let p = &mut self.particles;
        let d = V::DIM as f64;
        for _ in 0..INITIAL_H_ITERATIONS {
            let radius: Vec<f64> = p.h.iter().map(|h| K::SUPPORT * h).collect();
            let gather = neighbours::gather(self.opts.neighbours, &p.pos, &radius);
            density::density_pass::<V, K>(
                &p.pos,
                &p.mass,
                &p.h,
                &gather,
                false,
                &mut p.rho,
                &mut p.omega,
                &mut p.neighbours,
            );
            let hfact = self.physics.hfact;
            let worst =
                p.h.par_iter_mut()
                    .zip(p.rho.par_iter())
                    .zip(p.mass.par_iter())
                    .zip(p.neighbours.par_iter())
                    .map(|(((h, rho), m), count)| {
                        let target = (hfact * (m / rho).powf(1.0 / d)).clamp(0.7 * *h, 1.3 * *h);
                        let change = ((target - *h) / *h).abs();
                        *h = target;
                        if *count > 1 { change } else { 0.0 }
                    })
                    .reduce(|| 0.0, f64::max);
            if worst < INITIAL_H_TOLERANCE {
                break;
            }
        }
    }

    /// Adds `energy` as internal energy around `center`, weighted by W(|r - center|, h_c) with
    /// the h of the particle nearest the centre (Sedov initial condition).
    fn deposit_blast(&mut self, energy: f64, center: &V) {
        let p = &mut self.particles;
        let nearest =
            (0..p.len()).min_by(|&a, &b| (p.pos[a] - *center).norm2().total_cmp(&(p.pos[b] - *center).norm2()));
        let Some(c) = nearest else { return };
        let hc = p.h[c];
        let w: Vec<f64> = p.pos.iter().map(|x| K::w((*x - *center).norm2().sqrt(), hc, V::DIM)).collect();
        let total: f64 = w.iter().sum();
        for i in 0..p.len() {
            if w[i] > 0.0 {
                p.u[i] += energy * w[i] / total / p.mass[i];
            }
        }
    }

    /// Advances the per-particle viscosity alpha over a step of `dt` (after the forces).
    fn update_alpha(&mut self, dt: f64) {
        let switch = self.physics.viscosity.switch();
        let p = &mut self.particles;
        if p.alpha.is_empty() {
            return;
        }
        let balsara = matches!(self.physics.viscosity, Viscosity::SignalVelocity { balsara: true, .. });
        for i in 0..p.len() {
            let lim = if balsara && !p.curl_v.is_empty() {
                viscosity::balsara(p.div_v[i], p.curl_v[i], p.sound[i], p.h[i])
            } else {
                1.0
            };
            p.alpha[i] = viscosity::update_alpha(
                &switch,
                p.alpha[i],
                dt,
                p.h[i],
                p.sound[i],
                p.vsig[i],
                p.div_v[i],
                p.div_v_prev[i],
                lim,
                K::SUPPORT * p.h[i],
            );
        }
        p.div_v_prev.copy_from_slice(&p.div_v);
    }

    /// Relaxes h toward hfact (m / rho)^(1/d) (original method), using the last density.
    fn relax_h(&mut self) {
        let HMethod::Evolve { relaxation, reset_every } = self.physics.h_method else {
            return;
        };
        let reset = reset_every > 0 && self.step.is_multiple_of(reset_every);
        let zeta = if reset { 1.0 } else { relaxation };
        if zeta == 0.0 {
            return;
        }
        let p = &mut self.particles;
        let hfact = self.physics.hfact;
        let d = V::DIM as f64;
        for i in 0..p.len() {
            // an isolated particle has no consistent h: leave it to dh/dt
            if p.neighbours[i] > 1 {
                let target = hfact * (p.mass[i] / p.rho[i]).powf(1.0 / d);
                p.h[i] += zeta * (target - p.h[i]);
            }
        }
    }

    /// Stops the run, naming step, particle and quantity, if the state is unphysical.
    fn check(&self) -> Result<()> {
        let p = &self.particles;
        let fail = |i: usize, quantity: &'static str, value: f64| Error::Numerical {
            step: self.step,
            time: self.time,
            particle: p.id[i],
            quantity,
            value,
        };
        for i in 0..p.len() {
            for k in 0..V::DIM {
                if !p.pos[i].get(k).is_finite() {
                    return Err(fail(i, "position", p.pos[i].get(k)));
                }
                if !p.vel[i].get(k).is_finite() {
                    return Err(fail(i, "velocity", p.vel[i].get(k)));
                }
            }
            if !(p.h[i].is_finite() && p.h[i] > 0.0) {
                return Err(fail(i, "smoothing length h", p.h[i]));
            }
            if !(p.rho[i].is_finite() && p.rho[i] > 0.0) {
                return Err(fail(i, "density", p.rho[i]));
            }
            if !p.pressure[i].is_finite() {
                return Err(fail(i, "pressure", p.pressure[i]));
            }
            if p.has_energy() && !(p.u[i].is_finite() && p.u[i] >= 0.0) {
                return Err(fail(i, "internal energy u", p.u[i]));
            }
        }
        Ok(())
    }

    fn max_steps_reached(&self) -> bool {
        self.opts.max_steps.is_some_and(|m| self.step >= m)
    }
}

/// Evaluates every derivative at the current positions: neighbour search (gather radius
/// 2 h_i), density, EOS, symmetrised pairs, forces.
pub fn evaluate<V: Vector, K: Kernel>(p: &mut Particles<V>, physics: &Physics, method: NeighbourMethod) {
    let gather: NeighbourList = match physics.h_method {
        HMethod::Evolve { .. } => {
            let radius: Vec<f64> = p.h.iter().map(|h| K::SUPPORT * h).collect();
            neighbours::gather(method, &p.pos, &radius)
        }
        HMethod::NewtonRaphson { tolerance } => {
            hsolve::solve_all::<V, K>(method, &p.pos, &p.mass, &mut p.h, physics.hfact, tolerance, &p.rho)
        }
    };
    let grad_h = physics.force == ForceForm::GradH;
    density::density_pass::<V, K>(&p.pos, &p.mass, &p.h, &gather, grad_h, &mut p.rho, &mut p.omega, &mut p.neighbours);
    let eos = physics.eos;
    let has_u = p.has_energy();
    let u = &p.u;
    p.pressure.par_iter_mut().zip(p.sound.par_iter_mut()).zip(p.rho.par_iter()).enumerate().for_each(
        |(i, ((pr, cs), rho))| {
            let (pp, c) = eos.pressure_sound(*rho, if has_u { u[i] } else { 0.0 });
            *pr = pp;
            *cs = c;
        },
    );
    let pairs = gather.symmetrised();
    force::force_pass::<V, K>(p, &pairs, &physics.viscosity, grad_h, physics.conductivity);
}

impl<V: Vector, K: Kernel> Sim for Simulation<V, K> {
    fn scene(&self) -> &Scene {
        &self.scene
    }

    fn step(&mut self) -> Result<()> {
        if self.finished() {
            return Ok(());
        }
        let ph = &self.scene.physics;
        let (dt_crit, limiter) = integrate::timestep(&self.particles, ph.cfl, ph.force_factor, ph.energy_factor);
        let mut dt = dt_crit;
        if self.dt_last > 0.0 {
            dt = dt.min(integrate::MAX_DT_GROWTH * self.dt_last);
        } else if self.particles.has_energy() {
            dt *= integrate::FIRST_STEP_FRACTION;
        }
        let remaining = self.scene.t_end - self.time;
        // land on t_end exactly rather than overshoot or leave a sliver
        if dt >= remaining || remaining - dt < 1e-6 * dt {
            dt = remaining;
        }
        if !(dt.is_finite() && dt >= DT_FLOOR_FRACTION * self.scene.t_end) && dt < remaining {
            return Err(Error::Numerical {
                step: self.step,
                time: self.time,
                particle: self.particles.id[limiter],
                quantity: "timestep dt (collapsed below its floor)",
                value: dt,
            });
        }
        let physics = self.physics;
        let method = self.opts.neighbours;
        let integrator = self.scene.physics.integrator;
        match integrator {
            Integrator::Leapfrog => {
                integrate::leapfrog_step(&mut self.particles, dt, |p| {
                    evaluate::<V, K>(p, &physics, method);
                    Ok(())
                })?;
                self.relax_h();
                evaluate::<V, K>(&mut self.particles, &physics, method);
            }
            Integrator::Kdk => {
                self.relax_h();
                integrate::kdk_step(&mut self.particles, dt, |p| {
                    evaluate::<V, K>(p, &physics, method);
                    Ok(())
                })?;
            }
        }
        self.update_alpha(dt);
        self.time = if dt == remaining { self.scene.t_end } else { self.time + dt };
        self.step += 1;
        self.dt_last = dt;
        if self.opts.sort_every > 0 && self.step.is_multiple_of(self.opts.sort_every) {
            self.particles.sort_morton();
        }
        self.check()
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
        let mut d = diagnostics::compute(&self.particles, &self.physics.eos);
        d.step = self.step;
        d.time = self.time;
        d.dt = self.dt_last;
        d
    }

    fn frame(&self) -> Frame {
        let p = &self.particles;
        let col = |field, values| Column { field, values };
        let mut columns = vec![
            col(frame::DENSITY, p.rho.clone()),
            col(frame::PRESSURE, p.pressure.clone()),
            col(frame::H, p.h.clone()),
            col(frame::SPEED, p.vel.iter().map(|v| v.norm2().sqrt()).collect()),
        ];
        if p.has_energy() {
            columns.push(col(frame::U, p.u.clone()));
        }
        if !p.alpha.is_empty() {
            columns.push(col(frame::ALPHA, p.alpha.clone()));
        }
        Frame {
            dim: V::DIM,
            ids: p.id.clone(),
            positions: p.pos.iter().map(|x| x.to3()).collect(),
            velocities: p.vel.iter().map(|x| x.to3()).collect(),
            masses: p.mass.clone(),
            columns,
            diagnostics: self.diagnostics(),
        }
    }
}
