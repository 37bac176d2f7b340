//! Artificial viscosity and its switches.
//!
//! - Monaghan & Gingold (1983), J. Comput. Phys. 52, 374; Monaghan (1992), ARA&A 30, 543, eq. 4.2:
//!   Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij for approaching pairs (v_ij . r_ij < 0),
//!   mu_ij = h_ij v_ij . r_ij / (r_ij^2 + eta^2 h_ij^2), bars meaning pair averages.
//! - Signal-velocity form, Monaghan (1997), J. Comput. Phys. 136, 298, eq. 4.7:
//!   Pi_ij = -alpha_ij v_sig w_ij / (2 rho_ij), v_sig = c_i + c_j - beta w_ij, w_ij = v_ij . r_hat_ij < 0.
//! - Switches that keep alpha at a floor away from shocks: Morris & Monaghan (1997), J. Comput.
//!   Phys. 136, 41, eq. 11; Cullen & Dehnen (2010), MNRAS 408, 669, eqs. 10–13; both optionally
//!   with the Balsara (1995) limiter |div v| / (|div v| + |curl v| + 1e-4 c / h).

use serde::{Deserialize, Serialize};

use crate::error::{Checked, check, positive};

/// eta^2 in mu_ij: keeps the denominator finite for close pairs (Monaghan 1992).
pub const ETA2: f64 = 0.01;

/// Artificial viscosity of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Viscosity {
    /// No artificial viscosity: the pass never evaluates it.
    None,
    /// Monaghan–Gingold, with linear (`alpha`) and quadratic (`beta`) terms (dimensionless).
    MonaghanGingold {
        /// Linear (bulk) coefficient.
        alpha: f64,
        /// Quadratic (von Neumann–Richtmyer) coefficient.
        beta: f64,
    },
    /// Signal-velocity form (Monaghan 1997), with an optional switch for alpha.
    SignalVelocity {
        /// alpha without a switch, or its starting value with one (dimensionless).
        alpha: f64,
        /// beta in v_sig = c_i + c_j - beta w_ij (dimensionless; 3 in Monaghan 1997).
        beta: f64,
        /// Time-dependent alpha.
        #[serde(default)]
        switch: Switch,
        /// Multiply the viscosity by the Balsara (1995) limiter, suppressing it in shear.
        #[serde(default)]
        balsara: bool,
    },
}

/// Time-dependent viscosity coefficients per particle.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Switch {
    /// alpha constant.
    #[default]
    None,
    /// d alpha/dt = -(alpha - alpha_min) / tau + max(-div v, 0) (alpha_max - alpha),
    /// tau = h / (decay c).
    MorrisMonaghan1997 {
        /// Floor of alpha.
        alpha_min: f64,
        /// Ceiling of alpha.
        alpha_max: f64,
        /// Decay constant (dimensionless, about 0.1–0.2).
        decay: f64,
    },
    /// alpha jumps to alpha_loc = alpha_max A / (A + v_sig^2 / H^2), A = max(-d(div v)/dt, 0),
    /// where a shock approaches, and decays to it on tau = H / (2 decay v_sig) otherwise (H: the
    /// kernel support radius, Cullen & Dehnen's h).
    CullenDehnen2010 {
        /// Floor of alpha.
        alpha_min: f64,
        /// Ceiling of alpha.
        alpha_max: f64,
        /// Decay constant (dimensionless, 0.05 in Cullen & Dehnen 2010).
        decay: f64,
    },
}

impl Viscosity {
    /// Checks the coefficients (fields named relative to the viscosity).
    pub fn validate(&self) -> Checked {
        let coefficients = |alpha: f64, beta: f64| {
            check(alpha.is_finite() && alpha >= 0.0 && beta.is_finite() && beta >= 0.0, "", || {
                format!("alpha and beta must be finite and >= 0 (got {alpha}, {beta})")
            })
        };
        match *self {
            Viscosity::None => Ok(()),
            Viscosity::MonaghanGingold { alpha, beta } => coefficients(alpha, beta),
            Viscosity::SignalVelocity { alpha, beta, switch, .. } => {
                coefficients(alpha, beta)?;
                switch.validate().map_err(|e| e.within("switch"))
            }
        }
    }

