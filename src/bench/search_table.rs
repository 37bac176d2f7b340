//! The original study's neighbour-search table, rerun: time per step of `square-2d` at N = 1000,
//! 2000, 5000 in 2D with each search.

use std::fmt::Write as _;
use std::time::Instant;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::neighbours::NeighbourMethod;
use crate::scene::presets;
use crate::solver::{RunOptions, build};

/// The original study's times (s) for N = 1000, 2000, 5000 in 2D: (brute force, cell list).
/// The brute-force run at 5000 was stopped after 9 minutes.
pub const ORIGINAL_STUDY: [(usize, &str, &str); 3] =
    [(1000, "13.5 s", "10 s"), (2000, "43 s", "34 s"), (5000, "9+ min", "47 s")];

/// One line of our neighbour-search table.
#[derive(Clone, Debug, Serialize)]
pub struct SearchTiming {
    /// Particles.
    pub particles: usize,
    /// Search method.
    pub method: &'static str,
    /// Steps timed.
    pub steps: u64,
    /// Wall-clock milliseconds per step (each step: two force evaluations, each with a fresh
    /// neighbour search, density and force pass).
    pub ms_per_step: f64,
}

/// Times `steps` steps of `square-2d` at N = 1000, 2000, 5000 with each neighbour search.
pub fn neighbour_table(steps: u64) -> Result<Vec<SearchTiming>> {
    let base = presets::preset("square-2d").ok_or_else(|| Error::input("preset square-2d is missing"))?;
    let mut out = Vec::new();
    for (n, _, _) in ORIGINAL_STUDY {
        let mut scene = base.with_particles(n as u64)?;
        scene.t_end = 1e3; // far away: the run is stopped by max_steps
        for method in [NeighbourMethod::Brute, NeighbourMethod::Cells, NeighbourMethod::Kdtree] {
            let opts = RunOptions { neighbours: method, max_steps: Some(steps), ..Default::default() };
            let mut sim = build(&scene, &opts)?;
            let started = Instant::now();
            crate::driver::run_to_end(sim.as_mut())?;
            let wall = started.elapsed().as_secs_f64();
            out.push(SearchTiming {
                particles: sim.len(),
                method: method.as_str(),
                steps: sim.steps(),
                ms_per_step: wall * 1e3 / sim.steps().max(1) as f64,
            });
        }
    }
    Ok(out)
}

/// The neighbour-search table, ours next to the original study's.
pub fn neighbour_table_text(t: &[SearchTiming]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "time per step, square-2d (random square cloud), 2D:");
    let _ = writeln!(
        s,
        "{:>6}  {:>16} {:>16}  {:>12} {:>12} {:>12}  {:>14}",
        "N", "theirs: brute", "theirs: cells", "ours: brute", "ours: cells", "ours: kdtree", "brute / kdtree"
    );
    for (n, brute, cells) in ORIGINAL_STUDY {
        let ours =
            |m: &str| t.iter().find(|x| x.method == m && x.particles.abs_diff(n) <= n / 50).map(|x| x.ms_per_step);
        let ms = |x: Option<f64>| x.map(|v| format!("{v:.2} ms")).unwrap_or_else(|| "-".into());
        let ratio = match (ours("brute"), ours("kdtree")) {
            (Some(b), Some(k)) if k > 0.0 => format!("{:.1}x", b / k),
            _ => "-".into(),
        };
        let _ = writeln!(
            s,
            "{n:>6}  {brute:>16} {cells:>16}  {:>12} {:>12} {:>12}  {ratio:>14}",
            ms(ours("brute")),
            ms(ours("cells")),
            ms(ours("kdtree"))
        );
    }
    s
}
