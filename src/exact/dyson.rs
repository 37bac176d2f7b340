//! Dyson's exact ellipsoidal expansion of a polytropic gas cloud into vacuum.
//!
//! A barotropic gas, `P = K rho^gamma`, starts at rest with the ellipsoidal profile
//! `rho = rho_c0 (1 - sum_k x_k^2 / a_k0^2)^n`, `n = 1/(gamma - 1)`, in `d = 1, 2, 3`
//! dimensions (axes along the coordinate axes, centre at the origin). The profile stays
//! ellipsoidal while every semi-axis `a_k(t)` grows on its own (Dyson 1968, eqs. 2.1–2.10,
//! without the rotation):
//!
//! ```text
//! rho(x, t) = rho_c(t) (1 - s)^n,   s = sum_k x_k^2 / a_k^2,   v_k(x, t) = (da_k/dt / a_k) x_k,
//! rho_c(t)  = rho_c0 prod_k a_k0 / a_k,
//! d2a_k/dt2 = C rho_c^(gamma - 1) / a_k,   C = 2 K gamma / (gamma - 1),   da_k/dt(0) = 0.
//! ```
//!
//! Derivation. With `P = K rho_c^gamma (1 - s)^(n gamma)` and `n gamma = n + 1`,
//! `-(1/rho) dP/dx_k = 2 K (n + 1) rho_c^(gamma-1) x_k / a_k^2 = C rho_c^(gamma-1) x_k / a_k^2`
//! (as `n + 1 = gamma/(gamma - 1)`), linear in `x_k`. The linear velocity has the Lagrangian
//! acceleration `Dv_k/Dt = (d2a_k/dt2 / a_k) x_k`, so Euler's equation holds everywhere inside
//! exactly when the semi-axes obey the equation above. The flow maps the label `s` onto
//! itself and `div v = sum_k (da_k/dt)/a_k`, so continuity gives `rho_c prod_k a_k = const`.
//! With all axes equal this is the gas ball of [`super::gas_ball`]:
//! `d2R/dt2 = C rho_c0^(gamma-1) (R0/R)^q / R = A / R^(q + 1)`, `q = d (gamma - 1)`.
//!
//! Moments and energy. With `I(n) = int_{|y|<1} (1 - y^2)^n d^d y
//! = pi^(d/2) Gamma(n+1) / Gamma(d/2 + n + 1)` (A&S 6.2.1), the mass is
//! `M = rho_c0 prod_k a_k0 I(n)`, each axis has `<x_k^2> = a_k^2 / (d + 2n + 2)` (one d-th of the
//! ball's `<r^2>`), and `I(n+1)/I(n) = 2 (n + 1)/(d + 2n + 2)`. Hence
//!
//! ```text
//! E_kin = M sum_k (da_k/dt)^2 / (2 (d + 2n + 2)),
//! E_int = int K rho^gamma / (gamma - 1) dV = 2 n (n + 1) K rho_c^(gamma-1) M / (d + 2n + 2),
//! ```
//!
//! and `dE_int/dt = -C rho_c^(gamma-1) (M/(d + 2n + 2)) sum_k (da_k/dt)/a_k = -dE_kin/dt`: the
//! total is the ODE's first integral, conserved exactly.
//!
//! The short axis accelerates most (`d2a_k/dt2 ~ 1/a_k`), so a released ellipse overtakes
//! itself: (1, 0.5) becomes about (1.95, 2.09) by t = 1 for the `gas-ellipse-2d` parameters.
//!
//! Method: the `2d` first-order system is integrated in units of `L = max_k a_k0` and
//! `tau = L / sqrt(C rho_c0^(gamma-1))` with the adaptive Dormand–Prince 5(4) pair of
//! [`super`]. [`DysonEllipsoid::at`] integrates from `t = 0` (like [`super::GasBall::at`]);
//! [`DysonTrack`] marches on from the last time asked for, for a run that wants the axes every
//! step.
//!
//! References: F. J. Dyson, "Dynamics of a spinning gas cloud", *J. Math. Mech.* 18, 91
//! (1968); Abramowitz & Stegun, *Handbook of Mathematical Functions*, 6.2.1.

use super::Dopri5;
use super::gas_ball::ln_gamma;
use std::f64::consts::PI;

/// Most axes an ellipsoid has (d = 3).
pub const MAX_DIM: usize = 3;

/// Relative tolerance per step of the semi-axis integration (dimensionless). Measured against
/// the closed form at `q = 2` and the gas ball (tests): global relative error below 4e-11 for
/// `t <= 660 tau`; 30–70 microseconds per [`DysonEllipsoid::at`] for `t <= 170 tau` in the
/// test profile.
const RTOL: f64 = 1e-11;
/// Absolute tolerance in units of `L` and `L / tau` (the rates start at zero).
const ATOL: f64 = 1e-16;
/// First trial step in units of `tau`.
const FIRST_STEP: f64 = 1e-3;

