//! Running a verification case: its preset (at a resolution, or changed by a bench variant) to
//! t_end, measured against its exact solution; convergence studies over resolutions.

use std::time::Instant;

use super::cases::{Bounds, Case, Front};
use super::metrics::{self, Metrics, ObservedOrders, observed_order};
use crate::cputime::process_cpu_seconds;
use crate::driver;
use crate::scene::Scene;
use crate::scene::overrides::Override;
use crate::solver::{RunOptions, build};

/// Resolutions run by `--convergence`: the finest and this many coarser ones.
pub const CONVERGENCE_LEVELS: usize = 4;

/// Particle spacing grows by this factor from one convergence level to the next coarser one.
pub const CONVERGENCE_SPACING_RATIO: f64 = std::f64::consts::SQRT_2;

/// The outcome of one verification run.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Case name.
    pub case: String,
    /// Dimension.
    pub dim: usize,
    /// Particles (0 if the run could not start).
    pub particles: usize,
    /// End time of the scene.
    pub t_end: f64,
    /// Steps taken.
    pub steps: u64,
    /// Particle updates (the sum over steps of the particles that took a step: `particles x
    /// steps` under global stepping, far fewer under individual stepping).
    pub updates: u64,
    /// Wall-clock seconds of the run (build, initial h and every step; not the comparison).
    pub wall_s: f64,
    /// CPU seconds of the process over the run (all threads, user + system; see
    /// [`crate::cputime::process_cpu_seconds`]).
    pub cpu_s: f64,
    /// The metrics, if the run finished.
    pub metrics: Metrics,
    /// The bounds it was judged against.
    pub bounds: Bounds,
    /// Whether every metric is within its bound.
    pub pass: bool,
    /// Why it failed, if it did: a bound exceeded, a numerical failure, a missing preset.
    pub reason: Option<String>,
}

impl Outcome {
    pub(crate) fn not_run(case: &Case, t_end: f64, reason: String) -> Outcome {
        Outcome {
            case: case.name.to_string(),
            dim: case.dim,
            particles: 0,
            t_end,
            steps: 0,
            updates: 0,
            wall_s: 0.0,
            cpu_s: 0.0,
            metrics: Metrics::default(),
            bounds: case.bounds,
            pass: false,
            reason: Some(reason),
        }
    }
}

/// Runs `scene` (a case's preset, possibly changed: another resolution, another variant) to its
/// end and measures it as `case` says. Never panics and never errs: a failure is an outcome.
pub fn run_scene(case: &Case, scene: &Scene, opts: &RunOptions) -> Outcome {
    let bounds = case.bounds_at(scene);
    let started = Instant::now();
    let cpu0 = process_cpu_seconds();
    let fail = |reason: String, particles: usize, steps: u64, wall: f64, cpu: f64| Outcome {
        particles,
        steps,
        wall_s: wall,
        cpu_s: cpu,
        bounds,
        ..Outcome::not_run(case, scene.t_end, reason)
    };
    let exact = match crate::reference::for_scene(scene) {
        Ok(Some(e)) => e,
        Ok(None) => return fail("the scene has no exact solution attached".into(), 0, 0, 0.0, 0.0),
        Err(e) => return fail(format!("cannot build: {e}"), 0, 0, 0.0, 0.0),
    };
    let mut sim = match build(scene, opts) {
        Ok(s) => s,
        Err(e) => return fail(format!("cannot build: {e}"), 0, 0, 0.0, 0.0),
    };
    // the initial frame is not part of the run's cost
    let setup_wall = started.elapsed().as_secs_f64();
    let initial = sim.frame();
    let restarted = Instant::now();
    let mut track = ShockTrack { wanted: matches!(case.front, Front::SedovLaw { .. }), radii: Vec::new() };
    let result = driver::run(sim.as_mut(), &mut [&mut track], &|| false);
    let wall = setup_wall + restarted.elapsed().as_secs_f64();
    let cpu = process_cpu_seconds() - cpu0;
    if let Err(e) = result {
        return fail(e.to_string(), sim.len(), sim.steps(), wall, cpu);
    }
    if sim.time() < scene.t_end {
        return fail(
            format!("stopped at t = {} before t_end = {}", sim.time(), scene.t_end),
            sim.len(),
            sim.steps(),
            wall,
            cpu,
        );
    }
    let last = sim.frame();
    // a growing box's added ambient gas is not an energy error
    let (e0, e1) = (initial.diagnostics.total, last.diagnostics.total - last.diagnostics.added);
    let doublings = crate::scene::growth::schedule(scene).unwrap_or_default();
    let m = metrics::metrics(case, exact.as_ref(), &initial, &last, e0, e1, &track.radii, &doublings);
    let reason = metrics::judge(&m, &bounds);
    Outcome {
        case: case.name.to_string(),
        dim: case.dim,
        particles: sim.len(),
        t_end: scene.t_end,
        steps: sim.steps(),
        updates: last.diagnostics.updates,
        wall_s: wall,
        cpu_s: cpu,
        metrics: m,
        bounds,
        pass: reason.is_none(),
        reason,
    }
}

