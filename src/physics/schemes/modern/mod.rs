//! The modern scheme (Phantom-like): h from rho_i h_i^d = m_i hfact^d by Newton–Raphson with the
//! grad-h terms Omega (Price 2012, JCP 231, 759, eqs. 104, 121, 122), signal-velocity viscosity
//! (Monaghan 1997, eq. 4.7) with a time-dependent alpha (Morris & Monaghan 1997, or Cullen &
//! Dehnen 2010) and the Balsara (1995) limiter, and artificial conductivity (Price 2008, eq. 28).
//!
//!   a_i = -sum_j m_j [P_i/(Omega_i rho_i^2) grad W(h_i) + P_j/(Omega_j rho_j^2) grad W(h_j) + Pi_ij grad Wbar_ij]
//!   du_i/dt = P_i/(Omega_i rho_i^2) sum_j m_j v_ij . grad W(h_i) + 1/2 sum_j m_j Pi_ij v_ij . grad Wbar_ij
//!             + sum_j m_j alpha_u v_sig^u (u_i - u_j) Fbar_ij / rho_ij,   v_sig^u = sqrt(|P_i - P_j| / rho_ij).
//!
//! The viscosity, the energy equation and the conductivity (only with the energy equation) are
//! switched by flags of the scheme's constants, not by type parameters: one type per kernel and
//! dimension instead of six (the branches are loop-invariant and predicted; measured in the
//! commit that made them flags).

use std::marker::PhantomData;

use serde::{Deserialize, Serialize};

use crate::error::{Checked, Invalid, check};
use crate::frame::{ALPHA, FieldDef};
use crate::kernel::{Kernel, Scale};
use crate::particles::Particle;
use crate::physics::eos::Eos;
use crate::physics::scheme::{DensitySum, Scheme, SchemeVisitor, Smoothing};
use crate::physics::viscosity::{Switch, Viscosity, balsara, signal_velocity, update_alpha};
use crate::physics::{APPROACH_WEIGHT, omega};
use crate::space::Vector;

/// The parameters of the modern scheme (and of pressure–energy SPH).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Artificial viscosity: `signal-velocity` (with its switch and limiter) or `none`.
    #[serde(default = "default_viscosity")]
    pub viscosity: Viscosity,
    /// Convergence of the Newton–Raphson h, |dh/h| (dimensionless; 1e-4 is the field's usual).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Artificial conductivity alpha_u (Price 2008; dimensionless, 0 = off; needs an ideal gas).
    #[serde(default)]
    pub conductivity: f64,
}

fn default_viscosity() -> Viscosity {
    Viscosity::SignalVelocity {
        alpha: 1.0,
        beta: 2.0,
        switch: Switch::CullenDehnen2010 { alpha_min: 0.05, alpha_max: 1.0, decay: 0.05 },
        balsara: false,
    }
}
fn default_tolerance() -> f64 {
    1e-4
}

impl Default for Params {
    fn default() -> Self {
        Params { viscosity: default_viscosity(), tolerance: default_tolerance(), conductivity: 0.0 }
    }
}

impl Params {
    /// Checks the parameters (fields relative to the scheme) for a gas with EOS `eos`.
    pub fn validate(&self, eos: &Eos) -> Checked {
        if let Viscosity::MonaghanGingold { .. } = self.viscosity {
            return Err(Invalid::new(
                "viscosity",
                "must be signal-velocity or none here (monaghan-gingold belongs to the original method)",
            ));
        }
        self.viscosity.validate().map_err(|e| e.within("viscosity"))?;
        let tol = self.tolerance;
        check(tol.is_finite() && tol > 0.0 && tol <= 0.1, "tolerance", || format!("must be in (0, 0.1] (got {tol})"))?;
        let k = self.conductivity;
        check(k.is_finite() && k >= 0.0, "conductivity", || format!("must be finite and >= 0 (got {k})"))?;
        check(k == 0.0 || eos.has_energy(), "conductivity", || {
            "needs an ideal gas (there is no internal energy to conduct): set it to 0".to_string()
        })
    }
}

/// Visits the modern scheme for these parameters.
pub fn visit<V: Vector, K: Kernel, F: SchemeVisitor<V>>(p: &Params, eos: Eos, hfact: f64, f: F) -> F::Out {
    let (visc, alpha, beta, switch, limiter) = match p.viscosity {
        Viscosity::SignalVelocity { alpha, beta, switch, balsara } => (true, alpha, beta, switch, balsara),
        _ => (false, 0.0, 0.0, Switch::None, false),
    };
    let energy = eos.has_energy();
    let c = Coefficients {
        visc,
        energy,
        cond: energy && p.conductivity > 0.0,
        eos,
        hfact,
        tolerance: p.tolerance,
        alpha0: p.viscosity.initial_alpha(),
        beta,
        switch,
        balsara: limiter,
        alpha_u: p.conductivity,
        per_particle_alpha: switch != Switch::None,
    };
    let _ = alpha;
    f.visit(Modern::<K> { c, _kernel: PhantomData })
}

