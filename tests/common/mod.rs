//! Helpers shared by the integration tests (not a test target of its own).
#![allow(dead_code)]

use blastwave::scene::Scene;
use blastwave::solver::{RunOptions, build};

/// The `stats/` entities of the recording contract (DESIGN 8), as the tests state it
/// independently of the recorder.
pub const CONTRACT_STATS: [&str; 12] = [
    "stats/dt",
    "stats/energy/kinetic",
    "stats/energy/internal",
    "stats/energy/total",
    "stats/momentum",
    "stats/angular_momentum",
    "stats/density/min",
    "stats/density/max",
    "stats/h/min",
    "stats/h/max",
    "stats/neighbours/mean",
    "stats/front_radius",
];

/// Runs `scene` to its end (or `opts.max_steps`) and returns the CSV snapshot bytes.
pub fn run_snapshot(scene: &Scene, opts: &RunOptions) -> Vec<u8> {
    let mut sim = build(scene, opts).expect("build");
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    let mut buf = Vec::new();
    blastwave::snapshot::write(&mut buf, &scene.name, &sim.frame()).expect("write");
    buf
}
