//! Stress tests for numerical stability (issue 5, item 4): extreme density contrast, the whole
//! range of gamma, 1e5 steps, near-coincident particles, one and two particles, a cold cloud,
//! random velocity fields and scale invariance.
//!
//! Every run is deterministic and small, and runs with two schemes: the presets' original method
//! (evolved h, Monaghan–Gingold viscosity, original leapfrog) and the modern one (Newton–Raphson h,
//! signal-velocity viscosity with the Cullen–Dehnen switch, KDK), both barotropic. Each asserts that the state stays finite with h > 0,
//! that linear momentum is conserved to 1e-10 of sum m|v| (the pair terms are antisymmetric), and
//! that the total energy changes by no more than the bound stated with the test (a barotropic gas
//! with artificial viscosity loses the energy the viscosity dissipates, so the bounds are
//! one-sided where shocks form) — or that the run stops with the specific error of DESIGN 5,
//! naming the step, the particle and the quantity.
//!
//! Legitimate failures asserted here: with the original method the 1e6 density contrast stops
//! with `Error::Numerical` on the smoothing length (its explicit h + dh/dt dt goes below zero
//! where a light cloud particle is compressed by the core within one step), which is DESIGN 5's
//! "h collapsing". `density_contrast_1e6_modern_scheme` pins a fixed bug: the KDK predictor
//! h + dt dh/dt went negative for a swept-up cloud particle and the Newton–Raphson solve panicked
//! (it now restarts such a particle from hfact (m/rho)^(1/d)).

use blastwave::error::Error;
use blastwave::frame::Frame as State;
use blastwave::neighbours::NeighbourMethod;
use blastwave::neighbours::Point;
use blastwave::physics::{Eos, SchemeSpec};
use blastwave::scene::presets::preset;
use blastwave::scene::{Layout, Region, Scene, Shape};
use blastwave::solver::{RunOptions, Sim, Simulation, build};
use blastwave::space::{DVec2, DVec3};
use blastwave::verify::metrics::momentum;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Linear momentum must be conserved to this fraction of sum m|v|.
const MOMENTUM_REL: f64 = 1e-10;

/// What a run ended with.
struct Ended {
    steps: u64,
    e0: f64,
    e1: f64,
    p0: [f64; 3],
    state: State,
}

impl Ended {
    fn energy_rel(&self) -> f64 {
        (self.e1 - self.e0) / self.e0.abs()
    }
}

fn norm(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// Asserts the state is finite with h > 0 everywhere.
fn assert_finite(name: &str, s: &State) {
    for i in 0..s.len() {
        assert!(
            s.positions[i].iter().chain(&s.velocities[i]).all(|x| x.is_finite()),
            "{name}: particle {i} not finite"
        );
        assert!(s.density()[i].is_finite() && s.density()[i] > 0.0, "{name}: particle {i} density {}", s.density()[i]);
        assert!(s.h()[i].is_finite() && s.h()[i] > 0.0, "{name}: particle {i} h {}", s.h()[i]);
    }
}

/// Checks that the diagnostics stay finite every `every` steps.
struct FiniteEvery<'a> {
    name: &'a str,
    every: u64,
}

impl blastwave::driver::Observer for FiniteEvery<'_> {
    fn observe(&mut self, sim: &dyn Sim, _: Option<&State>) -> Result<(), Error> {
        if sim.steps() > 0 && sim.steps().is_multiple_of(self.every) {
            let d = sim.diagnostics();
            assert!(
                d.total.is_finite() && d.h_min > 0.0 && d.h_max.is_finite(),
                "{}: step {}: {d:?}",
                self.name,
                d.step
            );
        }
        Ok(())
    }
}

