//! The modern scheme (ideal gas, Newton–Raphson h with grad-h terms, signal-velocity viscosity
//! with the Cullen–Dehnen switch, conductivity, KDK) against the shock problems' exact solutions,
//! and the barotropic path left bitwise as it was before the scheme was added.

use crate::common;

use blastwave::exact::Sedov;
use blastwave::physics::Stepping;
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, Sim, build};

fn run_to_end(name: &str, particles: u64) -> Box<dyn Sim> {
    let scene = preset(name).expect("preset").with_particles(particles).expect("rescale");
    let mut sim = build(&scene, &RunOptions::default()).expect("build");
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    sim
}

#[test]
fn sod_1d_density_within_l1_bound() {
    // measured 7.6e-3 at 400 particles (and 2.5e-3 at PySPH's 1440, t = 0.15)
    let sim = run_to_end("sod-1d", 400);
    let scene = preset("sod-1d").expect("preset");
    let exact = blastwave::reference::for_scene(&scene).expect("exact").expect("sod has an exact solution");
    let l1 = blastwave::reference::l1_density(exact.as_ref(), &sim.frame()).expect("particles in the region");
    assert!(l1 < 0.012, "L1 density over |x| < 0.4: {l1:e}");
    assert!(l1 > 1e-4, "a shock tube cannot be this exact at 400 particles: {l1:e}");
}

/// Radius of the radial bin of highest mean density (bins 0.01 wide).
fn density_peak_radius(sim: &dyn Sim) -> f64 {
    let f = sim.frame();
    let nb = 60;
    let mut sum = vec![0.0; nb];
    let mut cnt = vec![0usize; nb];
    for (x, rho) in f.positions.iter().zip(f.density()) {
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let k = (r / 0.01) as usize;
        if k < nb {
            sum[k] += rho;
            cnt[k] += 1;
        }
    }
    let k =
        (0..nb).filter(|&k| cnt[k] > 0).max_by(|&a, &b| (sum[a] / cnt[a] as f64).total_cmp(&(sum[b] / cnt[b] as f64)));
    (k.expect("particles") as f64 + 0.5) * 0.01
}

#[test]
fn sedov_2d_shock_radius_and_energy() {
    let scene = preset("sedov-2d").expect("preset").with_particles(2304).expect("rescale");
    let mut sim = build(&scene, &RunOptions::default()).expect("build");
    let e0 = sim.diagnostics().total;
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    let rs = Sedov::new(2, 5.0 / 3.0, 1.0, 1.0).expect("sedov").shock_radius(sim.time());
    let peak = density_peak_radius(sim.as_ref());
    // measured -2.7% on this 48 x 48 lattice
    assert!(((peak - rs) / rs).abs() < 0.05, "density peak at {peak}, exact shock {rs}");
    let e = sim.diagnostics().total;
    // measured 8.9e-4
    assert!(((e - e0) / e0).abs() < 1e-3, "energy {e0} -> {e}");
}

#[test]
fn cullen_dehnen_switch_stays_at_floor_in_smooth_flow_and_rises_at_the_shock() {
    let scene = preset("sod-1d").expect("preset").with_particles(400).expect("rescale");
    let mut sim = build(&scene, &RunOptions::default()).expect("build");
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    let f = sim.frame();
    let alpha = f.values("alpha").expect("alpha is per particle");
    let shock = 0.3504; // exact shock position at t = 0.2 (x0 = 0)
    let (mut smooth_max, mut shock_max) = (0.0f64, 0.0f64);
    for i in 0..f.len() {
        let x = f.positions[i][0];
        if (-0.7..-0.3).contains(&x) {
            smooth_max = smooth_max.max(alpha[i]);
        }
        if (x - shock).abs() < 0.03 {
            shock_max = shock_max.max(alpha[i]);
        }
    }
    assert!(smooth_max < 0.1, "undisturbed gas: alpha up to {smooth_max}");
    assert!(shock_max > 0.5, "at the shock: alpha only {shock_max}");
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

#[test]
fn barotropic_runs_bitwise_unchanged_by_the_modern_scheme() {
    // FNV-1a of the snapshots written by the solver before the modern scheme was added
    // (commit 7801e30), for the same runs
    let cases: [(&str, u64, u64, blastwave::neighbours::NeighbourMethod, u64); 3] = [
        ("square-2d", 300, 40, blastwave::neighbours::NeighbourMethod::Kdtree, 0x1e46_e142_b6fa_588c),
        ("gas-ball-3d", 1500, 10, blastwave::neighbours::NeighbourMethod::Kdtree, 0x15cf_96c2_fc45_b5d3),
        ("vacuum-1d", 400, 60, blastwave::neighbours::NeighbourMethod::Cells, 0xb9f5_e9ff_1ace_c289),
    ];
    for (name, n, steps, neighbours, want) in cases {
        let mut scene = preset(name).expect("preset");
        if scene.estimated_particles().round() as u64 != n {
            scene = scene.with_particles(n).expect("rescale");
        }
        let buf =
            common::run_snapshot(&scene, &RunOptions { neighbours, max_steps: Some(steps), ..Default::default() });
        assert_eq!(fnv1a(&buf), want, "{name}: snapshot differs from the pre-modern solver");
    }
}

#[test]
fn modern_presets_bitwise_unchanged_by_the_scheme_seam() {
    // FNV-1a of the snapshots written by the solver before the loops moved behind the scheme seam
    // (commit 7a98680), for the same runs; sedov-2d's since stop 44, whose narrower density
    // search (MARGIN 1.25 -> 1.05 supports) is also the upper end of the Newton-Raphson bracket:
    // a step past it is bisected, and an h that ends near it is solved again over a wider search,
    // so a few h take another path to the same tolerance (7a98680's: 0x93be_30e2_c799_5f94; the
    // other two runs are unchanged)
    let cases: [(&str, u64, u64, u64); 3] = [
        ("sod-1d", 400, 80, 0x68f2_e58b_d880_8ee4),
        ("sedov-2d", 1024, 40, 0xe18c_4cc5_28e4_ec3e),
        ("sedov-3d", 1000, 20, 0x6d22_518f_3f8a_1199),
    ];
    for (name, n, steps, want) in cases {
        // sedov-3d pinned before it moved into a periodic box
        let base = if name == "sedov-3d" { common::free_sedov_3d() } else { preset(name).expect("preset") };
        let mut scene = base.with_particles(n).expect("rescale");
        // pinned before the presets moved to individual stepping
        scene.physics.stepping = Stepping::Global;
        let buf = common::run_snapshot(&scene, &RunOptions { max_steps: Some(steps), ..Default::default() });
        assert_eq!(fnv1a(&buf), want, "{name}: snapshot differs from the solver before the seam");
    }
}
