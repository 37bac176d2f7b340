//! The command line's setups without files: `--set KEY=VALUE` (on `run`, `compare`, `verify`,
//! `bench` and `scenes --show`), `compare`'s `SCENE@KEY=VALUE` arguments and `--vary` sweeps,
//! one worker pool per scene with the CPU time it used, and the summary table that ends a
//! comparison. The grammar and the expansion are the library's (`blastwave::scene::overrides`,
//! `blastwave::scene::sweep`); this file turns flags into them.

use std::fmt::Write as _;

use anyhow::Context;
use clap::Args;

use blastwave::cputime::thread_cpu_seconds;
use blastwave::error::Error;
use blastwave::scene::overrides::Override;
use blastwave::scene::sweep::{self, Planned, Vary};

/// `--set KEY=VALUE`, repeatable.
#[derive(Args, Debug, Clone, Default)]
pub struct SetFlags {
    /// Change a field of the scene by its TOML path, as `scenes --show` prints it (repeatable):
    /// `--set region.1.density=3`, `--set physics.eos.gamma=1.4`, `--set region.0.shape.semi_axes=[1.0,0.3]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl SetFlags {
    /// The overrides, parsed; a malformed one is an input error (exit 2).
    pub fn overrides(&self) -> blastwave::Result<Vec<Override>> {
        self.set.iter().map(|s| Override::parse(s)).collect()
    }
}

/// `--vary KEY=V1,V2,...` of `compare`, repeatable for a grid.
#[derive(Args, Debug, Clone, Default)]
pub struct VaryFlags {
    /// Run the scene once per value, side by side, each named after its value
    /// (`asymmetric-2d[region.1.density=3]`); repeat for a grid (at most 8 scenes in all).
    #[arg(long, value_name = "KEY=V1,V2,...")]
    pub vary: Vec<String>,
}

/// The one scene `run` runs: `scene` with the `--set` overrides (its name unchanged).
pub fn plan_run(scene: &str, sets: &SetFlags) -> blastwave::Result<Vec<Planned>> {
    Ok(vec![Planned { source: scene.to_string(), overrides: sets.overrides()?, label: Vec::new() }])
}

/// The scenes `compare` runs: every argument (with its `@` overrides) times every combination of
/// the `--vary` values, each with the shared `--set` overrides first; at most
/// [`sweep::MAX_SCENES`].
pub fn plan_compare(scenes: &[String], sets: &SetFlags, vary: &VaryFlags) -> blastwave::Result<Vec<Planned>> {
    let vary = vary.vary.iter().map(|v| Vary::parse(v)).collect::<blastwave::Result<Vec<_>>>()?;
    sweep::plan(scenes, &sets.overrides()?, &vary)
}

/// `scenes --show NAME --set ...`: the resolved scene as TOML, a comment line first saying which
/// overrides made it (so the printed file runs as `run NAME --set ...` does).
pub fn show(name: &str, sets: &SetFlags) -> anyhow::Result<String> {
    let scene = blastwave::scene::presets::preset(name)
        .map(Ok)
        .or_else(|| std::path::Path::new(name).exists().then(|| blastwave::scene::presets::load(name)))
        .unwrap_or_else(|| {
            let names: Vec<&str> = blastwave::scene::presets::PRESETS.iter().map(|p| p.0).collect();
            Err(Error::input(format!("unknown preset '{name}' (presets: {})", names.join(", "))))
        })?;
    let overrides = sets.overrides()?;
    let resolved = blastwave::scene::overrides::apply(&scene, &overrides)?;
    let mut out = String::new();
    if !overrides.is_empty() {
        let _ = writeln!(out, "# {name} with --set {}", blastwave::scene::overrides::list(&overrides));
    }
    out.push_str(&resolved.to_toml());
    Ok(out)
}

/// A scene's worker pool. Each scene of a comparison gets its own, so the CPU time of a scene is
/// the CPU time of its pool's workers (user + system from /proc/thread-self/stat, read on every
/// worker by `broadcast`); the run loop and the recorder's logging run on those workers too
/// (inside `install`); the Rerun SDK's own encoder and sender threads are not counted.
pub struct ScenePool {
    pool: rayon::ThreadPool,
}

impl ScenePool {
    /// A pool for one of `scenes` scenes sharing `threads` workers (default: every core): each
    /// gets `ceil(threads / scenes)`, at least one, so a comparison keeps about `threads`
    /// computing threads.
    pub fn new(threads: Option<usize>, scenes: usize) -> anyhow::Result<ScenePool> {
        let total = threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
        let each = total.div_ceil(scenes.max(1)).max(1);
        let pool =
            rayon::ThreadPoolBuilder::new().num_threads(each).build().context("cannot start the worker threads")?;
        Ok(ScenePool { pool })
    }

    /// Runs `f` on the pool (its parallel loops use this pool's workers).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }

    /// CPU seconds the pool's workers have used so far, summed.
    pub fn cpu_seconds(&self) -> f64 {
        self.pool.broadcast(|_| thread_cpu_seconds()).iter().sum()
    }
}

/// One row of the comparison's summary table.
pub struct Row {
    /// Scene name.
    pub name: String,
    /// Particles.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulation time reached.
    pub time: f64,
    /// "front" or "shock", and the radius (length units of the scene; `None`: not found).
    pub radius: (&'static str, Option<f64>),
    /// Relative change of the total energy (dimensionless).
    pub energy_rel: f64,
    /// CPU seconds of the scene's workers.
    pub cpu_s: f64,
}

/// The table that ends a comparison: one row a scene; a scene that failed is named with why.
pub fn summary_table(rows: &[Result<Row, (String, String)>]) -> String {
    let width = rows.iter().map(|r| r.as_ref().map_or_else(|e| e.0.len(), |r| r.name.len())).max().unwrap_or(5).max(5);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<width$}  {:>9} {:>7} {:>8}  {:>14}  {:>13} {:>8}",
        "scene", "particles", "steps", "t", "radius", "energy change", "CPU s"
    );
    for r in rows {
        let _ = match r {
            Ok(r) => {
                let radius = match r.radius.1 {
                    Some(v) => format!("{} {v:.4}", r.radius.0),
                    None => format!("{} n/a", r.radius.0),
                };
                writeln!(
                    s,
                    "{:<width$}  {:>9} {:>7} {:>8.4}  {:>14}  {:>+13.3e} {:>8.2}",
                    r.name, r.particles, r.steps, r.time, radius, r.energy_rel, r.cpu_s
                )
            }
            Err((name, why)) => writeln!(s, "{name:<width$}  failed: {why}"),
        };
    }
    let _ = write!(s, "CPU s: user + system time of each scene's own worker threads (the scenes ran side by side)");
    s
}

/// `name` as part of a file name: characters other than letters, digits and `._-=,+[]` become `_`.
pub fn file_component(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || "._-=,+[]".contains(c) { c } else { '_' }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_components_keep_sweep_names_readable() {
        assert_eq!(file_component("asymmetric-2d[region.1.density=3]"), "asymmetric-2d[region.1.density=3]");
        assert_eq!(file_component("a[name=\"x y\"]"), "a[name=_x_y_]");
    }

    #[test]
    fn pools_split_the_threads_between_scenes() -> anyhow::Result<()> {
        assert_eq!(ScenePool::new(Some(4), 3)?.pool.current_num_threads(), 2);
        assert_eq!(ScenePool::new(Some(2), 3)?.pool.current_num_threads(), 1);
        assert_eq!(ScenePool::new(Some(3), 1)?.pool.current_num_threads(), 3);
        Ok(())
    }
}