/// Steps `sim` to its end, checking the diagnostics every `every` steps.
fn run(name: &str, sim: &mut dyn Sim, every: u64) -> Result<Ended, Error> {
    let e0 = sim.diagnostics().total;
    let start = sim.frame();
    assert_finite(name, &start);
    let p0 = momentum(&start);
    blastwave::driver::run(sim, &mut [&mut FiniteEvery { name, every }], &|| false)?;
    let state = sim.frame();
    assert_finite(name, &state);
    Ok(Ended { steps: sim.steps(), e0, e1: sim.diagnostics().total, p0, state })
}

/// Asserts momentum conservation and that dE/E lies in [lo, hi].
fn assert_conserved(name: &str, e: &Ended, lo: f64, hi: f64) {
    let p1 = momentum(&e.state);
    let dp = norm([p1[0] - e.p0[0], p1[1] - e.p0[1], p1[2] - e.p0[2]]);
    let scale: f64 = (0..e.state.len()).map(|i| e.state.masses[i] * norm(e.state.velocities[i])).sum();
    assert!(dp <= MOMENTUM_REL * scale.max(f64::MIN_POSITIVE), "{name}: momentum changed by {dp:e}, scale {scale:e}");
    let de = e.energy_rel();
    assert!((lo..=hi).contains(&de), "{name}: energy change {de:+e} outside [{lo:e}, {hi:e}] after {} steps", e.steps);
}

/// The two schemes every stress runs with: the presets' original method (evolved h) and the
/// modern one (Newton–Raphson h, signal-velocity viscosity with a switch, KDK), both barotropic.
fn schemes(base: &Scene) -> Vec<(&'static str, Scene)> {
    let mut out = vec![("original", base.clone())];
    if let Some(template) = preset("sedov-2d") {
        let mut m = base.clone();
        m.physics = template.physics;
        m.physics.eos = base.physics.eos;
        // the stresses stop after a number of steps, between the synchronisations of
        // individual steps (where velocities are predictions): one global dt
        m.physics.stepping = blastwave::physics::Stepping::Global;
        if let SchemeSpec::Modern(p) = &mut m.physics.scheme
            && !m.physics.eos.has_energy()
        {
            p.conductivity = 0.0;
        }
        out.push(("modern", m));
    }
    out
}

fn region(shape: Shape, layout: Layout, density: f64) -> Region {
    Region { shape, layout, density, profile: None, velocity: Vec::new(), pressure: None }
}

fn square(scene_name: &str) -> Scene {
    let mut s = preset("square-2d").expect("preset");
    s.name = scene_name.into();
    s
}

/// A dense core (rho = 1) in a thin cloud (rho = 1e-6), same lattice spacing, so the particle
/// masses differ by 1e6 too. The core expands into the cloud and sweeps the light particles up.
/// The original method's explicit dh/dt update can overshoot below zero where the compression
/// -div v dt exceeds d: then the run must stop with the DESIGN 5 error naming h (measured: at step
/// 5, h = -0.028 for a cloud particle hit by the core).
#[test]
fn density_contrast_1e6_dense_core_in_thin_cloud() {
    contrast(&["original"]);
}

/// The same with the modern scheme (once a panic: a negative predicted h in the h solve).
#[test]
fn density_contrast_1e6_modern_scheme() {
    contrast(&["modern"]);
}

fn contrast(which: &[&str]) {
    let mut base = square("contrast");
    base.regions = vec![
        region(Shape::Box { min: vec![-0.6; 2], max: vec![0.6; 2] }, Layout::Lattice { spacing: 0.04 }, 1e-6),
        region(Shape::Ball { center: vec![0.0; 2], radius: 0.2 }, Layout::Lattice { spacing: 0.04 }, 1.0),
    ];
    base.t_end = 0.05;
    for (scheme, s) in schemes(&base).into_iter().filter(|(n, _)| which.contains(n)) {
        let name = format!("contrast {scheme}");
        let mut sim = build(&s, &RunOptions::default()).expect("build");
        let d = sim.diagnostics();
        assert!(d.density_max / d.density_min > 1e5, "contrast {}", d.density_max / d.density_min);
        match run(&name, sim.as_mut(), 1) {
            // the swept-up shell dissipates: up to a tenth of the energy
            Ok(e) => assert_conserved(&name, &e, -0.1, 1e-3),
            Err(Error::Numerical { quantity, step, particle, value, .. }) => {
                assert!(
                    quantity.contains("smoothing length"),
                    "{name}: step {step} particle {particle}: {quantity} = {value}"
                );
                assert!(value <= 0.0 && step > 0, "{name}: {quantity} = {value} at step {step}");
            }
            Err(e) => panic!("{name}: {e}"),
        }
    }
}

