//! Helpers shared by the integration tests (a module of `tests/suite.rs`).
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

use blastwave::scene::Scene;
use blastwave::solver::{RunOptions, build};

/// Runs the binary with `args` (with `CI` set: no viewer is spawned) and collects its output.
pub fn blastwave(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_blastwave")).args(args).env("CI", "1").output().expect("run blastwave")
}

/// A path named `name` in a temporary directory of the calling test file and this process (the
/// test files share one binary, so the file's name keeps their paths apart).
#[track_caller]
pub fn tmp(name: &str) -> PathBuf {
    let file = std::path::Path::new(std::panic::Location::caller().file());
    let stem = file.file_stem().and_then(|s| s.to_str()).unwrap_or("tests");
    let dir = std::env::temp_dir().join(format!("blastwave-{stem}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir.join(name)
}

/// A process's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A process's standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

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

/// sedov-3d as it was before stop 41 moved it into a periodic box: a free unit box,
/// conductivity 0.5 and the deposit over the central particle's h. The tests that run a 3D
/// blast at the small counts a periodic blast refuses (under 18^3), and the hashes pinned
/// before, use it.
pub fn free_sedov_3d() -> Scene {
    let mut s = blastwave::scene::presets::preset("sedov-3d").expect("preset");
    s.boundary = blastwave::scene::Boundary::Free;
    s.blast.as_mut().expect("a blast").width = None;
    match &mut s.physics.scheme {
        blastwave::physics::SchemeSpec::Modern(p) => p.conductivity = 0.5,
        other => panic!("sedov-3d's scheme is modern, not {other:?}"),
    }
    s
}

/// Runs `scene` to its end (or `opts.max_steps`) and returns the CSV snapshot bytes.
pub fn run_snapshot(scene: &Scene, opts: &RunOptions) -> Vec<u8> {
    let mut sim = build(scene, opts).expect("build");
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    let mut buf = Vec::new();
    blastwave::snapshot::write(&mut buf, &scene.name, &sim.frame()).expect("write");
    buf
}