/// The scheme's constants.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coefficients {
    /// The signal-velocity viscosity.
    pub(crate) visc: bool,
    /// The energy equation (the EOS has an internal energy).
    pub(crate) energy: bool,
    /// The conductivity (with the energy equation and a positive coefficient only).
    pub(crate) cond: bool,
    pub(crate) eos: Eos,
    pub(crate) hfact: f64,
    pub(crate) tolerance: f64,
    /// alpha of every particle at the start (the constant alpha without a switch).
    pub(crate) alpha0: f64,
    pub(crate) beta: f64,
    pub(crate) switch: Switch,
    pub(crate) balsara: bool,
    pub(crate) alpha_u: f64,
    pub(crate) per_particle_alpha: bool,
}

/// The modern scheme with kernel `K`.
#[derive(Clone, Copy, Debug)]
pub struct Modern<K> {
    c: Coefficients,
    _kernel: PhantomData<K>,
}

/// The modern scheme's per-particle fields.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Extra {
    /// Omega_i (dimensionless).
    pub omega: f64,
    /// Viscosity alpha (dimensionless).
    pub alpha: f64,
    /// div v from the last force pass (1 / time).
    pub div_v: f64,
    /// div v one step earlier (1 / time).
    pub div_v_prev: f64,
    /// |curl v| from the last force pass (1 / time); NaN until the first pass.
    pub curl_v: f64,
}

/// A particle as its neighbours see it in the force pass.
#[derive(Clone, Copy, Debug)]
pub struct ForceNbr<V> {
    vel: V,
    h: f64,
    /// The kernel's gradient normalisation at h, sigma_d / h^(d+1) ([`Scale::dw`]; the force pass
    /// reads no other, and a view is one of every particle's).
    dw_norm: f64,
    rho: f64,
    sound: f64,
    mass: f64,
    /// P / (Omega rho^2).
    p_term: f64,
    pressure: f64,
    u: f64,
    alpha: f64,
    /// Balsara factor (1 without the limiter).
    limiter: f64,
}

/// The force-pass sums of one particle.
#[derive(Clone, Copy, Debug)]
pub struct ForceSum<V> {
    acc: V,
    dudt: f64,
    divv: f64,
    curl: [f64; 3],
    vsig: f64,
}

impl<K> Modern<K> {
    /// The Balsara factor of a particle from its last div v and curl v (1 until they exist).
    #[inline]
    fn limiter<V: Vector>(&self, p: &Particle<V>, x: &Extra) -> f64 {
        if self.c.balsara && x.curl_v.is_finite() { balsara(x.div_v, x.curl_v, p.sound, p.h) } else { 1.0 }
    }
}

impl<V: Vector, K: Kernel> Scheme<V> for Modern<K> {
    type Kernel = K;
    type Extra = Extra;
    type DensityNbr = ();
    type DensitySum = ();
    type ForceNbr = ForceNbr<V>;
    type ForceSum = ForceSum<V>;