/// gamma from nearly isothermal (1.01) to stiff (3) on the square cloud, to t = 0.5. The random
/// layout's density noise (about 25% with 18 neighbours) drives pressure jets that the viscosity
/// dissipates, the more so the stiffer the gas: measured dE/E (original, modern) -2.3e-3, -2.7e-3
/// at gamma 1.01; -0.025, -0.027 at 1.1; -0.109, -0.117 at 1.4; -0.194, -0.205 at 5/3; -0.31,
/// -0.33 at 2; -0.62, -0.66 at 3. The bounds are those plus a quarter.
#[test]
fn gamma_from_1_01_to_3() {
    for (gamma, loss) in [(1.01, 3.5e-3), (1.1, 0.035), (1.4, 0.15), (5.0 / 3.0, 0.26), (2.0, 0.42), (3.0, 0.82)] {
        let mut base = square("gamma");
        let Eos::Barotropic { k, .. } = base.physics.eos else { panic!("square-2d is barotropic") };
        base.physics.eos = Eos::Barotropic { k, gamma };
        base.t_end = 0.5;
        for (scheme, s) in schemes(&base) {
            let name = format!("gamma {gamma} {scheme}");
            let mut sim = build(&s, &RunOptions::default()).expect("build");
            let e = run(&name, sim.as_mut(), 1).expect("the run stays finite");
            assert_conserved(&name, &e, -loss, 1e-3);
        }
    }
}

/// 1e5 steps of square-2d at 100 particles: the cloud expands, its particles separate, and the
/// isolated ones keep a constant timestep; nothing drifts into NaN or a collapsed h. The energy
/// change is that of the first expansion (measured -0.030).
#[test]
fn hundred_thousand_steps_of_square_2d() {
    let mut s = square("long").with_particles(100).expect("rescale");
    // far enough that 1e5 steps end first, near enough that the dt floor (1e-12 t_end) is 1e-4
    s.t_end = 1e8;
    let steps = 100_000;
    // 100 particles are too few to share between threads: one thread is several times faster
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let e = pool.install(|| {
        let mut sim = build(&s, &RunOptions { max_steps: Some(steps), ..Default::default() }).expect("build");
        run("long", sim.as_mut(), 1000).expect("the run stays finite")
    });
    assert_eq!(e.steps, steps);
    assert_conserved("long", &e, -0.04, 1e-3);
}

/// Soak (issue 11): the dense square to t = 100 (100 times its preset's end) and the asymmetric
/// cloud to t = 20 (17x) at about 1000 particles: long free expansions end with a finite state and
/// momentum conserved to 1e-12 of its scale (the pair forces are antisymmetric term by term).
#[test]
fn soak_square_2d_dense_to_100_and_asymmetric_2d_to_20() {
    for (name, t_end) in [("square-2d-dense", 100.0), ("asymmetric-2d", 20.0)] {
        let mut s = preset(name).expect("preset").with_particles(1000).expect("rescale");
        s.t_end = t_end;
        let mut sim = build(&s, &RunOptions::default()).expect("build");
        let e = run(name, sim.as_mut(), 50).expect("the run stays finite");
        assert_eq!(sim.time(), t_end, "{name}: the run reaches its end");
        let p1 = momentum(&e.state);
        let dp = norm([p1[0] - e.p0[0], p1[1] - e.p0[1], p1[2] - e.p0[2]]);
        let scale: f64 = (0..e.state.len()).map(|i| e.state.masses[i] * norm(e.state.velocities[i])).sum();
        assert!(scale > 0.0 && dp <= 1e-12 * scale, "{name}: momentum changed by {dp:e}, scale {scale:e}");
    }
}

