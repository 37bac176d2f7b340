//! The bridge between a scene and its exact solution (src/exact/): which solution applies, the
//! coordinate it is a function of, where it is valid, and the L1 error of an observed state
//! against it (DESIGN 6: L1 = mean_i |f_i - f_exact(r_i)| / max f_exact over the region the case
//! states). Every exact solution is one [`Exact`] implementation (in `solutions.rs`); verify, bench
//! and the recorder see only the trait.
//!
//! Most solutions are radial (or planar in 1D): a function of signed x in 1D and of |r| about
//! the origin otherwise, with the velocity along that coordinate. A solution that is not (Dyson's
//! ellipsoid) says so through [`ExactAt::coordinate`] (its own coordinate of a position: the
//! ellipsoidal radius) and [`ExactAt::velocity_at`] (the velocity as a vector); every norm here
//! uses [`coordinate`], so it takes the particles' coordinates the solution's way.

mod solutions;

pub use solutions::{DYSON_L1_FRACTION, GAS_BALL_L1_FRACTION, RIEMANN_L1_HALF_WIDTH, SEDOV_L1_RADIUS};

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::physics::Eos;
use crate::scene::{ExactSpec, Scene};

/// The exact state at one point (simulation units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactState {
    /// Density.
    pub density: f64,
    /// Velocity along the coordinate (radial, or x in 1D).
    pub velocity: f64,
    /// Pressure.
    pub pressure: f64,
}

/// An exact solution evaluated at one time: the state as a function of the coordinate (cheap to
/// call per particle; any time-dependent integration is done once, when it is made).
pub trait ExactAt {
    /// The state at coordinate `x` (signed x in 1D, the radius otherwise, or the solution's own
    /// coordinate, see [`ExactAt::coordinate`]).
    fn state(&self, x: f64) -> ExactState;
    /// Exact density at `x`.
    fn density(&self, x: f64) -> f64 {
        self.state(x).density
    }
    /// The solution's own coordinate of the position `p` (components past the dimension zero),
    /// for a solution that is not radial; `None` (the default): the frame's coordinate, signed x
    /// in 1D and |r| about the origin otherwise.
    fn coordinate(&self, _p: &[f64; 3]) -> Option<f64> {
        None
    }
    /// The exact velocity vector at `p`, for a solution whose velocity is not along its
    /// coordinate; `None` (the default): [`ExactState::velocity`] along x in 1D, radial otherwise.
    fn velocity_at(&self, _p: &[f64; 3]) -> Option<[f64; 3]> {
        None
    }
    /// The range of exact speeds at coordinate `x`, for a solution whose speed is not a function
    /// of its coordinate (Dyson: the ellipsoidal radius `s` carries speeds from `s` times the
    /// slowest to `s` times the fastest semi-axis rate); `None` (the default): a single value.
    fn speed_range(&self, _x: f64) -> Option<(f64, f64)> {
        None
    }
}

/// The coordinate of particle `i` of `frame` that the solution `at` is a function of.
pub fn coordinate(at: &dyn ExactAt, frame: &Frame, i: usize) -> f64 {
    at.coordinate(&frame.positions[i]).unwrap_or_else(|| frame.coordinate(i))
}

/// The exact velocity vector at particle `i` of `frame`: [`ExactAt::velocity_at`], or the
/// coordinate's velocity along x (1D) or r_hat.
pub fn velocity_vector(at: &dyn ExactAt, frame: &Frame, i: usize) -> [f64; 3] {
    let p = frame.positions[i];
    if let Some(v) = at.velocity_at(&p) {
        return v;
    }
    let x = frame.coordinate(i);
    let v = at.state(x).velocity;
    if frame.dim == 1 {
        [v, 0.0, 0.0]
    } else if x > 0.0 {
        [v * p[0] / x, v * p[1] / x, v * p[2] / x]
    } else {
        [0.0; 3]
    }
}

/// An exact solution a scene is compared with.
pub trait Exact: Send + Sync + std::fmt::Debug {
    /// Its name, for messages.
    fn name(&self) -> &'static str;
    /// The solution at time `t`.
    fn at(&self, t: f64) -> Box<dyn ExactAt + '_>;
    /// The exact front at time `t`: the ball radius, the vacuum front, the right-moving shock or
    /// the blast's shock radius.
    fn front(&self, t: f64) -> Option<f64>;
    /// Coordinate range where the L1 error is measured at time `t`.
    fn l1_region(&self, t: f64) -> (f64, f64);
    /// Coordinate range to draw the exact curve over, covering the particle coordinates
    /// `lo..hi`.
    fn profile_range(&self, lo: f64, hi: f64, t: f64) -> (f64, f64);
    /// The exact mass-weighted mean of |r - r_com|^2 at `t`, where the solution has one (the
    /// gas balls: their front is measured by it).
    fn mean_r2(&self, _t: f64) -> Option<f64> {
        None
    }
    /// The name of the profile coordinate in a `dim`-dimensional scene ("x" in 1D, "r"
    /// otherwise; the solution's own where it has one).
    fn coordinate_name(&self, dim: usize) -> &'static str {
        if dim == 1 { "x" } else { "r" }
    }
    /// The energy of a blast solution (the Sedov–Taylor blast's E).
    fn blast_energy(&self) -> Option<f64> {
        None
    }
    /// The exact semi-axes `a_k(t)` of an ellipsoidal solution (zero past the dimension).
    fn semi_axes(&self, _t: f64) -> Option<[f64; 3]> {
        None
    }
    /// The exact mass-weighted second moments `<(x_k - x_com,k)^2>` per axis at `t`, where the
    /// solution has them (the ellipsoid: its semi-axes are measured by them).
    fn second_moments(&self, _t: f64) -> Option<[f64; 3]> {
        None
    }
}

