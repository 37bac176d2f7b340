//! Periodic boxes (issue 12 item 5): a particle near or across a face sees the neighbours it
//! would see in the unwrapped (tiled) configuration, a uniform lattice at rest stays at rest,
//! results are bitwise identical across the neighbour searches and thread counts, and a
//! periodic Sedov blast conserves momentum to round-off within the Sedov verify bounds.

use crate::common;

use blastwave::domain::Domain;
use blastwave::neighbours::NeighbourMethod;
use blastwave::physics::Stepping;
use blastwave::scene::overrides::Override;
use blastwave::scene::presets::preset;
use blastwave::scene::{Boundary, Layout, Region, Scene, Shape};
use blastwave::solver::{RunOptions, Sim, Simulation};
use blastwave::space::{DVec2, Vector};
use blastwave::verify;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Lattice points a side of the periodic test box [0, 1)^2.
const SIDE: usize = 16;

/// A 2D scene with the physics of preset `physics_of` (blast and exact solution dropped): one
/// lattice region of `SIDE` points per unit length over the box `lo`..`hi`, periodic or free.
fn lattice(physics_of: &str, lo: f64, hi: f64, periodic: bool) -> Scene {
    let mut s = preset(physics_of).expect("preset");
    s.name = format!("lattice-{physics_of}");
    s.blast = None;
    s.exact = None;
    let ideal = s.physics.eos.has_energy();
    s.regions = vec![Region {
        shape: Shape::Box { min: vec![lo; 2], max: vec![hi; 2] },
        layout: Layout::Lattice { spacing: 1.0 / SIDE as f64 },
        density: 1.0,
        profile: None,
        velocity: Vec::new(),
        pressure: ideal.then_some(1.0),
    }];
    s.boundary = if periodic { Boundary::Periodic { lo: Vec::new(), hi: Vec::new() } } else { Boundary::Free };
    s.validate().expect("valid test scene");
    s
}

/// A disordered periodic state: positions on the lattice moved by up to 0.3 spacings (some
/// exactly on the faces), random velocities and smoothing lengths, in [0, 1)^2.
fn disorder(seed: u64) -> Vec<(DVec2, DVec2, f64)> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let dx = 1.0 / SIDE as f64;
    let mut out = Vec::new();
    for j in 0..SIDE {
        for i in 0..SIDE {
            let mut x = (i as f64 + 0.5 + rng.random_range(-0.3..0.3)) * dx;
            let y = (j as f64 + 0.5 + rng.random_range(-0.3..0.3)) * dx;
            if i == 0 && j % 4 == 0 {
                x = 0.0; // on the lower face
            }
            let v = DVec2::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3));
            let h = 1.2 * dx * rng.random_range(0.9..1.2);
            out.push((DVec2::new(x.rem_euclid(1.0), y.rem_euclid(1.0)), v, h));
        }
    }
    out
}

/// Sets the particles of `sim` to `state` (tiled `tiles` x `tiles` times, tile (a, b) shifted by
/// (a, b) - (tiles - 1) / 2 box lengths) and evaluates the derivatives.
fn place(sim: &mut Simulation<DVec2>, state: &[(DVec2, DVec2, f64)], tiles: usize) {
    assert_eq!(sim.particles.len(), state.len() * tiles * tiles);
    let off = (tiles as f64 - 1.0) / 2.0;
    for (k, p) in sim.particles.iter_mut().enumerate() {
        let (t, i) = (k / state.len(), k % state.len());
        let shift = DVec2::new((t % tiles) as f64 - off, (t / tiles) as f64 - off);
        let (x, v, h) = state[i];
        p.pos = x + shift;
        p.vel = v;
        p.h = h;
    }
    sim.refresh();
}