/// Records the shock radius (density peak) of every step, for the cases that fit the Sedov law.
struct ShockTrack {
    wanted: bool,
    radii: Vec<(f64, f64)>,
}

impl driver::Observer for ShockTrack {
    fn wants_frame(&self, step: u64, _last: bool) -> bool {
        self.wanted && step > 0
    }
    fn observe(&mut self, _sim: &dyn crate::solver::Sim, frame: Option<&crate::frame::Frame>) -> crate::Result<()> {
        if let Some(r) = frame.and_then(crate::analysis::shock::shock_radius) {
            self.radii.push((frame.map_or(0.0, |f| f.time()), r));
        }
        Ok(())
    }
}

/// Runs `case` at about `particles` (default: the preset's resolution), its preset changed by
/// `overrides` (`--set`).
pub fn run_case(case: &Case, particles: Option<u64>, overrides: &[Override], opts: &RunOptions) -> Outcome {
    match case.scene_with(particles, overrides) {
        Ok(scene) => run_scene(case, &scene, opts),
        Err(why) => Outcome::not_run(case, 0.0, why),
    }
}

/// Particle counts of a convergence study: `finest` and `levels - 1` coarser ones, the spacing
/// growing by [`CONVERGENCE_SPACING_RATIO`] a level; coarsest first.
pub fn convergence_counts(dim: usize, finest: f64, levels: usize) -> Vec<u64> {
    (0..levels)
        .rev()
        .map(|k| (finest / CONVERGENCE_SPACING_RATIO.powi((k * dim) as i32)).round().max(1.0) as u64)
        .collect()
}

/// Runs the convergence study of `case`: [`CONVERGENCE_LEVELS`] resolutions, the finest at about
/// `finest` particles (default: the preset's resolution), the preset changed by `overrides`.
/// Coarsest first.
pub fn convergence(case: &Case, finest: Option<u64>, overrides: &[Override], opts: &RunOptions) -> Vec<Outcome> {
    let Some(n_ref) = case.reference_particles() else {
        return vec![run_case(case, finest, overrides, opts)];
    };
    let top = finest.map(|n| n as f64).unwrap_or(n_ref);
    case.ladder(top, CONVERGENCE_LEVELS).into_iter().map(|n| run_case(case, Some(n), overrides, opts)).collect()
}

/// The observed orders of `runs` (one case, several resolutions).
pub fn observed_orders(dim: usize, runs: &[Outcome]) -> ObservedOrders {
    let series = |f: fn(&Metrics) -> Option<f64>| -> Vec<(usize, f64)> {
        runs.iter().filter_map(|o| f(&o.metrics).map(|e| (o.particles, e.abs()))).collect()
    };
    ObservedOrders {
        l1_density: observed_order(dim, &series(|m| m.l1_density)),
        l1_velocity: observed_order(dim, &series(|m| m.l1_velocity)),
        front_radius_rel_err: observed_order(dim, &series(|m| m.front_radius_rel_err)),
        energy_rel_err: observed_order(dim, &series(|m| m.energy_rel_err)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convergence_counts_are_geometric_in_spacing() {
        let c = convergence_counts(2, 4000.0, 4);
        assert_eq!(c, vec![500, 1000, 2000, 4000]);
        let c = convergence_counts(1, 400.0, 3);
        assert_eq!(c, vec![200, 283, 400]);
    }
}
