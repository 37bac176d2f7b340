//! Equations of state. A barotropic gas needs no energy equation; an ideal gas integrates the
//! internal energy per unit mass u.

use serde::{Deserialize, Serialize};

use crate::error::{Checked, check, positive};

/// Equation of state (units: pressure = density * velocity^2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Eos {
    /// Polytrope P = K rho^gamma (the original method; gamma > 1).
    Barotropic {
        /// Polytropic constant K (pressure / density^gamma).
        k: f64,
        /// Adiabatic index (dimensionless, > 1).
        gamma: f64,
    },
    /// Ideal gas P = (gamma - 1) rho u.
    IdealGas {
        /// Adiabatic index (dimensionless, > 1).
        gamma: f64,
    },
    /// Isothermal P = c_s^2 rho.
    Isothermal {
        /// Sound speed c_s.
        sound_speed: f64,
    },
}

impl Eos {
    /// Checks the parameters (fields named relative to the EOS: `k`, `gamma`, `sound_speed`).
    pub fn validate(&self) -> Checked {
        match *self {
            Eos::Barotropic { k, gamma } => {
                check(positive(k), "k", || format!("must be positive and finite (got {k})"))?;
                check(gamma.is_finite() && gamma > 1.0, "gamma", || {
                    format!("must be > 1 for a polytrope (got {gamma})")
                })
            }
            Eos::IdealGas { gamma } => {
                check(gamma.is_finite() && gamma > 1.0, "gamma", || format!("must be > 1 (got {gamma})"))
            }
            Eos::Isothermal { sound_speed } => check(positive(sound_speed), "sound_speed", || {
                format!("must be positive and finite (got {sound_speed})")
            }),
        }
    }

    /// The adiabatic index, where the EOS has one.
    pub fn gamma(&self) -> Option<f64> {
        match *self {
            Eos::Barotropic { gamma, .. } | Eos::IdealGas { gamma } => Some(gamma),
            Eos::Isothermal { .. } => None,
        }
    }

    /// Whether the internal-energy equation is integrated.
    pub fn has_energy(&self) -> bool {
        matches!(self, Eos::IdealGas { .. })
    }

    /// (pressure, sound speed) at density `rho` and internal energy `u` (ignored unless ideal gas).
    #[inline]
    pub fn pressure_sound(&self, rho: f64, u: f64) -> (f64, f64) {
        match *self {
            Eos::Barotropic { k, gamma } => {
                let p = k * rho.powf(gamma);
                (p, (gamma * p / rho).max(0.0).sqrt())
            }
            Eos::IdealGas { gamma } => {
                let p = (gamma - 1.0) * rho * u;
                (p, (gamma * (gamma - 1.0) * u).max(0.0).sqrt())
            }
            Eos::Isothermal { sound_speed } => (sound_speed * sound_speed * rho, sound_speed),
        }
    }

    /// Specific internal energy stored by a barotropic or isothermal gas at density `rho`
    /// (K rho^(gamma-1)/(gamma-1); for the isothermal gas c^2 ln rho is not bounded, so 0),
    /// or `u` for the ideal gas.
    #[inline]
    pub fn specific_energy(&self, rho: f64, u: f64) -> f64 {
        match *self {
            Eos::Barotropic { k, gamma } => k * rho.powf(gamma - 1.0) / (gamma - 1.0),
            Eos::IdealGas { .. } => u,
            Eos::Isothermal { .. } => 0.0,
        }
    }
}