#[test]
fn a_particle_across_a_face_sees_the_neighbours_of_the_tiled_configuration() {
    // the original method (evolved h: the densities are those of the given h) and Monaghan–
    // Gingold viscosity (the random velocities make it act)
    let periodic = lattice("square-2d", 0.0, 1.0, true);
    let tiled = lattice("square-2d", -1.0, 2.0, false);
    let state = disorder(5);
    let opts = RunOptions { sort_every: 0, ..Default::default() };
    let mut a = Simulation::<DVec2>::new(&periodic, &opts).expect("periodic");
    let mut b = Simulation::<DVec2>::new(&tiled, &opts).expect("tiled");
    place(&mut a, &state, 1);
    place(&mut b, &state, 3);
    let centre = 4 * state.len(); // tile (1, 1): the unshifted copy, with a full neighbourhood
    let mut near_face = 0;
    for (i, p) in a.particles.iter().enumerate() {
        let q = &b.particles[centre + i];
        assert_eq!(p.pos, q.pos);
        let rel = |x: f64, y: f64, scale: f64| (x - y).abs() / scale;
        assert!(rel(p.rho, q.rho, q.rho) < 1e-12, "particle {i}: density {} against {} tiled", p.rho, q.rho);
        assert_eq!(p.neighbours, q.neighbours, "particle {i}: neighbours");
        let a_scale = q.acc.norm2().sqrt().max(1e-3);
        assert!(
            (p.acc - q.acc).norm2().sqrt() / a_scale < 1e-10,
            "particle {i}: force {:?} against {:?}",
            p.acc,
            q.acc
        );
        assert!(rel(p.dhdt, q.dhdt, q.dhdt.abs().max(1e-3)) < 1e-10, "particle {i}: dh/dt");
        let support = 2.0 * p.h;
        if p.pos.x < support || p.pos.x > 1.0 - support || p.pos.y < support || p.pos.y > 1.0 - support {
            near_face += 1;
        }
    }
    assert!(near_face > 100, "the test has particles whose support crosses a face ({near_face})");
}

#[test]
fn a_uniform_flow_crossing_the_faces_stays_the_lattice_at_rest() {
    // the original method: h evolves with the flow's divergence (zero) and relaxes to the
    // density, so every particle keeps the same h. (Newton–Raphson h, solved per particle to
    // |dh/h| < 1e-4, leaves differences of that order between equal particles, and forces of
    // 1e-6 of P/(rho h) that do not cancel: measured on this lattice with the modern scheme.)
    let mut rest = lattice("square-2d", 0.0, 1.0, true);
    rest.t_end = 0.5;
    let mut flow = rest.clone();
    flow.regions[0].velocity = vec![1.3, -0.7];
    let opts = RunOptions { max_steps: Some(40), ..Default::default() };
    let mut a = Simulation::<DVec2>::new(&rest, &opts).expect("rest");
    let mut b = Simulation::<DVec2>::new(&flow, &opts).expect("flow");
    let p_over_rho_h = 1.0 / (1.2 / SIDE as f64);
    for _ in 0..40 {
        a.step().expect("step at rest");
        b.step().expect("step in flow");
    }
    assert!(b.time() > 0.2, "the flow has crossed a face: t = {}", b.time());
    for p in &a.particles {
        // forces cancel to round-off: the lattice stays at rest
        assert!(p.acc.norm2().sqrt() < 1e-9 * p_over_rho_h, "particle {}: acceleration {:?}", p.id, p.acc);
        assert!(p.vel.norm2().sqrt() < 1e-10, "particle {}: velocity {:?}", p.id, p.vel);
        assert!((p.rho - a.particles[0].rho).abs() < 1e-12, "particle {}: density {}", p.id, p.rho);
    }
    let (rho, h) = (a.particles[0].rho, a.particles[0].h);
    let v = DVec2::new(1.3, -0.7);
    let mut at_rest = vec![DVec2::ZERO; a.particles.len()];
    for p in &a.particles {
        at_rest[p.id as usize] = p.pos;
    }
    let mut wrapped = 0;
    for p in &b.particles {
        // where the lattice point has flowed to, brought back into the box
        let free = at_rest[p.id as usize] + v * b.time();
        let d = p.pos - free;
        for k in 0..2 {
            let turns = d.get(k).round();
            assert!((d.get(k) - turns).abs() < 1e-9, "particle {}: at {:?}, flowed to {free:?}", p.id, p.pos);
            wrapped += usize::from(turns != 0.0);
        }
        for k in 0..2 {
            assert!((0.0..1.0).contains(&p.pos.get(k)), "particle {}: wrapped into the box {:?}", p.id, p.pos);
        }
        assert!((p.rho - rho).abs() < 1e-10 * rho, "particle {}: density {} against {rho} at rest", p.id, p.rho);
        assert!((p.h - h).abs() < 1e-10 * h, "particle {}: h {} against {h}", p.id, p.h);
        assert!(p.acc.norm2().sqrt() < 1e-9 * p_over_rho_h, "particle {}: acceleration {:?}", p.id, p.acc);
        assert!((p.vel - v).norm2().sqrt() < 1e-10, "particle {}: velocity {:?}", p.id, p.vel);
    }
    assert!(wrapped > SIDE * SIDE / 4, "particles wrapped across a face: {wrapped}");
}