/// Particles 0 and 1 a hair apart (1e-12 h), particles 2 and 3 exactly on top of each other:
/// the density sum is fine (W(0) is finite) and a coincident pair exerts no force, so the run
/// goes on and the pairs are pushed apart by their neighbours. The energy budget is that of the
/// same cloud without the moved particles to 2% (measured dE/E -0.192 against -0.194 original,
/// -0.206 against -0.205 modern).
#[test]
fn near_coincident_and_coincident_particles() {
    for (scheme, s) in schemes(&square("coincident")) {
        let mut plain = build(&s, &RunOptions::default()).expect("build");
        let baseline = run("plain", plain.as_mut(), 1).expect("runs").energy_rel();
        let name = format!("coincident {scheme}");
        let opts = RunOptions::default();
        let mut sim = Simulation::<DVec2>::new(&s, &opts).expect("build");
        let p = &mut sim.particles;
        p[1].pos = p[0].pos + DVec2::new(1e-12 * p[0].h, 0.0);
        p[3].pos = p[2].pos;
        sim.refresh();
        let e = run(&name, &mut sim, 1).expect("the run stays finite");
        assert_conserved(&name, &e, baseline - 0.02, baseline + 0.02);
    }
}

fn few(dim: usize, count: u64) -> Scene {
    let mut s = square(&format!("few-{dim}d-{count}"));
    s.dim = dim;
    s.regions = vec![region(Shape::Box { min: vec![-0.05; dim], max: vec![0.05; dim] }, Layout::Random { count }, 1.0)];
    s
}

/// One particle in 1, 2 and 3 dimensions: it has only its self density, no force, and stays
/// where it is, at rest. The original method keeps its h (an isolated particle has no consistent
/// h, so none is imposed) and its energy exactly. The modern scheme's Newton–Raphson solve has no
/// root either (rho h^d = m sigma_d f(0) never equals m hfact^d); it once inflated h by orders of
/// magnitude in one step, draining the barotropic energy K rho^(gamma-1)/(gamma-1) (dE/E -0.93
/// in 1D, -0.995 in 2D, -0.9997 in 3D); a particle still alone after the widest search now keeps
/// its h, so both schemes conserve it exactly.
#[test]
fn one_particle() {
    for dim in 1..=3 {
        for (scheme, s) in schemes(&few(dim, 1)) {
            let name = format!("one {dim}D {scheme}");
            let mut sim = build(&s, &RunOptions::default()).expect("build");
            let x0 = sim.frame().positions[0];
            let e = run(&name, sim.as_mut(), 1).expect("one particle runs");
            assert_eq!(e.state.positions[0], x0, "{name}: the particle moved");
            assert_eq!(e.state.velocities[0], [0.0; 3]);
            assert_conserved(&name, &e, 0.0, 0.0);
        }
    }
}

/// Two particles in 1, 2 and 3 dimensions: momentum stays zero to round-off. In 1D they repel
/// and fly apart in a few large steps; there a consistent h exists (hfact = sigma_1 (1 + f(q)) has a
/// root) but the original method's relaxed h does not follow it, and the energy grows (measured
/// +0.35 original, +0.035 modern). In 2D and 3D no consistent h exists for two particles
/// (hfact^d > 2 sigma_d): the initial iteration grows h until the pair's density and pressure are
/// negligible and nothing moves (measured dE/E -0.017, -0.038 original; the modern scheme loses
/// the energy as for one particle, -0.995, -0.9997).
#[test]
fn two_particles() {
    for dim in 1..=3 {
        for (scheme, s) in schemes(&few(dim, 2)) {
            let name = format!("two {dim}D {scheme}");
            let mut sim = build(&s, &RunOptions::default()).expect("build");
            let e = run(&name, sim.as_mut(), 1).expect("two particles run");
            let (lo, hi) = match (scheme, dim) {
                (_, 1) => (0.0, 0.45),
                ("original", _) => (-0.05, 0.0),
                _ => (-1.0, 0.0),
            };
            assert_conserved(&name, &e, lo, hi);
        }
    }
}