    fn name(&self) -> &'static str {
        "modern"
    }
    fn smoothing(&self) -> Smoothing {
        Smoothing::NewtonRaphson { tolerance: self.c.tolerance }
    }
    fn hfact(&self) -> f64 {
        self.c.hfact
    }
    fn has_energy(&self) -> bool {
        self.c.energy
    }
    fn init_extra(&self, _p: &Particle<V>) -> Extra {
        Extra { omega: 1.0, alpha: self.c.alpha0, div_v: 0.0, div_v_prev: 0.0, curl_v: f64::NAN }
    }

    #[inline]
    fn density_nbr(&self, _p: &Particle<V>, _x: &Extra) {}
    #[inline]
    fn density_pair(&self, _s: &mut (), _j: &(), _w: f64, _dw_dh: f64) {}
    #[inline]
    fn end_density(&self, p: &mut Particle<V>, x: &mut Extra, base: &DensitySum, _s: &()) {
        p.rho = base.rho;
        p.neighbours = base.count;
        x.omega = omega(p.h, V::DIM, base);
        let (pressure, sound) = self.c.eos.pressure_sound(p.rho, if self.c.energy { p.u } else { 0.0 });
        p.pressure = pressure;
        p.sound = sound;
    }

    #[inline]
    fn force_nbr(&self, p: &Particle<V>, x: &Extra) -> ForceNbr<V> {
        ForceNbr {
            vel: p.vel,
            h: p.h,
            dw_norm: Scale::new::<K>(p.h, V::DIM).dw,
            rho: p.rho,
            sound: p.sound,
            mass: p.mass,
            p_term: p.pressure / (x.omega * p.rho * p.rho),
            pressure: p.pressure,
            u: p.u,
            alpha: if self.c.per_particle_alpha { x.alpha } else { self.c.alpha0 },
            limiter: self.limiter(p, x),
        }
    }
    #[inline]
    fn begin_force(&self, i: &ForceNbr<V>) -> ForceSum<V> {
        ForceSum { acc: V::ZERO, dudt: 0.0, divv: 0.0, curl: [0.0; 3], vsig: i.sound }
    }

    #[inline]
    fn force_pair(&self, s: &mut ForceSum<V>, i: &ForceNbr<V>, j: &ForceNbr<V>, dx: V, r2: f64) {
        let d = V::DIM;
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let dwi = K::dw_dr_norm(r, i.h, i.dw_norm, d);
        let dwj = K::dw_dr_norm(r, j.h, j.dw_norm, d);
        let dw_bar = 0.5 * (dwi + dwj);
        let dv = i.vel - j.vel;
        let vdotr = dv.dot(dx);
        let w = vdotr * inv_r;
        let mut f = i.p_term * dwi + j.p_term * dwj;
        if self.c.visc && vdotr < 0.0 {
            let rho_ij = 0.5 * (i.rho + j.rho);
            let lim = if self.c.balsara { 0.5 * (i.limiter + j.limiter) } else { 1.0 };
            let visc = lim * signal_velocity(0.5 * (i.alpha + j.alpha), self.c.beta, w, i.sound, j.sound, rho_ij);
            f += visc * dw_bar;
            if self.c.energy {
                s.dudt += 0.5 * j.mass * visc * dw_bar * w;
            }
        }
        if self.c.energy {
            s.dudt += j.mass * i.p_term * dwi * w;
            if self.c.cond {
                let rho_ij = 0.5 * (i.rho + j.rho);
                let vsig_u = ((i.pressure - j.pressure).abs() / rho_ij).sqrt();
                s.dudt += j.mass * self.c.alpha_u * vsig_u * (i.u - j.u) * dw_bar / rho_ij;
            }
        }
        s.acc -= dx * (j.mass * f * inv_r);
        s.divv += j.mass * dwi * vdotr * inv_r;
        if self.c.balsara {
            let cr = V::cross3(dv, dx);
            let m = j.mass * dwi * inv_r;
            for k in 0..3 {
                s.curl[k] += m * cr[k];
            }
        }
        // signal speed: the faster sound speed plus the approach speed (Monaghan 1997)
        s.vsig = s.vsig.max(i.sound.max(j.sound) + APPROACH_WEIGHT * (-w).max(0.0));
    }

    #[inline]
    fn rates(&self, s: &ForceSum<V>) -> (V, f64) {
        (s.acc, if self.c.energy { s.dudt } else { 0.0 })
    }

    #[inline]
    fn velocity(&self, n: &ForceNbr<V>) -> V {
        n.vel
    }

    #[inline]
    fn end_force(&self, p: &mut Particle<V>, x: &mut Extra, s: &ForceSum<V>) {
        p.acc = s.acc;
        if self.c.energy {
            p.dudt = s.dudt;
        }
        p.vsig = s.vsig;
        p.dhdt = crate::physics::dh_dt(p.h, p.rho, V::DIM, s.divv);
        // div v_i = -(1/rho_i) sum_j m_j v_ij . grad_i W_ij (Monaghan 1992, eq. 2.16)
        x.div_v = -s.divv / p.rho;
        if self.c.balsara {
            let c = s.curl;
            x.curl_v = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt() / p.rho;
        }
    }

    #[inline]
    fn predict(&self, p: &mut Particle<V>, _x: &mut Extra) {
        let (pressure, sound) = self.c.eos.pressure_sound(p.rho, if self.c.energy { p.u } else { 0.0 });
        p.pressure = pressure;
        p.sound = sound;
    }

    fn end_step(&self, p: &Particle<V>, x: &mut Extra, dt: f64) {
        if !self.c.per_particle_alpha {
            return;
        }
        let lim = if self.c.balsara && x.curl_v.is_finite() { balsara(x.div_v, x.curl_v, p.sound, p.h) } else { 1.0 };
        x.alpha = update_alpha(
            &self.c.switch,
            x.alpha,
            dt,
            p.h,
            p.sound,
            p.vsig,
            x.div_v,
            x.div_v_prev,
            lim,
            K::SUPPORT * p.h,
        );
        x.div_v_prev = x.div_v;
    }

    fn fields(&self) -> &'static [FieldDef] {
        if self.c.per_particle_alpha { &[ALPHA] } else { &[] }
    }
    fn field(&self, x: &Extra, _k: usize) -> f64 {
        x.alpha
    }
}
