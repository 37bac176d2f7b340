//! The exact solutions of src/exact/, each set up for a scene as an [`Exact`]: where it is
//! valid, where its error is measured, and its front.

use super::{Exact, ExactAt, ExactState};
use crate::exact;

/// Fraction of the ball radius inside which the gas-ball error is measured (the acceptance
/// region: the SPH edge, where the exact density goes to zero, is excluded).
pub const GAS_BALL_L1_FRACTION: f64 = 0.8;
/// Half-width of the Riemann-problem error region about x0 (DESIGN 6: |x| < 0.4 for Sod).
pub const RIEMANN_L1_HALF_WIDTH: f64 = 0.4;
/// Radius of the Sedov error region (splash's sL1: r < 0.5).
pub const SEDOV_L1_RADIUS: f64 = 0.5;

/// Homologous polytropic ball.
#[derive(Clone, Debug)]
pub struct GasBall(exact::GasBall);

impl GasBall {
    /// The ball of dimension `dim`, `gamma`, `k`, central density `rho_c0` and radius `r0`.
    pub fn new(dim: usize, gamma: f64, k: f64, rho_c0: f64, r0: f64) -> Self {
        GasBall(exact::GasBall::new(dim, gamma, k, rho_c0, r0))
    }
}

impl ExactAt for exact::GasBallProfile {
    fn state(&self, x: f64) -> ExactState {
        ExactState { density: self.density(x.abs()), velocity: self.velocity(x), pressure: self.pressure(x.abs()) }
    }
}

impl Exact for GasBall {
    fn name(&self) -> &'static str {
        "gas ball"
    }
    fn at(&self, t: f64) -> Box<dyn ExactAt + '_> {
        Box::new(self.0.at(t))
    }
    fn front(&self, t: f64) -> Option<f64> {
        Some(self.0.radius(t).0)
    }
    fn l1_region(&self, t: f64) -> (f64, f64) {
        let r = self.0.radius(t).0 * GAS_BALL_L1_FRACTION;
        (-r, r)
    }
    fn profile_range(&self, lo: f64, hi: f64, t: f64) -> (f64, f64) {
        let r = self.0.radius(t).0;
        (if lo < 0.0 { -r } else { 0.0 }, r.max(hi))
    }
    fn mean_r2(&self, t: f64) -> Option<f64> {
        Some(self.0.at(t).mean_r2())
    }
}

/// Planar release into vacuum of a slab whose far end is at `x_left`.
#[derive(Clone, Debug)]
pub struct PlanarRelease {
    solution: exact::PlanarRelease,
    x_left: f64,
}

impl PlanarRelease {
    /// Gas of `rho0` (polytrope `k`, `gamma`) left of `x0`, its far end at `x_left`.
    pub fn new(gamma: f64, k: f64, rho0: f64, x0: f64, x_left: f64) -> Self {
        PlanarRelease { solution: exact::PlanarRelease::new(gamma, k, rho0).with_x0(x0), x_left }
    }
}

struct PlanarAt<'a>(&'a exact::PlanarRelease, f64);

impl ExactAt for PlanarAt<'_> {
    fn state(&self, x: f64) -> ExactState {
        let (density, velocity) = self.0.state(x, self.1);
        ExactState { density, velocity, pressure: self.0.pressure(x, self.1) }
    }
}

impl Exact for PlanarRelease {
    fn name(&self) -> &'static str {
        "planar release"
    }
    fn at(&self, t: f64) -> Box<dyn ExactAt + '_> {
        Box::new(PlanarAt(&self.solution, t))
    }
    fn front(&self, t: f64) -> Option<f64> {
        Some(self.solution.tail(t))
    }
    fn l1_region(&self, t: f64) -> (f64, f64) {
        (self.solution.validity_boundary(self.x_left, t), self.solution.tail(t))
    }
    fn profile_range(&self, lo: f64, hi: f64, t: f64) -> (f64, f64) {
        (lo.min(self.solution.head(t)), hi.max(self.solution.tail(t)))
    }
}

/// Riemann problem of an ideal gas (Sod's shock tube).
#[derive(Clone, Debug)]
pub struct Riemann(exact::RiemannProblem);

impl Riemann {
    /// (rho, v, P) `left` and `right` of `x0`, ideal gas `gamma`.
    pub fn new(left: [f64; 3], right: [f64; 3], gamma: f64, x0: f64) -> Result<Self, String> {
        let st = |s: [f64; 3]| exact::RiemannState { rho: s[0], u: s[1], p: s[2] };
        Ok(Riemann(exact::RiemannProblem::new(st(left), st(right), gamma, x0)?))
    }
}

struct RiemannAt<'a>(&'a exact::RiemannProblem, f64);

impl ExactAt for RiemannAt<'_> {
    fn state(&self, x: f64) -> ExactState {
        let s = self.0.sample(x, self.1);
        ExactState { density: s.rho, velocity: s.u, pressure: s.p }
    }
}

impl Exact for Riemann {
    fn name(&self) -> &'static str {
        "Riemann problem"
    }
    fn at(&self, t: f64) -> Box<dyn ExactAt + '_> {
        Box::new(RiemannAt(&self.0, t))
    }
    fn front(&self, t: f64) -> Option<f64> {
        self.0.shock_position(t)
    }
    fn l1_region(&self, _t: f64) -> (f64, f64) {
        (self.0.x0 - RIEMANN_L1_HALF_WIDTH, self.0.x0 + RIEMANN_L1_HALF_WIDTH)
    }
    fn profile_range(&self, lo: f64, hi: f64, _t: f64) -> (f64, f64) {
        (lo, hi)
    }
}

/// Sedov–Taylor blast.
#[derive(Clone, Debug)]
pub struct Sedov(exact::Sedov);

impl Sedov {
    /// Blast of `energy` in gas of `rho0` (ideal gas `gamma`) in `dim` dimensions.
    pub fn new(dim: usize, gamma: f64, energy: f64, rho0: f64) -> Result<Self, String> {
        Ok(Sedov(exact::Sedov::new(dim, gamma, energy, rho0)?))
    }
}

struct SedovAt<'a>(&'a exact::Sedov, f64);

impl ExactAt for SedovAt<'_> {
    fn state(&self, x: f64) -> ExactState {
        let (density, velocity, pressure) = self.0.state(x.abs(), self.1);
        ExactState { density, velocity, pressure }
    }
}

impl Exact for Sedov {
    fn name(&self) -> &'static str {
        "Sedov–Taylor blast"
    }
    fn at(&self, t: f64) -> Box<dyn ExactAt + '_> {
        Box::new(SedovAt(&self.0, t))
    }
    fn front(&self, t: f64) -> Option<f64> {
        Some(self.0.shock_radius(t))
    }
    fn l1_region(&self, _t: f64) -> (f64, f64) {
        (-SEDOV_L1_RADIUS, SEDOV_L1_RADIUS)
    }
    fn profile_range(&self, lo: f64, hi: f64, _t: f64) -> (f64, f64) {
        (if lo < 0.0 { lo } else { 0.0 }, hi)
    }
}