/// A cold cloud (K = 1e-12: the sound speed is 1e-6 of the default) at rest: the pressure force
/// is 1e-12 of the usual, so nothing moves measurably and one step covers the run. The energy,
/// all internal, changes only through the first h update (measured 1.1e-7, 7.8e-8).
#[test]
fn cold_cloud_at_rest_stays_put() {
    let mut base = square("cold");
    base.physics.eos = Eos::Barotropic { k: 1e-12, gamma: 5.0 / 3.0 };
    for (scheme, s) in schemes(&base) {
        let name = format!("cold {scheme}");
        let mut sim = build(&s, &RunOptions::default()).expect("build");
        let x0 = sim.frame().positions;
        let e = run(&name, sim.as_mut(), 1).expect("a cold cloud runs");
        let moved =
            x0.iter().zip(&e.state.positions).map(|(a, b)| norm([a[0] - b[0], a[1] - b[1], 0.0])).fold(0.0, f64::max);
        assert!(moved < 1e-9, "{name}: moved {moved}");
        assert_conserved(&name, &e, -1e-6, 1e-6);
    }
}

/// A cold cloud in free fall onto its centre (v = -r, K = 1e-12): pressureless, every particle
/// would reach the origin at t = 1 together. Artificial viscosity stops the collapse, turning the
/// kinetic energy into (lost) heat, and the cloud re-expands. Measured dE/E -0.976 (original,
/// 11307 steps), -0.957 (modern, 2559 steps).
#[test]
fn cold_cloud_collapse_is_stopped_by_viscosity() {
    let mut base = square("cold-collapse");
    base.physics.eos = Eos::Barotropic { k: 1e-12, gamma: 5.0 / 3.0 };
    base.t_end = 1.5;
    for (scheme, s) in schemes(&base) {
        let name = format!("cold-collapse {scheme}");
        let opts = RunOptions::default();
        let mut sim = Simulation::<DVec2>::new(&s, &opts).expect("build");
        for p in &mut sim.particles {
            p.vel = p.pos * -1.0;
        }
        sim.refresh();
        match run(&name, &mut sim, 1) {
            Ok(e) => {
                assert_conserved(&name, &e, -0.99, 0.0);
                // re-expanding: the cloud is moving outward again
                let outward: f64 = (0..e.state.len())
                    .map(|i| {
                        e.state.masses[i]
                            * (e.state.positions[i][0] * e.state.velocities[i][0]
                                + e.state.positions[i][1] * e.state.velocities[i][1])
                    })
                    .sum();
                assert!(outward > 0.0, "{name}: sum m r.v = {outward}");
            }
            Err(e) => panic!("{name}: {e}"),
        }
    }
}

fn random_velocities<V: Point>(sim: &mut Simulation<V>, speed: f64, seed: u64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    for v in sim.particles.iter_mut().map(|p| &mut p.vel) {
        let mut c = [0.0; 3];
        for x in c.iter_mut().take(V::DIM) {
            *x = rng.random_range(-speed..speed);
        }
        *v = V::from_slice(&c);
    }
}