    /// Whether any viscous term is evaluated.
    pub fn is_on(&self) -> bool {
        !matches!(self, Viscosity::None)
    }
    /// The switch, if alpha is per particle.
    pub fn switch(&self) -> Switch {
        match self {
            Viscosity::SignalVelocity { switch, .. } => *switch,
            _ => Switch::None,
        }
    }
    /// Starting alpha of every particle.
    pub fn initial_alpha(&self) -> f64 {
        match *self {
            Viscosity::None => 0.0,
            Viscosity::MonaghanGingold { alpha, .. } => alpha,
            Viscosity::SignalVelocity { alpha, switch, .. } => match switch {
                Switch::None => alpha,
                Switch::MorrisMonaghan1997 { alpha_min, .. } | Switch::CullenDehnen2010 { alpha_min, .. } => {
                    alpha.max(alpha_min)
                }
            },
        }
    }
}

impl Switch {
    /// Checks the bounds and the decay constant (fields named relative to the switch).
    pub fn validate(&self) -> Checked {
        match *self {
            Switch::None => Ok(()),
            Switch::MorrisMonaghan1997 { alpha_min, alpha_max, decay }
            | Switch::CullenDehnen2010 { alpha_min, alpha_max, decay } => check(
                alpha_min >= 0.0 && alpha_max >= alpha_min && alpha_max.is_finite() && positive(decay),
                "",
                || "needs 0 <= alpha_min <= alpha_max and decay > 0".to_string(),
            ),
        }
    }
}

/// Pi_ij of Monaghan–Gingold for an approaching pair; zero otherwise.
/// `vdotr` = (v_i - v_j) . (r_i - r_j), `r2` = |r_i - r_j|^2.
#[inline]
pub fn monaghan_gingold(alpha: f64, beta: f64, vdotr: f64, r2: f64, h_ij: f64, c_ij: f64, rho_ij: f64) -> f64 {
    if vdotr >= 0.0 {
        return 0.0;
    }
    let mu = h_ij * vdotr / (r2 + ETA2 * h_ij * h_ij);
    (-alpha * c_ij * mu + beta * mu * mu) / rho_ij
}

/// Pi_ij of the signal-velocity form for `w` = v_ij . r_hat_ij < 0; zero otherwise.
#[inline]
pub fn signal_velocity(alpha_ij: f64, beta: f64, w: f64, c_i: f64, c_j: f64, rho_ij: f64) -> f64 {
    if w >= 0.0 {
        return 0.0;
    }
    let vsig = c_i + c_j - beta * w;
    -0.5 * alpha_ij * vsig * w / rho_ij
}

/// Balsara (1995) limiter from |div v|, |curl v|, sound speed and h (dimensionless, 0..1).
#[inline]
pub fn balsara(div_v: f64, curl_v: f64, c: f64, h: f64) -> f64 {
    let d = div_v.abs();
    let denom = d + curl_v + 1e-4 * c / h;
    if denom > 0.0 { d / denom } else { 1.0 }
}

/// Advances alpha of one particle by `dt` under `switch`. `div_v` and `div_v_prev` are the
/// velocity divergence now and one step ago; `vsig` the particle's signal speed; `support` the
/// kernel's support radius (Cullen & Dehnen's "h" is the support radius, 2h here).
#[inline]
pub fn update_alpha(
    switch: &Switch,
    alpha: f64,
    dt: f64,
    h: f64,
    c: f64,
    vsig: f64,
    div_v: f64,
    div_v_prev: f64,
    limiter: f64,
    support: f64,
) -> f64 {
    match *switch {
        Switch::None => alpha,
        Switch::MorrisMonaghan1997 { alpha_min, alpha_max, decay } => {
            let tau = h / (decay * c.max(1e-300));
            let source = limiter * (-div_v).max(0.0) * (alpha_max - alpha);
            // implicit in the decay term, so that large dt / tau cannot overshoot the floor
            let a = (alpha + dt * (alpha_min / tau + source)) / (1.0 + dt / tau);
            a.clamp(alpha_min, alpha_max)
        }
        Switch::CullenDehnen2010 { alpha_min, alpha_max, decay } => {
            let ddiv_dt = if dt > 0.0 { (div_v - div_v_prev) / dt } else { 0.0 };
            let a_shock = limiter * (-ddiv_dt).max(0.0);
            let vs2 = (vsig * vsig / (support * support)).max(1e-300);
            let alpha_loc = (alpha_max * a_shock / (a_shock + vs2)).max(alpha_min);
            if alpha < alpha_loc {
                alpha_loc
            } else {
                let tau = support / (2.0 * decay * vsig.max(1e-300));
                (alpha_loc + (alpha - alpha_loc) * (-dt / tau).exp()).clamp(alpha_min, alpha_max)
            }
        }
    }
}
