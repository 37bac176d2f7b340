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
    fn blast_energy(&self) -> Option<f64> {
        Some(self.0.energy)
    }
}

/// Fraction of the ellipsoidal radius inside which the Dyson error is measured (as for the ball:
/// the edge, where the density goes to zero, is excluded).
pub const DYSON_L1_FRACTION: f64 = 0.8;

/// Dyson's ellipsoidal polytrope. Not radial: its coordinate is the ellipsoidal radius
/// `s = sqrt(sum_k x_k^2 / a_k(t)^2)` (dimensionless, 1 on the surface), of which density and
/// pressure are functions; the velocity `(da_k/dt / a_k) x_k` is a vector field.
#[derive(Clone, Debug)]
pub struct Dyson(exact::DysonEllipsoid);

impl Dyson {
    /// The ellipsoid of `gamma`, `k`, central density `rho_c0` and initial `semi_axes` (one per
    /// dimension) about the origin.
    pub fn new(gamma: f64, k: f64, rho_c0: f64, semi_axes: &[f64]) -> Result<Self, String> {
        Ok(Dyson(exact::DysonEllipsoid::new(gamma, k, rho_c0, semi_axes)?))
    }
}

/// The Dyson snapshot as a function of the ellipsoidal radius.
struct DysonAt(exact::DysonProfile);

impl DysonAt {
    /// The slowest and fastest expansion rates da_k/dt of the present axes.
    fn rates(&self) -> (f64, f64) {
        let dim = self.0.ellipsoid.dim();
        self.0.semi_axis_rates[..dim]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(*r), b.max(*r)))
    }
}

impl ExactAt for DysonAt {
    /// At ellipsoidal radius `s`: the density and pressure there, and as the velocity the
    /// fastest speed on that shell, `s` times the largest da_k/dt.
    fn state(&self, x: f64) -> ExactState {
        let s = x.abs();
        let e = &self.0.ellipsoid;
        let density = if s < 1.0 { self.0.central_density * (1.0 - s * s).powf(e.polytropic_index()) } else { 0.0 };
        let velocity = if s < 1.0 { s * self.rates().1 } else { 0.0 };
        ExactState { density, velocity, pressure: e.k() * density.powf(e.gamma()) }
    }
    fn coordinate(&self, p: &[f64; 3]) -> Option<f64> {
        Some(self.0.ellipsoidal_radius(p))
    }
    fn velocity_at(&self, p: &[f64; 3]) -> Option<[f64; 3]> {
        Some(self.0.velocity(p))
    }
    fn speed_range(&self, x: f64) -> Option<(f64, f64)> {
        let s = x.abs().min(1.0);
        let (lo, hi) = self.rates();
        Some((s * lo, s * hi))
    }
}

impl Exact for Dyson {
    fn name(&self) -> &'static str {
        "Dyson ellipsoid"
    }
    fn at(&self, t: f64) -> Box<dyn ExactAt + '_> {
        Box::new(DysonAt(self.0.at(t)))
    }
    /// The longest semi-axis: how far the cloud reaches.
    fn front(&self, t: f64) -> Option<f64> {
        let a = self.0.semi_axes(t).0;
        Some(a.iter().fold(0.0, |m: f64, v| m.max(*v)))
    }
    fn l1_region(&self, _t: f64) -> (f64, f64) {
        (-DYSON_L1_FRACTION, DYSON_L1_FRACTION)
    }
    fn profile_range(&self, _lo: f64, hi: f64, _t: f64) -> (f64, f64) {
        (0.0, hi.max(1.0))
    }
    fn mean_r2(&self, t: f64) -> Option<f64> {
        Some(self.0.second_moments(t).iter().sum())
    }
    fn coordinate_name(&self, _dim: usize) -> &'static str {
        "s"
    }
    fn semi_axes(&self, t: f64) -> Option<[f64; 3]> {
        Some(self.0.semi_axes(t).0)
    }
    fn second_moments(&self, t: f64) -> Option<[f64; 3]> {
        Some(self.0.second_moments(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dyson_reference_is_the_ellipsoid_in_its_own_coordinate() {
        let d = Dyson::new(5.0 / 3.0, 0.6, 1.0, &[1.0, 0.5]).expect("ellipse");
        let at = d.at(1.0);
        let a = d.semi_axes(1.0).expect("axes");
        // the exact ellipse of DESIGN 6: (1, 0.5) inverts to about (1.95, 2.09) by t = 1
        assert!((a[0] - 1.95).abs() < 0.01 && (a[1] - 2.09).abs() < 0.01, "{a:?}");
        let p = [0.5 * a[0], 0.0, 0.0];
        assert!((at.coordinate(&p).expect("s") - 0.5).abs() < 1e-12);
        let rho = at.density(0.5);
        assert!(
            (rho / exact::DysonEllipsoid::new(5.0 / 3.0, 0.6, 1.0, &[1.0, 0.5]).expect("e").density(&p, 1.0) - 1.0)
                .abs()
                < 1e-9
        );
        let v = at.velocity_at(&[0.0, 0.5 * a[1], 0.0]).expect("v");
        let (lo, hi) = at.speed_range(0.5).expect("range");
        assert!(v[0] == 0.0 && v[1] >= lo - 1e-12 && v[1] <= hi + 1e-12, "{v:?} in {lo}..{hi}");
        let m = d.second_moments(1.0).expect("moments");
        // <x_k^2> = a_k^2 / (d + 2n + 2) = a_k^2 / 7 in 2D at gamma 5/3
        assert!((m[0] - a[0] * a[0] / 7.0).abs() < 1e-12 && (m[1] - a[1] * a[1] / 7.0).abs() < 1e-12);
        assert_eq!(d.coordinate_name(2), "s");
    }
}