/// The snapshot of `scene` after `steps` steps at `threads` threads with `method`.
fn snapshot(scene: &Scene, threads: usize, method: NeighbourMethod, steps: u64) -> String {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let opts = RunOptions { neighbours: method, max_steps: Some(steps), ..Default::default() };
    String::from_utf8(pool.install(|| common::run_snapshot(scene, &opts))).expect("utf8")
}

fn assert_bitwise(scene: &Scene, steps: u64) {
    let one = snapshot(scene, 1, NeighbourMethod::Kdtree, steps);
    assert!(one.lines().count() > 200, "{}", scene.name);
    assert_eq!(one, snapshot(scene, 2, NeighbourMethod::Kdtree, steps), "{}: 1 vs 2 threads", scene.name);
    assert_eq!(one, snapshot(scene, 2, NeighbourMethod::Cells, steps), "{}: kdtree vs cells", scene.name);
    assert_eq!(one, snapshot(scene, 1, NeighbourMethod::Brute, steps), "{}: kdtree vs brute", scene.name);
}

#[test]
fn periodic_runs_are_bitwise_identical_across_searches_and_threads() {
    // individual steps keep the neighbour index between builds while the flow wraps particles
    // across the faces: the index must stay a superset (brute force keeps none)
    // (18 a side: a blast's box must be 7.25 supports wide)
    let mut flow = lattice("sedov-2d", 0.0, 1.125, true);
    flow.regions[0].velocity = vec![1.3, -0.7];
    flow.blast = Some(blastwave::scene::Blast { energy: 0.2, center: vec![0.95, 0.5], width: None, measured: None });
    flow.t_end = 0.3;
    assert!(matches!(flow.physics.stepping, Stepping::Individual { .. }));
    assert_bitwise(&flow, 60);
    // the original method and leapfrog, global steps
    let mut square = lattice("square-2d", 0.0, 1.0, true);
    square.regions[0].velocity = vec![0.5, 0.25];
    square.regions.push(Region {
        shape: Shape::Ball { center: vec![0.9, 0.1], radius: 0.2 },
        layout: Layout::Lattice { spacing: 0.7 / SIDE as f64 },
        density: 2.0,
        profile: None,
        velocity: Vec::new(),
        pressure: None,
    });
    assert_bitwise(&square, 25);
}

#[test]
fn periodic_sedov_conserves_momentum_to_round_off_within_the_verify_bounds() {
    let periodic = Override::parse("boundary.kind=periodic").expect("override");
    for (name, n) in [("sedov-2d", 2025u64), ("sedov-3d", 5832)] {
        let case = verify::case(name).expect("case");
        let o = verify::run_case(case, Some(n), std::slice::from_ref(&periodic), &RunOptions::default());
        eprintln!("{}", verify::table_row(&o));
        assert!(o.pass, "{name} periodic: {:?}", o.reason);
        let m = o.metrics;
        let dp = m.momentum_abs_err.expect("momentum");
        assert!(dp <= 1e-12 * m.momentum_scale, "{name} periodic: |dp| {dp:e} against sum m|v| {:e}", m.momentum_scale);
    }
}