/// Ellipsoidal polytrope released from rest into vacuum (see the module docs).
///
/// Units are whatever the caller uses consistently; `k` has units of pressure / density^gamma.
/// Axes past [`DysonEllipsoid::dim`] are absent: arrays of [`MAX_DIM`] entries carry zeros there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DysonEllipsoid {
    dim: usize,
    gamma: f64,
    k: f64,
    rho_c0: f64,
    semi_axes0: [f64; MAX_DIM],
}

/// The ellipsoid at one instant: the semi-axes are integrated once, after which every field
/// costs O(d) per point.
///
/// Obtain it from [`DysonEllipsoid::at`] or [`DysonTrack::at`]. Points `x` are slices whose
/// first `dim` entries are the coordinates about the centre (missing entries count as zero,
/// extra ones are ignored), so both `&[f64; 3]` and `&x[..dim]` work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DysonProfile {
    /// The ellipsoid this snapshot belongs to.
    pub ellipsoid: DysonEllipsoid,
    /// Time of the snapshot.
    pub t: f64,
    /// Semi-axes `a_k(t)` (length; zero past `dim`).
    pub semi_axes: [f64; MAX_DIM],
    /// Rates `da_k/dt` (length / time; zero past `dim`).
    pub semi_axis_rates: [f64; MAX_DIM],
    /// Central density `rho_c0 prod_k a_k0 / a_k` (mass / length^d).
    pub central_density: f64,
}

/// Marches one ellipsoid through increasing times, continuing the integration from the last
/// time asked for instead of from `t = 0`.
///
/// Obtain it from [`DysonEllipsoid::track`]. Asking for an earlier `|t|` restarts from rest.
/// The results agree with [`DysonEllipsoid::at`] to the integration tolerance (not bitwise:
/// the step sequence differs); the same sequence of calls gives the same bits.
#[derive(Clone, Debug)]
pub struct DysonTrack {
    ellipsoid: DysonEllipsoid,
    /// `|t| / tau` of `state`.
    s: f64,
    /// `[y_0, y_1, y_2, w_0, w_1, w_2]`: `a_k / L` and `(da_k/dt) tau / L` at `s`.
    state: [f64; 2 * MAX_DIM],
    ode: Dopri5,
}

impl DysonEllipsoid {
    /// Creates the ellipsoid from its initial semi-axes (1 to 3 of them, one per dimension).
    ///
    /// Errors for a slice of another length, `gamma <= 1`, a negative `k`, or a non-positive
    /// `rho_c0` or semi-axis (or any of them non-finite).
    pub fn new(gamma: f64, k: f64, rho_c0: f64, semi_axes0: &[f64]) -> Result<Self, String> {
        let dim = semi_axes0.len();
        if !(1..=MAX_DIM).contains(&dim) {
            return Err(format!("an ellipsoid needs 1 to {MAX_DIM} semi-axes, got {dim}"));
        }
        if !(gamma > 1.0 && gamma.is_finite()) {
            return Err(format!("gamma must be > 1, got {gamma}"));
        }
        if !(k >= 0.0 && k.is_finite()) {
            return Err(format!("K must be finite and >= 0, got {k}"));
        }
        if !(rho_c0 > 0.0 && rho_c0.is_finite()) {
            return Err(format!("rho_c0 must be positive, got {rho_c0}"));
        }
        if !semi_axes0.iter().all(|a| *a > 0.0 && a.is_finite()) {
            return Err(format!("semi-axes must be positive, got {semi_axes0:?}"));
        }
        let mut axes = [0.0; MAX_DIM];
        axes[..dim].copy_from_slice(semi_axes0);
        Ok(Self { dim, gamma, k, rho_c0, semi_axes0: axes })
    }

    /// Number of dimensions (= number of axes), 1 to 3.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Polytropic exponent `gamma` (dimensionless).
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// Polytropic constant `K` in `P = K rho^gamma`.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// Initial central density `rho_c0` (mass / length^d).
    pub fn rho_c0(&self) -> f64 {
        self.rho_c0
    }

    /// Initial semi-axes `a_k0` (length), `dim` of them.
    pub fn initial_semi_axes(&self) -> &[f64] {
        &self.semi_axes0[..self.dim]
    }

    /// Dimension as a float.
    fn d(&self) -> f64 {
        self.dim as f64
    }

    /// Polytropic index `n = 1/(gamma - 1)` (dimensionless).
    pub fn polytropic_index(&self) -> f64 {
        1.0 / (self.gamma - 1.0)
    }

    /// `C rho_c0^(gamma-1) = 2 K gamma rho_c0^(gamma-1) / (gamma - 1)` (length^2 / time^2): the
    /// semi-axes obey `d2a_k/dt2 = accel_const (rho_c/rho_c0)^(gamma-1) / a_k`.
    pub fn accel_const(&self) -> f64 {
        2.0 * self.k * self.gamma * self.rho_c0.powf(self.gamma - 1.0) / (self.gamma - 1.0)
    }