/// Random velocity fields of 1 and 10 times the sound speed in 2D and 3D: supersonic
/// collisions everywhere, which the viscosity dissipates. Measured dE/E (original, modern): speed 1
/// -0.30, -0.30 (2D), -0.21, -0.18 (3D); speed 10 -0.81, -0.76 (2D), -0.71, -0.62 (3D).
#[test]
fn random_velocity_fields() {
    for (speed, loss) in [(1.0, 0.4), (10.0, 0.9)] {
        let mut base = square("random-v");
        base.t_end = 0.2;
        for (scheme, s) in schemes(&base) {
            let name = format!("random-v 2D speed {speed} {scheme}");
            let opts = RunOptions::default();
            let mut sim = Simulation::<DVec2>::new(&s, &opts).expect("build");
            random_velocities(&mut sim, speed, 7);
            sim.refresh();
            let e = run(&name, &mut sim, 1).expect("stays finite");
            assert_conserved(&name, &e, -loss, 1e-3);
        }
        let mut base = preset("cloud-3d").expect("preset").with_particles(800).expect("rescale");
        base.t_end = 0.2;
        for (scheme, s) in schemes(&base) {
            let name = format!("random-v 3D speed {speed} {scheme}");
            let opts = RunOptions::default();
            let mut sim = Simulation::<DVec3>::new(&s, &opts).expect("build");
            random_velocities(&mut sim, speed, 8);
            sim.refresh();
            let e = run(&name, &mut sim, 1).expect("stays finite");
            assert_conserved(&name, &e, -loss, 1e-3);
        }
    }
}

/// Lengths times 1e6 and masses times 1e-6 (so densities times 1e-18 in 2D): with the same K the
/// sound speed scales by (1e-18)^((gamma-1)/2) = 1e-6, time by 1e12. In those units the run is the
/// same: the same number of steps, and positions and velocities equal to 1e-9 relative. The
/// modern scheme is run with its h tolerance at 1e-12: at the preset's 1e-4 the Newton–Raphson
/// iterations may stop one step apart at the two scales, which leaves differences of 1e-6 after
/// 80 steps (measured 9e-7); at 1e-12 they are 2e-12, so no constant in the solver carries a scale.
#[test]
fn scale_invariance() {
    for (scheme, mut base) in schemes(&square("scale")) {
        if let SchemeSpec::Modern(p) = &mut base.physics.scheme {
            p.tolerance = 1e-12;
        }
        let name = format!("scale {scheme}");
        let mut big = base.clone();
        let (length, mass): (f64, f64) = (1e6, 1e-6);
        let density = mass / length.powi(2);
        let Eos::Barotropic { gamma, .. } = base.physics.eos else { panic!("barotropic") };
        let time = length / density.powf(0.5 * (gamma - 1.0));
        for r in &mut big.regions {
            if let Shape::Box { min, max } = &mut r.shape {
                min.iter_mut().chain(max.iter_mut()).for_each(|x| *x *= length);
            }
            r.density *= density;
        }
        big.t_end *= time;
        let run_one = |s: &Scene| {
            let mut sim =
                build(s, &RunOptions { neighbours: NeighbourMethod::Kdtree, ..Default::default() }).expect("build");
            run(&name, sim.as_mut(), 1).expect("runs")
        };
        let a = run_one(&base);
        let b = run_one(&big);
        assert_eq!(a.steps, b.steps, "{name}: same number of steps");
        let speed = length / time;
        let (mut worst_x, mut worst_v) = (0.0f64, 0.0f64);
        let vmax = a.state.velocities.iter().map(|v| norm(*v)).fold(0.0, f64::max);
        for i in 0..a.state.len() {
            for k in 0..2 {
                worst_x = worst_x.max((b.state.positions[i][k] / length - a.state.positions[i][k]).abs());
                worst_v = worst_v.max((b.state.velocities[i][k] / speed - a.state.velocities[i][k]).abs() / vmax);
            }
        }
        assert!(worst_x < 1e-9 && worst_v < 1e-9, "{name}: positions differ by {worst_x:e}, velocities by {worst_v:e}");
        assert!((b.energy_rel() - a.energy_rel()).abs() < 1e-9);
        // the square cloud's own dissipation (measured -0.192 original, -0.206 modern)
        assert_conserved(&name, &b, -0.25, 1e-3);
    }
}
