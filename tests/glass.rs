//! The `glass` layout (issue 12, item 4): a random start relaxed by a damped SPH pressure to a
//! settled arrangement, cached on disk by its content hash. Small boxes only (a few hundred
//! particles); the Sedov 3D comparison of glass against the lattice is a `verify` run
//! (`sedov-3d-glass`).

use std::path::PathBuf;

use blastwave::scene::glass::{self, unit_glass};
use blastwave::scene::{Layout, Scene, presets};
use blastwave::solver::{RunOptions, build};

fn temp_dir(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("bw-glass-test-{tag}-{}", std::process::id()))
}

/// Smallest distance between two points of `pts` in 2D, over the mean spacing 1.
fn closest_pair(pts: &[[f64; 3]]) -> f64 {
    let mut best = f64::INFINITY;
    for (i, p) in pts.iter().enumerate() {
        for q in &pts[i + 1..] {
            best = best.min((p[0] - q[0]).hypot(p[1] - q[1]));
        }
    }
    best
}

#[test]
fn relaxation_settles_the_density_and_the_cache_returns_it_at_once() {
    let dir = temp_dir("settle");
    let n = [16, 16, 1];
    let (made, stats) = unit_glass(2, n, 7, Some(&dir)).expect("glass");
    assert!(!stats.cached);
    assert_eq!((made.len(), stats.particles), (256, 256));
    let (before, after) = stats.density_scatter;
    // a Poisson start scatters the SPH density by tens of per cent; the glass by a few
    assert!(before > 0.1, "random start scatter {before}");
    assert!(after < 0.35 * before && after < 0.05, "density scatter {before:.4} -> {after:.4}");
    // no two particles closer than a third of the spacing (a random start has much closer pairs)
    let d = closest_pair(&made);
    assert!(d > 0.35, "closest pair {d}");
    assert!(made.iter().all(|p| (0.0..=16.0).contains(&p[0]) && (0.0..=16.0).contains(&p[1])));

    let started = std::time::Instant::now();
    let (again, stats) = unit_glass(2, n, 7, Some(&dir)).expect("cached glass");
    assert!(stats.cached, "the second call reads the cache");
    assert_eq!(again, made, "bit for bit");
    assert!(started.elapsed().as_secs_f64() < 0.5, "the cache is read at once");
    // another seed is another glass
    let (other, _) = unit_glass(2, n, 8, None).expect("glass");
    assert_ne!(other, made);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_scene_with_a_glass_layout_runs_with_the_region_mass() {
    // sedov-2d's box at a coarse spacing, laid as glass instead of a lattice (the glass is
    // cached in the user's cache directory, as a run's would be)
    let mut s: Scene = presets::preset("sedov-2d").expect("preset");
    s.regions[0].layout = Layout::Glass { spacing: 1.0 / 20.0 };
    s.t_end *= 0.1;
    s.validate().expect("valid");
    let (pts, cell_volume) = glass::positions(&s, 0, &s.regions[0], 1.0 / 20.0).expect("positions");
    assert_eq!(pts.len(), 400);
    assert!((cell_volume - 1.0 / 400.0).abs() < 1e-12);
    let mut sim = build(&s, &RunOptions::default()).expect("build");
    let f = sim.frame();
    let mass: f64 = f.masses.iter().sum();
    assert!((mass - 1.0).abs() < 1e-12, "the box's mass is density x area: {mass}");
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
}