    /// Initial central sound speed `c0 = sqrt(gamma K rho_c0^(gamma-1))` (length / time).
    pub fn central_sound_speed(&self) -> f64 {
        (self.gamma * self.k * self.rho_c0.powf(self.gamma - 1.0)).sqrt()
    }

    /// Length unit of the integration, the longest initial semi-axis `L` (length).
    fn length_scale(&self) -> f64 {
        self.initial_semi_axes().iter().fold(0.0, |m: f64, a| m.max(*a))
    }

    /// Time scale `tau = L / sqrt(accel_const)`, `L = max_k a_k0` (time); infinite without
    /// pressure. For equal axes it is [`super::GasBall::time_scale`].
    pub fn time_scale(&self) -> f64 {
        self.length_scale() / self.accel_const().sqrt()
    }

    /// Total mass `M = rho_c0 prod_k a_k0 pi^(d/2) Gamma(n+1) / Gamma(d/2 + n + 1)` (mass, or
    /// mass per unit area in 1D and per unit length in 2D; module docs).
    pub fn mass(&self) -> f64 {
        let h = 0.5 * self.d();
        let n = self.polytropic_index();
        let volume: f64 = self.initial_semi_axes().iter().product();
        self.rho_c0 * volume * PI.powf(h) * (ln_gamma(n + 1.0) - ln_gamma(h + n + 1.0)).exp()
    }

    /// Semi-axes and their rates `(a_k, da_k/dt)` at time `t` (length, length / time; zero past
    /// `dim`).
    ///
    /// Integrates the `2d` equations from rest at `t = 0` (module docs) to relative accuracy
    /// 1e-10. Negative `t` gives the time-reversed, collapsing cloud (`a_k` even, `da_k/dt` odd
    /// in `t`). Returns NaNs for a non-finite `t` or if the integration fails.
    pub fn semi_axes(&self, t: f64) -> ([f64; MAX_DIM], [f64; MAX_DIM]) {
        self.track().semi_axes(t)
    }

    /// Snapshot at time `t` (integrates the semi-axes once, from `t = 0`).
    pub fn at(&self, t: f64) -> DysonProfile {
        self.track().at(t)
    }

    /// A marcher through increasing times, starting at rest at `t = 0`.
    pub fn track(&self) -> DysonTrack {
        let mut state = [0.0; 2 * MAX_DIM];
        let big_l = self.length_scale();
        for k in 0..self.dim {
            state[k] = self.semi_axes0[k] / big_l;
        }
        DysonTrack { ellipsoid: *self, s: 0.0, state, ode: Dopri5::new(RTOL, ATOL, FIRST_STEP) }
    }

    /// Central density `rho_c0 prod_k a_k0 / a_k(t)` (mass / length^d).
    pub fn central_density(&self, t: f64) -> f64 {
        self.at(t).central_density
    }

    /// Density at point `x` (coordinates about the centre) and time `t`, zero outside
    /// (mass / length^d). Each call integrates the axes; use [`DysonEllipsoid::at`] for many
    /// points.
    pub fn density(&self, x: &[f64], t: f64) -> f64 {
        self.at(t).density(x)
    }

    /// Velocity `v_k = (da_k/dt / a_k) x_k` at `x` and `t`, zero outside (length / time).
    pub fn velocity(&self, x: &[f64], t: f64) -> [f64; MAX_DIM] {
        self.at(t).velocity(x)
    }

    /// Pressure `K rho^gamma` at `x` and `t`.
    pub fn pressure(&self, x: &[f64], t: f64) -> f64 {
        self.at(t).pressure(x)
    }

    /// Mass-weighted second moments `<x_k^2> = a_k(t)^2 / (d + 2n + 2)` (length^2).
    pub fn second_moments(&self, t: f64) -> [f64; MAX_DIM] {
        self.at(t).second_moments()
    }

    /// Total energy `E_kin + E_int` (module docs), conserved: equal to the initial internal
    /// energy `2 n (n + 1) K rho_c0^(gamma-1) M / (d + 2n + 2)` (energy, per unit area in 1D and
    /// per unit length in 2D).
    pub fn total_energy(&self) -> f64 {
        let n = self.polytropic_index();
        2.0 * n * (n + 1.0) * self.k * self.rho_c0.powf(self.gamma - 1.0) * self.mass() / self.moment_denominator()
    }

    /// `d + 2n + 2`, the denominator of the moments and energies (dimensionless).
    fn moment_denominator(&self) -> f64 {
        self.d() + 2.0 * self.polytropic_index() + 2.0
    }
}

impl DysonTrack {
    /// The ellipsoid being marched.
    pub fn ellipsoid(&self) -> &DysonEllipsoid {
        &self.ellipsoid
    }

