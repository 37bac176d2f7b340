//! The physics: equations of state, artificial viscosity and its switches, and the hydro
//! schemes (each in its own folder under [`schemes`], behind the [`scheme::Scheme`] seam).
//! Everything here is pure arithmetic on one particle or one pair; the neighbour search, the
//! loops, the time integration and the recording live elsewhere and are not imported here.
//!
//! References: Monaghan (1992), ARA&A 30, 543; Price (2012), JCP 231, 759;
//! Springel & Hernquist (2002), MNRAS 333, 649.

pub mod eos;
pub mod scheme;
pub mod schemes;
pub mod viscosity;

pub use eos::Eos;
pub use scheme::{DensitySum, Scheme, Smoothing};
pub use schemes::SchemeSpec;
pub use viscosity::{Switch, Viscosity};


use serde::{Deserialize, Serialize};

use crate::error::{Checked, check, positive};
use crate::kernel::KernelKind;

/// Weight of the approach speed in the signal speed (beta / 2 of Monaghan 1997 with beta = 3).
pub const APPROACH_WEIGHT: f64 = 1.5;

/// Floor on Omega. A particle with few neighbours has Omega near 0 (for the self term alone it
/// is exactly 0), which would blow up its pressure force; an isolated particle gets Omega = 1.
pub const OMEGA_MIN: f64 = 0.2;

/// The grad-h factor Omega_i = 1 + h_i / (d rho_i) d rho_i / d h_i (Price 2012, eq. 104, in the
/// form of Springel & Hernquist 2002, eq. 8), floored at [`OMEGA_MIN`]; 1 for a particle alone.
#[inline]
pub fn omega(h: f64, dim: usize, s: &DensitySum) -> f64 {
    if s.count > 1 { (1.0 + h / (dim as f64 * s.rho) * s.drho_dh).max(OMEGA_MIN) } else { 1.0 }
}

/// dh/dt = -(h / (rho d)) sum_j m_j v_ij . grad_i W_ij (the continuity equation for h ∝
/// rho^(-1/d)); `divv` = sum_j m_j dW_ij/dr v_ij . r_ij / r.
#[inline]
pub fn dh_dt(h: f64, rho: f64, dim: usize, divv: f64) -> f64 {
    h / (rho * dim as f64) * -divv
}

/// The physics of a scene (`[physics]`): the gas, the kernel, the scheme, the integrator and the
/// timestep criteria.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Physics {
    /// Equation of state.
    pub eos: Eos,
    /// Smoothing kernel.
    #[serde(default)]
    pub kernel: KernelKind,
    /// h = hfact (m/rho)^(1/d) (dimensionless); default from the kernel (1.2 for M4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hfact: Option<f64>,
    /// Time integrator.
    #[serde(default)]
    pub integrator: Integrator,
    /// Courant factor C_cfl in dt = C_cfl h / v_sig (dimensionless).
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Force factor C_force in dt = C_force sqrt(h / |a|) (dimensionless).
    #[serde(default = "default_force_factor")]
    pub force_factor: f64,
    /// Energy factor C_u in dt = C_u u / |du/dt| for cooling particles (ideal gas; dimensionless).
    #[serde(default = "default_energy_factor")]
    pub energy_factor: f64,
    /// The hydro scheme and its parameters.
    pub scheme: SchemeSpec,
    /// One global timestep or individual (block) timesteps.
    #[serde(default, skip_serializing_if = "Stepping::is_global")]
    pub stepping: Stepping,
}

/// How particles step in time (`[physics.stepping]`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Stepping {
    /// Every particle takes the smallest timestep any particle allows.
    #[default]
    Global,
    /// Hierarchical (block) timesteps, as in Phantom and SWIFT: each particle in a power-of-two
    /// bin below `dt_max`, kick–drift–kick per bin, with the Saitoh & Makino (2009) limiter and
    /// wake-up. Needs the kick–drift–kick integrator and a Newton–Raphson h.
    Individual {
        /// The longest timestep (time; default t_end / [`DEFAULT_DT_MAX_DIVISIONS`]); rounded
        /// down so that t_end is a whole number of them.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        dt_max: Option<f64>,
    },
}

/// The default dt_max of individual stepping is t_end divided by this.
pub const DEFAULT_DT_MAX_DIVISIONS: f64 = 16.0;

/// At most this many dt_max in t_end (the integer timeline has 64 bits).
pub const MAX_DT_MAX_DIVISIONS: f64 = 1048576.0;

impl Stepping {
    /// Whether this is one global timestep.
    pub fn is_global(&self) -> bool {
        *self == Stepping::Global
    }

    /// Checks the parameters for a run of `t_end` (names relative to `[physics.stepping]`).
    pub fn validate(&self, t_end: f64) -> Checked {
        if let Stepping::Individual { dt_max: Some(dt) } = *self {
            check(positive(dt), "dt_max", || format!("must be positive and finite (got {dt})"))?;
            check(t_end / dt <= MAX_DT_MAX_DIVISIONS, "dt_max", || {
                format!("must be at least t_end / {MAX_DT_MAX_DIVISIONS} = {:.3e} (got {dt})", t_end / MAX_DT_MAX_DIVISIONS)
            })?;
        }
        Ok(())
    }

    /// dt_max for a run of `t_end`, and the whole number of them in t_end (individual stepping).
    pub fn dt_max(&self, t_end: f64) -> Option<(f64, u64)> {
        let Stepping::Individual { dt_max } = *self else { return None };
        let want = dt_max.unwrap_or(t_end / DEFAULT_DT_MAX_DIVISIONS).min(t_end);
        let count = (t_end / want * (1.0 - 1e-12)).ceil().max(1.0);
        Some((t_end / count, count as u64))
    }
}

fn default_cfl() -> f64 {
    0.3
}
fn default_force_factor() -> f64 {
    0.25
}
fn default_energy_factor() -> f64 {
    0.3
}

/// Time integrator of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// The original leapfrog (a midpoint scheme; two force evaluations a step).
    #[default]
    Leapfrog,
    /// Kick–drift–kick leapfrog (one force evaluation a step).
    Kdk,
}

impl Physics {
    /// hfact, defaulting to the kernel's.
    pub fn hfact(&self) -> f64 {
        self.hfact.unwrap_or_else(|| self.kernel.default_hfact())
    }

    /// The timestep factors.
    pub fn timestep_factors(&self) -> scheme::TimestepFactors {
        scheme::TimestepFactors { cfl: self.cfl, force: self.force_factor, energy: self.energy_factor }
    }

    /// Checks every field (names relative to `[physics]`).
    pub fn validate(&self) -> Checked {
        self.eos.validate().map_err(|e| e.within("eos"))?;
        if let Some(hf) = self.hfact {
            check(positive(hf) && hf < 10.0, "hfact", || format!("must be in (0, 10) (got {hf})"))?;
        }
        let cfl = self.cfl;
        check(positive(cfl) && cfl <= 1.0, "cfl", || format!("must be in (0, 1] (got {cfl})"))?;
        let ff = self.force_factor;
        check(positive(ff), "force_factor", || format!("must be positive and finite (got {ff})"))?;
        let ef = self.energy_factor;
        check(positive(ef), "energy_factor", || format!("must be positive and finite (got {ef})"))?;
        self.scheme.validate(&self.eos).map_err(|e| e.within("scheme"))?;
        if !self.stepping.is_global() {
            check(self.integrator == Integrator::Kdk, "stepping", || {
                "individual stepping needs integrator = \"kdk\"".to_string()
            })?;
        }
        Ok(())
    }
}
