//! Individual (block) timesteps: a blast conserves energy, updates far fewer particles than
//! global stepping, lands exactly on t_end, and stays bitwise deterministic across thread
//! counts and neighbour searches.

mod common;

use blastwave::neighbours::NeighbourMethod;
use blastwave::physics::Stepping;
use blastwave::scene::Scene;
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, Sim, build};

fn sedov_2d(n: u64, stepping: Stepping, t_end: f64) -> Scene {
    let mut scene = preset("sedov-2d").expect("preset").with_particles(n).expect("rescale");
    scene.physics.stepping = stepping;
    scene.t_end = t_end;
    scene
}

fn individual() -> Stepping {
    Stepping::Individual { dt_max: None }
}

fn run(scene: &Scene) -> Box<dyn Sim> {
    let mut sim = build(scene, &RunOptions::default()).expect("build");
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    sim
}

#[test]
fn individual_steps_conserve_energy_on_sedov_2d() {
    let scene = sedov_2d(1024, individual(), 0.05);
    let mut sim = build(&scene, &RunOptions::default()).expect("build");
    let e0 = sim.diagnostics().total;
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    let e = sim.diagnostics().total;
    // measured +3.1e-3 (global stepping: -7e-4); pairs on different clocks do not exchange
    // energy symmetrically, the open problem of issue 9: this bound guards against worse
    assert!(((e - e0) / e0).abs() < 5e-3, "energy {e0} -> {e} ({:e})", (e - e0) / e0);
    assert_eq!(sim.time(), 0.05, "the run lands exactly on t_end");
}

#[test]
fn individual_steps_update_far_fewer_particles_than_global_ones() {
    let global = run(&sedov_2d(1024, Stepping::Global, 0.05));
    let ind = run(&sedov_2d(1024, individual(), 0.05));
    let global_updates = global.frame().diagnostics.updates;
    let updates = ind.frame().diagnostics.updates;
    assert_eq!(global_updates, global.steps() * 1024, "global stepping updates every particle every step");
    // measured 11,468 against 47,104 (4.1x fewer; 6.7x on sedov-3d at 32^3)
    assert!(updates * 3 < global_updates, "individual {updates} against global {global_updates} updates");
    let bins = ind.frame().timebins;
    assert_eq!(bins.iter().sum::<u64>(), 1024, "every particle is in one bin: {bins:?}");
    assert!(bins.iter().filter(|&&c| c > 0).count() >= 3, "a blast spreads over several bins: {bins:?}");
    assert!(global.frame().timebins.is_empty());
}

fn snapshot(threads: usize, neighbours: NeighbourMethod) -> String {
    let scene = sedov_2d(600, individual(), 0.1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let opts = RunOptions { neighbours, max_steps: Some(40), ..Default::default() };
    String::from_utf8(pool.install(|| common::run_snapshot(&scene, &opts))).expect("utf8")
}

#[test]
fn individual_steps_are_bitwise_identical_across_threads_and_searches() {
    let one = snapshot(1, NeighbourMethod::Kdtree);
    assert!(one.lines().count() > 500);
    assert_eq!(one, snapshot(2, NeighbourMethod::Kdtree), "1 vs 2 threads");
    assert_eq!(one, snapshot(2, NeighbourMethod::Cells), "kdtree vs cells");
    assert_eq!(one, snapshot(1, NeighbourMethod::Brute), "kdtree vs brute");
}
