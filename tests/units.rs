//! Physical units (issue 12, item 2): `[units]` are labels, and every tolerance and floor of the
//! solver is scale-free, so a scene rescaled to other units gives the same dimensionless result.
//!
//! The Sedov 2D blast at a few hundred particles is run as it is and rescaled by L = 1e3 in
//! length and T = 1e-2 in time, with the density kept (mass unit M = L^d): positions scale by
//! L, velocities by L/T, masses by L^d, energies by M L^2 / T^2, pressures and u by L^2 / T^2.
//! The rescaled run must take the same steps and end in the same state divided by its units.

use blastwave::driver;
use blastwave::frame::Frame;
use blastwave::scene::{Scene, Shape, Units, presets};
use blastwave::solver::{RunOptions, build};

const L: f64 = 1e3;
const T: f64 = 1e-2;

fn run(scene: &Scene) -> Frame {
    let mut sim = build(scene, &RunOptions::default()).expect("build");
    driver::run_to_end(sim.as_mut()).expect("run");
    sim.frame()
}

/// A small Sedov 2D scene (about 600 particles, to a quarter of its end time).
fn small_sedov() -> Scene {
    let mut s = presets::preset("sedov-2d").expect("preset").with_particles(600).expect("rescale");
    s.t_end *= 0.25;
    s
}

/// `s` in units of length L, time T and mass L^d (density unchanged).
fn rescaled(s: &Scene) -> Scene {
    let d = s.dim as i32;
    let (v, e_specific, energy) = (L / T, (L / T).powi(2), L.powi(d) * (L / T).powi(2));
    let mut r = s.clone();
    r.t_end *= T;
    for region in &mut r.regions {
        match &mut region.shape {
            Shape::Box { min, max } => min.iter_mut().chain(max.iter_mut()).for_each(|x| *x *= L),
            Shape::Ball { center, radius } => {
                center.iter_mut().for_each(|x| *x *= L);
                *radius *= L;
            }
            Shape::Ellipsoid { center, semi_axes } => {
                center.iter_mut().chain(semi_axes.iter_mut()).for_each(|x| *x *= L)
            }
        }
        match &mut region.layout {
            blastwave::scene::Layout::Lattice { spacing } | blastwave::scene::Layout::Glass { spacing } => {
                *spacing *= L
            }
            blastwave::scene::Layout::Random { .. } => {}
        }
        region.velocity.iter_mut().for_each(|x| *x *= v);
        if let Some(p) = &mut region.pressure {
            *p *= e_specific;
        }
    }
    if let Some(b) = &mut r.blast {
        b.energy *= energy;
        b.center.iter_mut().for_each(|x| *x *= L);
    }
    if let Some(blastwave::scene::ExactSpec::Sedov { energy: e, .. }) = &mut r.exact {
        *e *= energy;
    }
    r.units = Some(Units { length: "mm".into(), time: "ds".into(), mass: "g".into(), energy: "nJ".into() });
    r
}

/// Largest |a - b| / scale over the particles (matched by position order: both runs lay the same
/// lattice, so the same particle sits at the same index).
fn worst(a: &[[f64; 3]], b: &[[f64; 3]], unit: f64, scale: f64) -> f64 {
    a.iter().zip(b).flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k] / unit).abs() / scale)).fold(0.0, f64::max)
}

#[test]
fn a_sedov_blast_rescaled_to_other_units_gives_the_same_dimensionless_result() {
    let s = small_sedov();
    let r = rescaled(&s);
    r.validate().expect("the rescaled scene is valid");
    let (a, b) = (run(&s), run(&r));
    assert_eq!(a.step(), b.step(), "the same number of steps");
    assert_eq!(a.len(), b.len());
    assert!((b.time() / T / a.time() - 1.0).abs() < 1e-12, "{} vs {}", a.time(), b.time());
    let spacing = (1.0 / a.len() as f64).sqrt();
    let vmax = a.velocities.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
    let dx = worst(&a.positions, &b.positions, L, spacing);
    let dv = worst(&a.velocities, &b.velocities, L / T, vmax);
    assert!(dx < 1e-6 && dv < 1e-6, "positions differ by {dx:e} spacings, velocities by {dv:e} of the largest");
    let (rho_a, rho_b) = (a.density(), b.density());
    let rho_max = rho_a.iter().copied().fold(0.0, f64::max);
    let drho = rho_a.iter().zip(rho_b).map(|(x, y)| (x - y).abs() / rho_max).fold(0.0, f64::max);
    assert!(drho < 1e-6, "densities differ by {drho:e} of the largest");
    let energy = L.powi(2) * (L / T).powi(2);
    let de = (b.diagnostics.total / energy / a.diagnostics.total - 1.0).abs();
    // measured: positions 3.4e-7 spacings, velocities 3.5e-7, densities 7.4e-8, total energy
    // 1.4e-9 apart: the round-off of 1e3 and 1e-2 (not powers of two), grown over the steps
    assert!(de < 1e-8, "total energy differs by {de:e}");
}

#[test]
fn units_are_labels_a_scene_with_them_runs_the_same() {
    let s = small_sedov();
    let mut with = s.clone();
    with.units = Some(Units::default());
    let text = with.to_toml();
    assert!(text.contains("[units]"), "{text}");
    let back = Scene::from_toml(&text, "test").expect("round trip");
    assert_eq!(back.units, Some(Units::default()));
    let (a, b) = (run(&s), run(&back));
    assert_eq!(a.step(), b.step());
    assert_eq!(a.positions, b.positions, "bit for bit");
    assert_eq!(a.density(), b.density());
}