#[test]
fn a_bad_periodic_box_is_refused_with_the_condition_that_failed() {
    let refuse = |sets: &[&str]| -> String {
        let o: Vec<Override> = sets.iter().map(|s| Override::parse(s).expect("override")).collect();
        let e = blastwave::scene::overrides::apply(&preset("sedov-2d").expect("preset"), &o).expect_err("refused");
        assert_eq!(e.exit_code(), 2, "{e}");
        let msg = e.to_string();
        assert_eq!(msg.lines().count(), 1, "{msg}");
        msg
    };
    let e = refuse(&["boundary={ kind = \"periodic\", lo = [-0.5, -0.5], hi = [0.5, -0.5] }"]);
    assert!(e.contains("hi > lo"), "{e}");
    let e = refuse(&["boundary={ kind = \"periodic\", lo = [-0.4, -0.5], hi = [0.5, 0.5] }"]);
    assert!(e.contains("region[0]") && e.contains("not inside"), "{e}");
    let e = refuse(&["boundary={ kind = \"periodic\", lo = [-0.5, -0.5], hi = [0.5, inf] }"]);
    assert!(e.contains("boundary.hi must be finite"), "{e}");
    let e = refuse(&["boundary={ kind = \"periodic\", lo = [-0.5, -0.5] }"]);
    assert!(e.contains("both lo and hi"), "{e}");
    let e = refuse(&["boundary.kind=periodic", "region.0.layout.spacing=0.3"]);
    assert!(e.contains("kernel supports"), "{e}");
    let e = refuse(&["boundary.kind=toroidal"]);
    assert!(e.contains("boundary") && e.contains("periodic"), "{e}");
    // a free scene is written as before: no [boundary] in its TOML
    let s = preset("sedov-2d").expect("preset");
    assert!(!s.to_toml().contains("boundary"));
    let p = blastwave::scene::overrides::apply(&s, &[Override::parse("boundary.kind=periodic").expect("o")])
        .expect("periodic sedov");
    assert!(p.to_toml().contains("[boundary]\nkind = \"periodic\""), "{}", p.to_toml());
    assert_eq!(Scene::from_toml(&p.to_toml(), "test").expect("parses back"), p);
    assert!(matches!(p.domain::<DVec2>(), Domain::Periodic(_)));
}

/// A cloud released in a box twice its width: the supports at its thinning edge grow until
/// a group's search reaches half the box, where the nearest copy of a neighbour is no longer
/// the only one within reach; the run stops there (exit 3 from the command line) naming the
/// particle of largest h, instead of going on with a neighbour missed or summed twice. (A blast
/// in a fixed box under 7.25 supports, which would do the same, is refused before it runs.)
#[test]
fn a_search_reaching_half_the_box_stops_the_run_naming_the_widest_particle() {
    let sets = ["boundary.kind=periodic", "boundary.lo=[-1.0,-1.0]", "boundary.hi=[1.0,1.0]"];
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).expect("override")).collect();
    let scene = blastwave::scene::overrides::apply(&preset("square-2d").expect("preset"), &sets).expect("periodic");
    let blast = blastwave::scene::overrides::apply(&preset("sedov-2d").expect("preset"), &sets[..1])
        .expect("periodic")
        .with_particles(17 * 17)
        .expect_err("a blast in a box of 7.08 supports");
    assert!(blast.to_string().contains("too small for a blast"), "{blast}");
    let mut sim = Simulation::<DVec2>::new(&scene, &RunOptions::default()).expect("a box wide enough to start");
    let mut stopped = None;
    while !sim.finished() {
        if let Err(e) = sim.step() {
            stopped = Some(e);
            break;
        }
    }
    match stopped {
        Some(blastwave::error::Error::Numerical { step, particle, quantity, value, .. }) => {
            eprintln!("stopped at step {step}: particle {particle}, h = {value}");
            assert!(step >= 1, "the set-up passed the box's own check");
            assert!(quantity.contains("half the periodic box"), "{quantity}");
            let widest = sim.particles.iter().max_by(|a, b| a.h.total_cmp(&b.h)).expect("particles");
            assert_eq!((particle, value), (widest.id, widest.h));
        }
        other => panic!("expected the reach guard to stop the run, got {other:?}"),
    }
}
