//! Exact and semi-analytic reference solutions used to validate the SPH solver.
//!
//! * [`gas_ball`]: homologous expansion of a polytropic gas ball into vacuum
//!   (Sedov, *Similarity and Dimensional Methods in Mechanics*, 1959, ch. IV;
//!   Anisimov & Lysikov, *J. Appl. Math. Mech.* 34, 882, 1970).
//! * [`dyson`]: the same polytrope released from an ellipsoid, each semi-axis
//!   on its own (Dyson, *J. Math. Mech.* 18, 91, 1968).
//! * [`rarefaction`]: planar release of a uniform gas into vacuum, the centred
//!   simple wave (Courant & Friedrichs, *Supersonic Flow and Shock Waves*, 1948,
//!   ch. III; Landau & Lifshitz, *Fluid Mechanics*, 2nd ed., ch. X).
//! * [`riemann`]: exact Riemann solver for the ideal gas (Toro, *Riemann Solvers
//!   and Numerical Methods for Fluid Dynamics*, 3rd ed., 2009, ch. 4).
//! * [`sedov`]: Sedov–Taylor point blast (Sedov 1959, ch. IV; Landau & Lifshitz
//!   § 106; Kamm & Timmes, LA-UR-07-2849, 2007).
//!
//! The adaptive integrator shared by [`gas_ball`], [`dyson`] and [`sedov`] is the
//! Dormand–Prince 5(4) pair (Dormand & Prince, *J. Comput. Appl. Math.* 6, 19,
//! 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*, 2nd ed., § II.5, table 5.2).

pub mod dyson;
pub mod gas_ball;
pub mod rarefaction;
pub mod riemann;
pub mod sedov;

pub use dyson::{DysonEllipsoid, DysonProfile, DysonTrack};
pub use gas_ball::{GasBall, GasBallProfile};
pub use rarefaction::PlanarRelease;
pub use riemann::{RiemannProblem, RiemannState};
pub use sedov::Sedov;

// Dormand–Prince 5(4) tableau (Hairer, Nørsett & Wanner, table II.5.2).
const DP_C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const DP_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// Fifth-order weights (equal to the last row of `DP_A`: first same as last).
const DP_B: [f64; 7] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0];
/// Embedded fourth-order weights, used only for the error estimate.
const DP_B4: [f64; 7] =
    [5179.0 / 57600.0, 0.0, 7571.0 / 16695.0, 393.0 / 640.0, -92097.0 / 339200.0, 187.0 / 2100.0, 1.0 / 40.0];

/// Adaptive Dormand–Prince 5(4) integrator for a small system `dy/dt = f(t, y)`.
///
/// The accepted step size is kept between calls of [`Dopri5::advance`], so a
/// solution can be marched through a list of output points cheaply.
#[derive(Clone, Copy, Debug)]
struct Dopri5 {
    rtol: f64,
    atol: f64,
    /// Magnitude of the next step to try.
    h: f64,
}

impl Dopri5 {
    /// Tolerances are per component: `|err| <= atol + rtol |y|`.
    fn new(rtol: f64, atol: f64, h0: f64) -> Self {
        Self { rtol, atol, h: h0.abs() }
    }

    /// Integrates from `(t, y)` to `t_end` (either direction).
    ///
    /// Returns `None` if the step size collapses, the step budget is exhausted
    /// or the solution stops being finite.
    fn advance<const N: usize, F>(&mut self, f: &F, mut t: f64, mut y: [f64; N], t_end: f64) -> Option<[f64; N]>
    where
        F: Fn(f64, &[f64; N]) -> [f64; N],
    {
        const MAX_STEPS: usize = 1_000_000;
        if t == t_end {
            return Some(y);
        }
        let dir = (t_end - t).signum();
        let mut k = [[0.0; N]; 7];
        k[0] = f(t, &y);
        for _ in 0..MAX_STEPS {
            let remaining = (t_end - t).abs();
            // Land exactly on t_end rather than leaving a sliver of a step.
            let last = self.h >= remaining * (1.0 - 1e-12);
            let h = if last { remaining } else { self.h };
            let hs = dir * h;
            for s in 1..7 {
                let mut ys = y;
                for (i, yi) in ys.iter_mut().enumerate() {
                    let mut acc = 0.0;
                    for j in 0..s {
                        acc += DP_A[s][j] * k[j][i];
                    }
                    *yi += hs * acc;
                }
                k[s] = f(t + DP_C[s] * hs, &ys);
            }
            let mut y_new = y;
            let mut err: f64 = 0.0;
            for i in 0..N {
                let mut inc = 0.0;
                let mut e = 0.0;
                for s in 0..7 {
                    inc += DP_B[s] * k[s][i];
                    e += (DP_B[s] - DP_B4[s]) * k[s][i];
                }
                y_new[i] = y[i] + hs * inc;
                let scale = self.atol + self.rtol * y[i].abs().max(y_new[i].abs());
                err = err.max((hs * e).abs() / scale);
            }
            if err.is_finite() && y_new.iter().all(|v| v.is_finite()) && err <= 1.0 {
                t = if last { t_end } else { t + hs };
                y = y_new;
                k[0] = k[6];
                let grow = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
                // A step clipped to hit t_end says little about the usable size.
                if !last || grow < 1.0 {
                    self.h = h * grow;
                }
                if last {
                    return Some(y);
                }
            } else {
                let shrink = if err.is_finite() { (0.9 * err.powf(-0.2)).clamp(0.1, 0.9) } else { 0.1 };
                self.h = h * shrink;
            }
            if self.h.is_nan() || self.h <= 1e-14 * t.abs().max(1e-300) {
                return None;
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dopri_tableau_order_conditions() {
        for s in 0..7 {
            let row: f64 = DP_A[s].iter().sum();
            assert!((row - DP_C[s]).abs() < 1e-15, "row {s}");
        }
        for (b, name) in [(DP_B, "b5"), (DP_B4, "b4")] {
            let m = |p: i32| -> f64 { (0..7).map(|s| b[s] * DP_C[s].powi(p)).sum() };
            for p in 0..4 {
                let want = 1.0 / f64::from(p + 1);
                assert!((m(p) - want).abs() < 1e-14, "{name} moment {p}");
            }
        }
        let m4: f64 = (0..7).map(|s| DP_B[s] * DP_C[s].powi(4)).sum();
        assert!((m4 - 0.2).abs() < 1e-14);
    }

    #[test]
    fn dopri_exponential_and_oscillator() -> Result<(), String> {
        let mut ode = Dopri5::new(1e-12, 1e-14, 1e-3);
        let y = ode.advance(&|_, y: &[f64; 1]| [y[0]], 0.0, [1.0], 3.0).ok_or("failed")?;
        assert!((y[0] / 3f64.exp() - 1.0).abs() < 1e-11, "{}", y[0]);
        // Backwards in time.
        let mut ode = Dopri5::new(1e-12, 1e-14, 1e-3);
        let y = ode.advance(&|_, y: &[f64; 2]| [y[1], -y[0]], 0.0, [0.0, 1.0], -10.0).ok_or("failed")?;
        assert!((y[0] - (-10f64).sin()).abs() < 1e-10, "{}", y[0]);
        assert!((y[1] - (-10f64).cos()).abs() < 1e-10, "{}", y[1]);
        Ok(())
    }
}
