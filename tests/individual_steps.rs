//! Individual (block) timesteps: a blast conserves energy, updates far fewer particles than
//! global stepping, lands exactly on t_end, and stays bitwise deterministic across thread
//! counts and neighbour searches.

use crate::common;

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
    // the kicks' kinetic work is booked against u, so energy is conserved to round-off
    // (measured ~1e-13); before, -7.1e-4 as with global stepping, and +3.1e-3 with per-particle
    // kicks without the pair exchange
    assert!(((e - e0) / e0).abs() < 1e-10, "energy {e0} -> {e} ({:e})", (e - e0) / e0);
    assert_eq!(sim.time(), 0.05, "the run lands exactly on t_end");
}

/// |sum m v| against sum m |v| at the end of a run of `scene`.
fn momentum_drift(scene: &Scene) -> (f64, f64) {
    let f = run(scene).frame();
    let (mut p, mut scale) = ([0.0f64; 3], 0.0);
    for i in 0..f.len() {
        let v = f.velocities[i];
        for k in 0..3 {
            p[k] += f.masses[i] * v[k];
        }
        scale += f.masses[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    }
    ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt(), scale)
}

#[test]
fn individual_steps_conserve_momentum_to_round_off() {
    // every pair is kicked alike on both of its particles, whatever their clocks; per-particle
    // kicks alone left 8.5e-5 on sod-1d and 4e-7 on sedov-2d
    let mut sod = preset("sod-1d").expect("preset").with_particles(360).expect("rescale");
    sod.physics.stepping = individual();
    sod.t_end = 0.1;
    for scene in [sedov_2d(1024, individual(), 0.05), sod] {
        let (p, scale) = momentum_drift(&scene);
        assert!(p < 1e-12 * scale, "{}: |sum m v| = {p:e} against sum m |v| = {scale:e}", scene.name);
    }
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

#[test]
fn kick_work_booked_to_u_conserves_energy_on_sod_1d() {
    // the shock tube wakes particles and moves them between bins all the time: before the
    // kicks' work was booked to u its total energy changed by +8.6e-5 (720 particles)
    let mut sod = preset("sod-1d").expect("preset").with_particles(360).expect("rescale");
    sod.physics.stepping = individual();
    sod.t_end = 0.1;
    let mut sim = build(&sod, &RunOptions::default()).expect("build");
    let e0 = sim.diagnostics().total;
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    let d = sim.diagnostics();
    let (change, booked) = ((d.total - e0) / e0, d.booked / e0);
    assert!(change.abs() < 1e-10, "energy {e0} -> {} ({change:e})", d.total);
    // what was booked is the integrator's error: small, but not nothing
    assert!(booked != 0.0 && booked.abs() < 1e-3, "booked {booked:e} of the energy");
}