/// The exact solution of `scene`, if it names one.
pub fn for_scene(scene: &Scene) -> Result<Option<Box<dyn Exact>>> {
    let Some(spec) = &scene.exact else { return Ok(None) };
    let bad = |why: String| Error::input(format!("scene '{}': exact solution: {why}", scene.name));
    let eos = scene.physics.eos;
    let solution: Box<dyn Exact> = match (spec.clone(), eos) {
        (ExactSpec::Riemann { left, right, x0 }, Eos::IdealGas { gamma }) => {
            Box::new(solutions::Riemann::new(left, right, gamma, x0).map_err(bad)?)
        }
        (ExactSpec::Sedov { energy, rho0 }, Eos::IdealGas { gamma }) => {
            Box::new(solutions::Sedov::new(scene.dim, gamma, energy, rho0).map_err(bad)?)
        }
        (ExactSpec::GasBall { rho_c0, r0 }, Eos::Barotropic { k, gamma }) => {
            Box::new(solutions::GasBall::new(scene.dim, gamma, k, rho_c0, r0))
        }
        (ExactSpec::PlanarRelease { rho0, x0 }, Eos::Barotropic { k, gamma }) => {
            let x_left = scene.regions.iter().map(|r| r.shape.bounds().0[0]).fold(f64::INFINITY, f64::min);
            Box::new(solutions::PlanarRelease::new(gamma, k, rho0, x0, x_left))
        }
        (ExactSpec::Riemann { .. } | ExactSpec::Sedov { .. }, _) => {
            return Err(bad("this solution needs an ideal-gas EOS".into()));
        }
        (ExactSpec::Dyson { rho_c0, semi_axes }, Eos::Barotropic { k, gamma }) => {
            Box::new(solutions::Dyson::new(gamma, k, rho_c0, &semi_axes).map_err(bad)?)
        }
        (ExactSpec::GasBall { .. } | ExactSpec::PlanarRelease { .. } | ExactSpec::Dyson { .. }, _) => {
            return Err(bad("this solution needs a barotropic EOS".into()));
        }
    };
    Ok(Some(solution))
}

/// The L1 norm of DESIGN 6: mean_i |f_i - f_exact(x_i)| / max_i |f_exact(x_i)| over the
/// particles whose coordinate (the solution `at`'s, see [`coordinate`]) lies in `lo..=hi`;
/// `None` when none does or the exact values are all zero. `f(i, x)` gives |particle i's value
/// - its exact value| and the exact value, at its coordinate x.
pub fn l1_norm(
    frame: &Frame,
    at: &dyn ExactAt,
    lo: f64,
    hi: f64,
    mut f: impl FnMut(usize, f64) -> (f64, f64),
) -> Option<f64> {
    let (mut sum, mut max_exact, mut n) = (0.0, 0.0f64, 0usize);
    for i in 0..frame.len() {
        let x = coordinate(at, frame, i);
        if x < lo || x > hi {
            continue;
        }
        let (err, exact) = f(i, x);
        sum += err;
        max_exact = max_exact.max(exact.abs());
        n += 1;
    }
    (n > 0 && max_exact > 0.0).then(|| sum / n as f64 / max_exact)
}

/// L1 density error of `frame` against `exact` over its [`Exact::l1_region`] (the live
/// `stats/error/l1_density`; verify uses the same norm over its cases' regions).
pub fn l1_density(exact: &dyn Exact, frame: &Frame) -> Option<f64> {
    let t = frame.time();
    let (lo, hi) = exact.l1_region(t);
    l1_density_within(exact, frame, lo, hi)
}

/// L1 density error of `frame` over the coordinate range `lo..=hi`.
pub fn l1_density_within(exact: &dyn Exact, frame: &Frame, lo: f64, hi: f64) -> Option<f64> {
    let at = exact.at(frame.time());
    let rho = frame.density();
    l1_norm(frame, at.as_ref(), lo, hi, |i, x| {
        let e = at.density(x);
        ((rho[i] - e).abs(), e)
    })
}

/// The semi-axes of `frame` measured by its mass-weighted second moments against those of the
/// ellipsoidal solution `exact`: `a_k = a_k,exact sqrt(<x_k^2> / <x_k^2>_exact)`, which is
/// DESIGN 6's `a_k^2 = (d + 2n + 2) <x_k^2>` without restating n (zero past the dimension).
/// `None` unless `exact` is ellipsoidal.
pub fn measured_semi_axes(exact: &dyn Exact, frame: &Frame) -> Option<[f64; 3]> {
    let t = frame.time();
    let (exact_a, exact_m) = (exact.semi_axes(t)?, exact.second_moments(t)?);
    let m = crate::analysis::second_moments(frame);
    let mut a = [0.0; 3];
    for k in 0..frame.dim.min(3) {
        a[k] = if exact_m[k] > 0.0 { exact_a[k] * (m[k] / exact_m[k]).sqrt() } else { f64::NAN };
    }
    Some(a)
}

/// The exact density profile over the particles of `frame`: `points` samples (r, rho_exact)
/// across [`Exact::profile_range`], for the viewer's profile curve.
pub fn density_curve(exact: &dyn Exact, frame: &Frame, points: usize) -> (Vec<f64>, Vec<f64>) {
    let t = frame.time();
    let at = exact.at(t);
    let (lo, hi) = (0..frame.len())
        .map(|i| coordinate(at.as_ref(), frame, i))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let (lo, hi) = exact.profile_range(lo, hi, t);
    let n = points.max(2);
    let r: Vec<f64> = (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64).collect();
    let rho = r.iter().map(|&x| at.density(x)).collect();
    (r, rho)
}
