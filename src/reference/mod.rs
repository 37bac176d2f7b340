//! The bridge between a scene and its exact solution (src/exact/): which solution applies, the
//! coordinate it is a function of, where it is valid, and the L1 error of an observed state
//! against it (DESIGN 6: L1 = mean_i |f_i - f_exact(r_i)| / max f_exact over the region the case
//! states). Every exact solution is one [`Exact`] implementation (in `solutions.rs`); verify, bench
//! and the recorder see only the trait.

mod solutions;

pub use solutions::{GAS_BALL_L1_FRACTION, RIEMANN_L1_HALF_WIDTH, SEDOV_L1_RADIUS};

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
    /// The state at coordinate `x` (signed x in 1D, the radius otherwise).
    fn state(&self, x: f64) -> ExactState;
    /// Exact density at `x`.
    fn density(&self, x: f64) -> f64 {
        self.state(x).density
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
        (ExactSpec::GasBall { .. } | ExactSpec::PlanarRelease { .. }, _) => {
            return Err(bad("this solution needs a barotropic EOS".into()));
        }
    };
    Ok(Some(solution))
}

/// The L1 norm of DESIGN 6: mean_i |f_i - f_exact(x_i)| / max_i |f_exact(x_i)| over the
/// particles whose coordinate lies in `lo..=hi`; `None` when none does or the exact values are
/// all zero. `f(i)` gives particle i's value and its exact value.
pub fn l1_norm(frame: &Frame, lo: f64, hi: f64, mut f: impl FnMut(usize, f64) -> (f64, f64)) -> Option<f64> {
    let (mut sum, mut max_exact, mut n) = (0.0, 0.0f64, 0usize);
    for i in 0..frame.len() {
        let x = frame.coordinate(i);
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
    l1_norm(frame, lo, hi, |i, x| {
        let e = at.density(x);
        ((rho[i] - e).abs(), e)
    })
}

/// The exact density profile over the particles of `frame`: `points` samples (r, rho_exact)
/// across [`Exact::profile_range`], for the viewer's profile curve.
pub fn density_curve(exact: &dyn Exact, frame: &Frame, points: usize) -> (Vec<f64>, Vec<f64>) {
    let t = frame.time();
    let (lo, hi) = (0..frame.len())
        .map(|i| frame.coordinate(i))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let (lo, hi) = exact.profile_range(lo, hi, t);
    let at = exact.at(t);
    let n = points.max(2);
    let r: Vec<f64> = (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64).collect();
    let rho = r.iter().map(|&x| at.density(x)).collect();
    (r, rho)
}