    /// Semi-axes and rates at `t`, marching on from the last time (see [`DysonEllipsoid::semi_axes`]).
    pub fn semi_axes(&mut self, t: f64) -> ([f64; MAX_DIM], [f64; MAX_DIM]) {
        let e = self.ellipsoid;
        let dim = e.dim;
        let accel = e.accel_const();
        if accel == 0.0 {
            // No pressure: the cloud stays at rest.
            return (e.semi_axes0, [0.0; MAX_DIM]);
        }
        let nan = ([f64::NAN; MAX_DIM], [f64::NAN; MAX_DIM]);
        let big_l = e.length_scale();
        let tau = big_l / accel.sqrt();
        let s = t.abs() / tau;
        if !s.is_finite() {
            return nan;
        }
        if s < self.s {
            *self = e.track();
        }
        let y0 = {
            let mut y0 = [1.0; MAX_DIM];
            for k in 0..dim {
                y0[k] = e.semi_axes0[k] / big_l;
            }
            y0
        };
        let exponent = e.gamma - 1.0;
        // y_k'' = (prod_j y_j0 / y_j)^(gamma - 1) / y_k in units of L and tau.
        let rhs = |_: f64, y: &[f64; 2 * MAX_DIM]| {
            let mut ratio = 1.0;
            for k in 0..dim {
                ratio *= y0[k] / y[k];
            }
            let g = ratio.powf(exponent);
            let mut dy = [0.0; 2 * MAX_DIM];
            for k in 0..dim {
                dy[k] = y[MAX_DIM + k];
                dy[MAX_DIM + k] = g / y[k];
            }
            dy
        };
        match self.ode.advance(&rhs, self.s, self.state, s) {
            Some(state) => {
                self.s = s;
                self.state = state;
            }
            None => {
                *self = e.track();
                return nan;
            }
        }
        let (mut axes, mut rates) = ([0.0; MAX_DIM], [0.0; MAX_DIM]);
        let sign = if t < 0.0 { -1.0 } else { 1.0 };
        for k in 0..dim {
            axes[k] = big_l * self.state[k];
            rates[k] = sign * big_l * self.state[MAX_DIM + k] / tau;
        }
        (axes, rates)
    }

    /// Snapshot at `t`, marching on from the last time.
    pub fn at(&mut self, t: f64) -> DysonProfile {
        let e = self.ellipsoid;
        let (semi_axes, semi_axis_rates) = self.semi_axes(t);
        let mut ratio = 1.0;
        for k in 0..e.dim {
            ratio *= e.semi_axes0[k] / semi_axes[k];
        }
        DysonProfile { ellipsoid: e, t, semi_axes, semi_axis_rates, central_density: e.rho_c0 * ratio }
    }
}

impl DysonProfile {
    /// Ellipsoidal radius `sqrt(sum_k x_k^2 / a_k^2)` of `x` (dimensionless; 1 on the surface).
    ///
    /// The density is a function of it alone, so it is the abscissa that collapses a profile plot.
    pub fn ellipsoidal_radius(&self, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (xk, ak) in x.iter().zip(&self.semi_axes[..self.ellipsoid.dim]) {
            s += (xk / ak) * (xk / ak);
        }
        s.sqrt()
    }

    /// Density `rho_c (1 - s)^n` inside, 0 outside (mass / length^d).
    pub fn density(&self, x: &[f64]) -> f64 {
        let r = self.ellipsoidal_radius(x);
        if r >= 1.0 {
            return 0.0;
        }
        self.central_density * (1.0 - r * r).powf(self.ellipsoid.polytropic_index())
    }

    /// Velocity `(da_k/dt / a_k) x_k` inside, 0 outside (length / time; zero past `dim`).
    pub fn velocity(&self, x: &[f64]) -> [f64; MAX_DIM] {
        let mut v = [0.0; MAX_DIM];
        if self.ellipsoidal_radius(x) >= 1.0 {
            return v;
        }
        for (k, xk) in x.iter().enumerate().take(self.ellipsoid.dim) {
            v[k] = self.semi_axis_rates[k] / self.semi_axes[k] * xk;
        }
        v
    }

    /// Pressure `K rho^gamma`.
    pub fn pressure(&self, x: &[f64]) -> f64 {
        self.ellipsoid.k * self.density(x).powf(self.ellipsoid.gamma)
    }

    /// Sound speed `sqrt(gamma K rho^(gamma-1))` (length / time).
    pub fn sound_speed(&self, x: &[f64]) -> f64 {
        let e = &self.ellipsoid;
        (e.gamma * e.k * self.density(x).powf(e.gamma - 1.0)).sqrt()
    }

    /// Mass-weighted second moments `<x_k^2> = a_k^2 / (d + 2n + 2)` (length^2; zero past `dim`).
    pub fn second_moments(&self) -> [f64; MAX_DIM] {
        let den = self.ellipsoid.moment_denominator();
        self.semi_axes.map(|a| a * a / den)
    }

