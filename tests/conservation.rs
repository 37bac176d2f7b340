//! Conservation laws of the solver: linear and angular momentum to round-off with viscosity on,
//! and total energy on the gas ball with viscosity off.

use blastwave::physics::{SchemeSpec, Viscosity};
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, Sim, build};

/// (|sum m v|, |sum m r x v|) and the scales they are measured against.
fn momenta(sim: &dyn Sim) -> (f64, f64) {
    let d = sim.diagnostics();
    (d.momentum, d.angular_momentum)
}

/// sum m |v| and sum m |r| |v|: the scales momentum errors are measured against.
fn scales(sim: &dyn Sim) -> (f64, f64) {
    let f = sim.frame();
    let norm = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let (mut lin, mut ang) = (0.0, 0.0);
    for i in 0..f.len() {
        let (r, s) = (norm(f.positions[i]), norm(f.velocities[i]));
        lin += f.masses[i] * s;
        ang += f.masses[i] * r * s;
    }
    (lin, ang)
}

fn check_momentum(name: &str, particles: u64) {
    let mut scene = preset(name).expect("preset").with_particles(particles).expect("rescale");
    scene.physics.cfl = 0.05; // 100 steps well before t_end
    scene.t_end = 3.0;
    assert!(matches!(scene.physics.scheme.viscosity(), Viscosity::MonaghanGingold { .. }), "viscosity on");
    let mut sim = build(&scene, &RunOptions { max_steps: Some(100), ..Default::default() }).expect("build");
    for _ in 0..100 {
        sim.step().expect("step");
    }
    assert_eq!(sim.steps(), 100);
    let (p, l) = momenta(sim.as_ref());
    let (ps, ls) = scales(sim.as_ref());
    assert!(ps > 0.0 && ls > 0.0, "the cloud moves");
    assert!(p / ps < 1e-12, "{name}: linear momentum {p:e} against sum m|v| {ps:e}");
    assert!(l / ls < 1e-12, "{name}: angular momentum {l:e} against sum m|r||v| {ls:e}");
}

#[test]
fn momentum_conserved_2d_random_cloud_with_viscosity() {
    check_momentum("square-2d", 300);
}

#[test]
fn momentum_conserved_asymmetric_2d_with_viscosity() {
    check_momentum("asymmetric-2d", 800);
}

#[test]
fn momentum_conserved_3d_with_viscosity() {
    check_momentum("cloud-3d", 1000);
}

/// Watches the largest relative change of the total energy over a run.
struct Drift {
    e0: f64,
    worst: f64,
}

impl blastwave::driver::Observer for Drift {
    fn observe(&mut self, sim: &dyn Sim, _: Option<&blastwave::frame::Frame>) -> blastwave::Result<()> {
        self.worst = self.worst.max(((sim.diagnostics().total - self.e0) / self.e0).abs());
        Ok(())
    }
}

#[test]
fn energy_conserved_gas_ball_2d_without_viscosity() {
    let mut scene = preset("gas-ball-2d").expect("preset").with_particles(1000).expect("rescale");
    if let SchemeSpec::OriginalGradH(p) = &mut scene.physics.scheme {
        p.viscosity = Viscosity::None;
    }
    let mut sim = build(&scene, &RunOptions::default()).expect("build");
    let e0 = sim.diagnostics().total;
    let mut drift = Drift { e0, worst: 0.0 };
    blastwave::driver::run(sim.as_mut(), &mut [&mut drift], &|| false).expect("run");
    let worst = drift.worst;
    // the energy really moves between its forms: most of it ends up kinetic
    let d = sim.diagnostics();
    assert!(d.kinetic > 0.5 * d.total, "kinetic {} of total {}", d.kinetic, d.total);
    assert!(worst < 1e-3, "total energy drifted by {worst:e} (relative)");
}
