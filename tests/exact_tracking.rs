//! The gas balls track the exact homologous solution R(t) (DESIGN 6) at test resolution.

use blastwave::driver::Observer;
use blastwave::exact::GasBall;
use blastwave::frame::Frame;
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, Sim, build};

/// Radius from the mass-weighted second moment: <r^2> = R^2 d / (d + 2n + 2).
fn moment_radius(frame: &Frame, masses: &[f64], dim: usize, n: f64) -> f64 {
    let mut s = 0.0;
    let mut m = 0.0;
    let mut c = [0.0; 3];
    for (x, mi) in frame.positions.iter().zip(masses) {
        for k in 0..3 {
            c[k] += mi * x[k];
        }
        m += mi;
    }
    for ck in &mut c {
        *ck /= m;
    }
    for (x, mi) in frame.positions.iter().zip(masses) {
        let r2: f64 = (0..3).map(|k| (x[k] - c[k]).powi(2)).sum();
        s += mi * r2;
    }
    (s / m * (dim as f64 + 2.0 * n + 2.0) / dim as f64).sqrt()
}

/// Compares the moment radius with the exact one at t = 0.25, 0.5, 0.75 and 1.
struct Tracker<'a> {
    name: &'a str,
    dim: usize,
    n: f64,
    exact: GasBall,
    next: f64,
    checked: usize,
}

impl Observer for Tracker<'_> {
    fn wants_frame(&self, _step: u64, _last: bool) -> bool {
        true
    }
    fn observe(&mut self, sim: &dyn Sim, frame: Option<&Frame>) -> blastwave::Result<()> {
        let Some(frame) = frame else { return Ok(()) };
        if sim.time() >= self.next - 1e-12 {
            let r_sph = moment_radius(frame, &frame.masses, self.dim, self.n);
            let r_exact = self.exact.radius(sim.time()).0;
            let rel = (r_sph - r_exact) / r_exact;
            assert!(rel.abs() < 0.02, "{} t = {}: R {r_sph} vs exact {r_exact} ({rel:+e})", self.name, sim.time());
            self.checked += 1;
            self.next += 0.25;
        }
        Ok(())
    }
}

fn track(name: &str, particles: u64) {
    let scene = preset(name).expect("preset").with_particles(particles).expect("rescale");
    let dim = scene.dim;
    let gamma = 5.0 / 3.0;
    let n = 1.0 / (gamma - 1.0);
    let exact = GasBall::new(dim, gamma, 0.6, 1.0, 1.0);
    let mut sim = build(&scene, &RunOptions::default()).expect("build");
    let mut tracker = Tracker { name, dim, n, exact, next: 0.25, checked: 0 };
    blastwave::driver::run(sim.as_mut(), &mut [&mut tracker], &|| false).expect("run");
    let checked = tracker.checked;
    assert_eq!(checked, 4, "checked at t = 0.25, 0.5, 0.75, 1");
    // the ball really expanded
    assert!(exact.radius(1.0).0 > 1.5);
}

#[test]
fn gas_ball_2d_tracks_exact_radius() {
    track("gas-ball-2d", 1000);
}

#[test]
fn gas_ball_3d_tracks_exact_radius() {
    track("gas-ball-3d", 2500);
}

#[test]
fn gas_ball_1d_tracks_exact_radius() {
    track("gas-ball-1d", 200);
}