    /// Kinetic energy `M sum_k (da_k/dt)^2 / (2 (d + 2n + 2))` (energy; module docs).
    pub fn kinetic_energy(&self) -> f64 {
        let e = &self.ellipsoid;
        let sum: f64 = self.semi_axis_rates.iter().map(|v| v * v).sum();
        e.mass() * sum / (2.0 * e.moment_denominator())
    }

    /// Internal energy `int K rho^gamma / (gamma - 1) dV = 2 n (n + 1) K rho_c^(gamma-1) M / (d + 2n + 2)`
    /// (energy; module docs).
    pub fn internal_energy(&self) -> f64 {
        let e = &self.ellipsoid;
        let n = e.polytropic_index();
        2.0 * n * (n + 1.0) * e.k * self.central_density.powf(e.gamma - 1.0) * e.mass() / e.moment_denominator()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exact::GasBall;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// The presets' polytrope (DESIGN 6): gamma = 5/3, K = 0.6, rho_c0 = 1, so c0 = 1.
    const GAMMA: f64 = 5.0 / 3.0;
    const K: f64 = 0.6;

    fn ellipsoid(gamma: f64, k: f64, rho_c0: f64, axes: &[f64]) -> Result<DysonEllipsoid, String> {
        DysonEllipsoid::new(gamma, k, rho_c0, axes)
    }

    /// Classical fixed-step RK4 of the semi-axis equations in physical units: the reference
    /// path the adaptive integration is compared with.
    fn rk4_axes(e: &DysonEllipsoid, t: f64, steps: usize) -> Vec<(f64, f64)> {
        let d = e.dim();
        let a0 = e.initial_semi_axes().to_vec();
        let c = e.accel_const();
        let f = |y: &[f64]| -> Vec<f64> {
            let ratio: f64 = (0..d).map(|k| a0[k] / y[k]).product();
            let g = c * ratio.powf(e.gamma() - 1.0);
            (0..2 * d).map(|i| if i < d { y[d + i] } else { g / y[i - d] }).collect()
        };
        let mut y: Vec<f64> = a0.iter().copied().chain(std::iter::repeat_n(0.0, d)).collect();
        let h = t / steps as f64;
        let axpy = |y: &[f64], k: &[f64], s: f64| -> Vec<f64> { y.iter().zip(k).map(|(a, b)| a + s * b).collect() };
        for _ in 0..steps {
            let k1 = f(&y);
            let k2 = f(&axpy(&y, &k1, 0.5 * h));
            let k3 = f(&axpy(&y, &k2, 0.5 * h));
            let k4 = f(&axpy(&y, &k3, h));
            for i in 0..2 * d {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        (0..d).map(|k| (y[k], y[d + k])).collect()
    }

    /// Composite Simpson rule with `n` (even) intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            s += w * f(a + h * i as f64);
        }
        s * h / 3.0
    }

    #[test]
    fn constructor_refuses_bad_parameters() {
        assert!(ellipsoid(GAMMA, K, 1.0, &[]).is_err());
        assert!(ellipsoid(GAMMA, K, 1.0, &[1.0; 4]).is_err());
        assert!(ellipsoid(1.0, K, 1.0, &[1.0]).is_err());
        assert!(ellipsoid(GAMMA, -1.0, 1.0, &[1.0]).is_err());
        assert!(ellipsoid(GAMMA, K, 0.0, &[1.0]).is_err());
        assert!(ellipsoid(GAMMA, K, 1.0, &[1.0, 0.0]).is_err());
        assert!(ellipsoid(GAMMA, K, 1.0, &[1.0, f64::NAN]).is_err());
        assert!(ellipsoid(GAMMA, K, 1.0, &[1.0, 0.5, 0.25]).is_ok());
    }

    #[test]
    fn equal_axes_reproduce_the_gas_ball() -> Result<(), String> {
        let mut worst: f64 = 0.0;
        for d in 1..=3 {
            for g in [5.0 / 3.0, 1.4, 2.0] {
                let r0 = 0.8;
                let ball = GasBall::new(d, g, 0.37, 1.3, r0);
                let e = ellipsoid(g, 0.37, 1.3, &vec![r0; d])?;
                assert!(rel(e.time_scale(), ball.time_scale()) < 1e-14);
                assert!(rel(e.mass(), ball.mass()) < 1e-13);
                for &t in &[0.05, 0.5, 1.0, 3.0, 20.0] {
                    let (p, b) = (e.at(t), ball.at(t));
                    for k in 0..d {
                        worst = worst.max(rel(p.semi_axes[k], b.radius)).max(rel(p.semi_axis_rates[k], b.radius_rate));
                    }
                    worst = worst.max(rel(p.central_density, b.central_density));
                    // A point on the diagonal at 0.6 of the radius.
                    let x = vec![0.6 * b.radius / (d as f64).sqrt(); d];
                    let r = 0.6 * b.radius;
                    worst = worst.max(rel(p.density(&x), b.density(r))).max(rel(p.pressure(&x), b.pressure(r)));
                    let v = p.velocity(&x);
                    let speed = v.iter().map(|c| c * c).sum::<f64>().sqrt();
                    worst = worst.max(rel(speed, b.velocity(r)));
                    let moment: f64 = p.second_moments().iter().sum();
                    worst = worst.max(rel(moment, b.mean_r2()));
                }
            }
        }
        // Measured: 3.6e-11 (t up to 20, about 35 tau).
        assert!(worst < 1e-10, "worst relative difference from GasBall {worst:e}");
        Ok(())
    }

    #[test]
    fn closed_form_when_q_is_two() -> Result<(), String> {
        // q = d (gamma - 1) = 2: R^2 = R0^2 + A t^2 / R0^2, A = accel_const R0^2.
        let mut worst: f64 = 0.0;
        for (d, g) in [(3, 5.0 / 3.0), (2, 2.0), (1, 3.0)] {
            let r0 = 0.7;
            let e = ellipsoid(g, 0.3, 2.0, &vec![r0; d])?;
            let a = e.accel_const() * r0 * r0;
            for &t in &[0.01, 0.3, 1.0, 3.0, 30.0, 300.0] {
                let r = (r0 * r0 + a * t * t / (r0 * r0)).sqrt();
                let (axes, rates) = e.semi_axes(t);
                for k in 0..d {
                    worst = worst.max(rel(axes[k], r)).max(rel(rates[k], a * t / (r0 * r0 * r)));
                }
            }
        }
        // The gas-ball-3d preset: R(1) = 2 exactly.
        let e = ellipsoid(GAMMA, K, 1.0, &[1.0; 3])?;
        let (axes, rates) = e.semi_axes(1.0);
        for k in 0..3 {
            worst = worst.max(rel(axes[k], 2.0)).max(rel(rates[k], 1.5));
        }
        // Measured: 1.7e-11 (t up to 300, about 660 tau).
        assert!(worst < 1e-10, "worst relative error {worst:e}");
        Ok(())
    }

    #[test]
    fn energy_is_conserved() -> Result<(), String> {
        let mut worst: f64 = 0.0;
        for axes in [&[1.0][..], &[1.0, 0.5], &[1.0, 0.75, 0.5], &[0.2, 3.0, 1.0]] {
            for g in [5.0 / 3.0, 1.4, 2.5] {
                let e = ellipsoid(g, K, 1.7, axes)?;
                let e0 = e.total_energy();
                let start = e.at(0.0);
                assert_eq!(start.kinetic_energy(), 0.0);
                assert!(rel(start.internal_energy(), e0) < 1e-15);
                for &t in &[0.1, 1.0, 5.0, 50.0] {
                    let p = e.at(t);
                    // Most of the energy is kinetic by the end: the test checks the exchange.
                    worst = worst.max(rel(p.kinetic_energy() + p.internal_energy(), e0));
                }
            }
        }
        // Measured: 2.7e-11.
        assert!(worst < 1e-9, "worst relative energy error {worst:e}");
        Ok(())
    }

    #[test]
    fn adaptive_axes_match_fixed_step_rk4() -> Result<(), String> {
        for axes in [&[1.0, 0.5][..], &[1.0, 0.75, 0.5], &[0.3]] {
            let e = ellipsoid(1.4, 0.8, 1.2, axes)?;
            let t = 2.5;
            let (a, v) = e.semi_axes(t);
            for (k, (ak, vk)) in rk4_axes(&e, t, 20_000).into_iter().enumerate() {
                assert!(rel(a[k], ak) < 1e-10, "{axes:?} axis {k}: {} vs {ak}", a[k]);
                assert!(rel(v[k], vk) < 1e-10, "{axes:?} rate {k}: {} vs {vk}", v[k]);
            }
        }
        Ok(())
    }

    /// The `gas-ellipse-2d` preset (DESIGN 6): semi-axes (1, 0.5), rho_c0 = 1, gamma = 5/3,
    /// K = 0.6. Measured at t = 1: a = (1.946_350_576_563, 2.086_991_242_152),
    /// da/dt = (1.410_295_166_301, 2.187_241_957_637), rho_c = 0.123_091_569_612; a fixed-step
    /// RK4 (here, and separately in Python) agrees to 1e-12. The short axis ends longer: the
    /// ellipse has inverted (a_y = a_x at t = 0.819).
    #[test]
    fn gas_ellipse_2d_preset_values() -> Result<(), String> {
        let e = ellipsoid(GAMMA, K, 1.0, &[1.0, 0.5])?;
        let p = e.at(1.0);
        let want = [1.946_350_576_563, 2.086_991_242_152];
        let want_rate = [1.410_295_166_301, 2.187_241_957_637];
        for k in 0..2 {
            assert!((p.semi_axes[k] - want[k]).abs() < 1e-9, "a_{k} = {:.12}", p.semi_axes[k]);
            assert!((p.semi_axis_rates[k] - want_rate[k]).abs() < 1e-9, "a_{k}' = {:.12}", p.semi_axis_rates[k]);
        }
        assert!(p.semi_axes[1] > p.semi_axes[0], "the ellipse inverts");
        assert!(rel(p.central_density, 0.5 / (p.semi_axes[0] * p.semi_axes[1])) < 1e-14);
        let rk = rk4_axes(&e, 1.0, 20_000);
        for k in 0..2 {
            assert!(rel(p.semi_axes[k], rk[k].0) < 1e-11 && rel(p.semi_axis_rates[k], rk[k].1) < 1e-11);
        }
        Ok(())
    }

    /// The `gas-ellipsoid-3d` preset: semi-axes (1, 0.75, 0.5), otherwise as the ellipse.
    /// Measured at t = 1: a = (1.866_126_588_893, 1.847_005_350_978, 1.979_556_209_787),
    /// da/dt = (1.230_204_835_586, 1.519_927_925_440, 1.968_606_405_761),
    /// rho_c = 0.054_960_942_945. By t = 1 the shortest axis (z) is the longest, while the
    /// middle one (y) is still catching up with x: a_z > a_x > a_y (a_z passes a_y at t = 0.706
    /// and a_x at 0.847; a_y passes a_x at 1.066).
    #[test]
    fn gas_ellipsoid_3d_preset_values() -> Result<(), String> {
        let e = ellipsoid(GAMMA, K, 1.0, &[1.0, 0.75, 0.5])?;
        let p = e.at(1.0);
        let want = [1.866_126_588_893, 1.847_005_350_978, 1.979_556_209_787];
        let want_rate = [1.230_204_835_586, 1.519_927_925_440, 1.968_606_405_761];
        for k in 0..3 {
            assert!((p.semi_axes[k] - want[k]).abs() < 1e-9, "a_{k} = {:.12}", p.semi_axes[k]);
            assert!((p.semi_axis_rates[k] - want_rate[k]).abs() < 1e-9, "a_{k}' = {:.12}", p.semi_axis_rates[k]);
        }
        assert!(p.semi_axes[2] > p.semi_axes[0] && p.semi_axes[0] > p.semi_axes[1]);
        let rk = rk4_axes(&e, 1.0, 20_000);
        for k in 0..3 {
            assert!(rel(p.semi_axes[k], rk[k].0) < 1e-11 && rel(p.semi_axis_rates[k], rk[k].1) < 1e-11);
        }
        Ok(())
    }

    #[test]
    fn fields_satisfy_euler_and_continuity() -> Result<(), String> {
        // Central differences of the exact fields in x and t: the ODE is what makes the
        // Euler residual vanish, the linear velocity what makes continuity hold.
        let e = ellipsoid(1.4, 0.9, 1.3, &[1.0, 0.6, 0.35])?;
        let (t, h) = (0.7, 1e-4);
        let (now, before, after) = (e.at(t), e.at(t - h), e.at(t + h));
        for x in [[0.3, -0.2, 0.1], [-0.5, 0.4, 0.2], [0.9, 0.1, -0.3]] {
            assert!(now.ellipsoidal_radius(&x) < 0.9, "test point inside");
            let shift = |k: usize, s: f64| {
                let mut y = x;
                y[k] += s;
                y
            };
            let rho = now.density(&x);
            let v = now.velocity(&x);
            let drho_dt = (after.density(&x) - before.density(&x)) / (2.0 * h);
            let mut div_flux = 0.0;
            for k in 0..3 {
                let (p, m) = (shift(k, h), shift(k, -h));
                div_flux += (now.density(&p) * now.velocity(&p)[k] - now.density(&m) * now.velocity(&m)[k]) / (2.0 * h);
            }
            assert!((drho_dt + div_flux).abs() < 1e-6 * drho_dt.abs(), "continuity at {x:?}");
            for i in 0..3 {
                let dv_dt = (after.velocity(&x)[i] - before.velocity(&x)[i]) / (2.0 * h);
                let mut advect = 0.0;
                for k in 0..3 {
                    advect += v[k] * (now.velocity(&shift(k, h))[i] - now.velocity(&shift(k, -h))[i]) / (2.0 * h);
                }
                let grad_p = (now.pressure(&shift(i, h)) - now.pressure(&shift(i, -h))) / (2.0 * h);
                let residual = dv_dt + advect + grad_p / rho;
                assert!(residual.abs() < 1e-6 * (grad_p / rho).abs(), "Euler {i} at {x:?}: {residual:e}");
            }
        }
        Ok(())
    }

    #[test]
    fn mass_energy_and_moments_against_quadrature() -> Result<(), String> {
        // Ellipse: x = a r cos(phi), y = b r sin(phi), dV = a b r dr dphi; r = sin(theta)
        // removes the endpoint singularity of (1 - r^2)^n.
        let e = ellipsoid(1.4, 0.6, 1.7, &[1.3, 0.45])?;
        let p = e.at(0.8);
        let (a, b) = (p.semi_axes[0], p.semi_axes[1]);
        let integral = |w: &dyn Fn(f64, f64) -> f64| {
            let radial = |th: f64| {
                let r = th.sin();
                let around = |phi: f64| {
                    let (x, y) = (a * r * phi.cos(), b * r * phi.sin());
                    w(x, y) * p.density(&[x, y])
                };
                a * b * r * th.cos() * simpson(around, 0.0, 2.0 * PI, 64)
            };
            simpson(radial, 0.0, 0.5 * PI, 2000)
        };
        let m = integral(&|_, _| 1.0);
        assert!(rel(m, e.mass()) < 1e-10, "mass {m} vs {}", e.mass());
        let moments = [integral(&|x, _| x * x) / m, integral(&|_, y| y * y) / m];
        for k in 0..2 {
            assert!(rel(moments[k], p.second_moments()[k]) < 1e-10, "<x_{k}^2>");
        }
        let v = p.semi_axis_rates;
        let kinetic = integral(&|x, y| 0.5 * ((v[0] / a * x).powi(2) + (v[1] / b * y).powi(2)));
        assert!(rel(kinetic, p.kinetic_energy()) < 1e-10, "kinetic");
        let internal = integral(&|x, y| e.k() * p.density(&[x, y]).powf(e.gamma() - 1.0) / (e.gamma() - 1.0));
        assert!(rel(internal, p.internal_energy()) < 1e-10, "internal");
        Ok(())
    }

    #[test]
    fn profile_fields_and_outside() -> Result<(), String> {
        let e = ellipsoid(GAMMA, K, 1.0, &[1.0, 0.5])?;
        let p = e.at(0.4);
        let (a, b) = (p.semi_axes[0], p.semi_axes[1]);
        assert_eq!(p.density(&[1.01 * a, 0.0]), 0.0);
        assert_eq!(p.density(&[0.0, -1.01 * b]), 0.0);
        assert_eq!(p.velocity(&[0.0, 1.01 * b]), [0.0; 3]);
        assert!(rel(p.density(&[0.0, 0.0]), p.central_density) < 1e-15);
        let x = [0.3 * a, -0.4 * b];
        assert!(rel(p.ellipsoidal_radius(&x), 0.5) < 1e-15);
        // rho_c (1 - 0.25)^1.5
        assert!(rel(p.density(&x), p.central_density * 0.75f64.powf(1.5)) < 1e-14);
        let v = p.velocity(&x);
        assert!(rel(v[0], 0.3 * p.semi_axis_rates[0]) < 1e-14 && rel(v[1], -0.4 * p.semi_axis_rates[1]) < 1e-14);
        assert_eq!(v[2], 0.0);
        assert!(rel(e.pressure(&x, 0.4), K * p.density(&x).powf(GAMMA)) < 1e-12);
        assert!(rel(p.sound_speed(&[0.0, 0.0]), (GAMMA * K * p.central_density.powf(GAMMA - 1.0)).sqrt()) < 1e-15);
        assert!(rel(e.central_density(0.4), p.central_density) < 1e-15);
        // A full 3-vector works for a 2D cloud (the third entry is ignored).
        assert_eq!(p.density(&[x[0], x[1], 7.0]), p.density(&x));
        // Time reversal and rest.
        let (am, vm) = e.semi_axes(-0.4);
        assert!(am[0] == a && am[1] == b && vm[0] == -p.semi_axis_rates[0]);
        assert_eq!(e.semi_axes(0.0), ([1.0, 0.5, 0.0], [0.0; 3]));
        assert!(e.semi_axes(f64::NAN).0[0].is_nan());
        // Without pressure nothing moves.
        let still = ellipsoid(GAMMA, 0.0, 1.0, &[1.0, 0.5])?;
        assert_eq!(still.semi_axes(3.0), ([1.0, 0.5, 0.0], [0.0; 3]));
        Ok(())
    }

    #[test]
    fn track_marches_like_fresh_integrations() -> Result<(), String> {
        let e = ellipsoid(GAMMA, K, 1.0, &[1.0, 0.75, 0.5])?;
        let mut track = e.track();
        for i in 1..=200 {
            let t = 0.01 * f64::from(i);
            let (marched, fresh) = (track.at(t), e.at(t));
            for k in 0..3 {
                assert!(rel(marched.semi_axes[k], fresh.semi_axes[k]) < 1e-10, "t {t} axis {k}");
                assert!(rel(marched.semi_axis_rates[k], fresh.semi_axis_rates[k]) < 1e-10, "t {t} rate {k}");
            }
        }
        // Going back restarts from rest, bitwise like a fresh track.
        assert_eq!(track.at(0.5), e.track().at(0.5));
        assert_eq!(track.ellipsoid(), &e);
        Ok(())
    }
}
