//! The original study's method, and its mixture with the grad-h force.
//!
//! - `original`: M4 (or any kernel), h evolved by dh/dt with relaxation, Monaghan–Gingold
//!   viscosity, and the symmetric-kernel force (Monaghan 1992, eq. 3.3; Hernquist & Katz 1989)
//!   a_i = -sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij) grad Wbar_ij,
//!   grad Wbar_ij = (grad W(h_i) + grad W(h_j)) / 2.
//! - `original-grad-h`: the same, but the pressure force in the grad-h form with Omega from the
//!   density pass (Springel & Hernquist 2002; Price 2012, eq. 121):
//!   a_i = -sum_j m_j [P_i/(Omega_i rho_i^2) grad W(h_i) + P_j/(Omega_j rho_j^2) grad W(h_j) + Pi_ij grad Wbar_ij].
//!   With an evolved h, Omega is not the exact correction of a consistent h, but it conserves
//!   energy far better (gas-ball-2d: 3.9e-5 against 3.3e-3 for the symmetric form). This is what
//!   the seed presets (square clouds, asymmetric-2d, cloud-3d, gas balls, vacuum-1d) run.
//!
//! Energy, where the EOS has it (Price 2012, eq. 122 and 39):
//!   du_i/dt = P_i/(Omega_i rho_i^2) sum_j m_j v_ij . grad W(h_i) + 1/2 sum_j m_j Pi_ij v_ij . grad Wbar_ij
//! (grad Wbar_ij in the first sum for the symmetric form). Every pair term is antisymmetric, so
//! momentum is conserved to round-off. The force form, the viscosity and the energy equation are
//! flags of the scheme's constants, not type parameters (one type per kernel and dimension
//! instead of eight; the branches are loop-invariant and predicted).

use std::marker::PhantomData;

use serde::{Deserialize, Serialize};

use crate::error::{Checked, Invalid, check};
use crate::kernel::{Kernel, Scale};
use crate::particles::Particle;
use crate::physics::eos::Eos;
use crate::physics::scheme::{DensitySum, Scheme, SchemeVisitor, Smoothing};
use crate::physics::viscosity::{Viscosity, monaghan_gingold};
use crate::physics::{APPROACH_WEIGHT, omega};
use crate::space::Vector;

/// The parameters of the original method (and of `original-grad-h`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Artificial viscosity: `monaghan-gingold` or `none`.
    #[serde(default = "default_viscosity")]
    pub viscosity: Viscosity,
    /// Fraction of the gap to hfact (m/rho)^(1/d) closed each step (dimensionless, 0..1).
    #[serde(default = "default_relaxation")]
    pub relaxation: f64,
    /// Hard reset of h to hfact (m/rho)^(1/d) every this many steps (0: never).
    #[serde(default)]
    pub reset_every: u64,
}

fn default_viscosity() -> Viscosity {
    Viscosity::MonaghanGingold { alpha: 1.0, beta: 2.0 }
}
fn default_relaxation() -> f64 {
    0.05
}

impl Default for Params {
    fn default() -> Self {
        Params { viscosity: default_viscosity(), relaxation: default_relaxation(), reset_every: 0 }
    }
}

impl Params {
    /// Checks the parameters (fields relative to the scheme).
    pub fn validate(&self) -> Checked {
        match self.viscosity {
            Viscosity::None | Viscosity::MonaghanGingold { .. } => {}
            Viscosity::SignalVelocity { .. } => {
                return Err(Invalid::new(
                    "viscosity",
                    "must be monaghan-gingold or none in the original method (signal-velocity belongs to the modern scheme)",
                ));
            }
        }
        self.viscosity.validate().map_err(|e| e.within("viscosity"))?;
        let z = self.relaxation;
        check(z.is_finite() && (0.0..=1.0).contains(&z), "relaxation", || format!("must be in [0, 1] (got {z})"))
    }
}

/// Visits the original method with the force form `grad_h` for these parameters.
pub fn visit<V: Vector, K: Kernel, F: SchemeVisitor<V>>(
    p: &Params,
    grad_h: bool,
    eos: Eos,
    hfact: f64,
    f: F,
) -> F::Out {
    let (visc, alpha, beta) = match p.viscosity {
        Viscosity::MonaghanGingold { alpha, beta } => (true, alpha, beta),
        _ => (false, 0.0, 0.0),
    };
    let c = Coefficients {
        grad_h,
        visc,
        energy: eos.has_energy(),
        eos,
        hfact,
        alpha,
        beta,
        relaxation: p.relaxation,
        reset_every: p.reset_every,
    };
    f.visit(Original::<K> { c, _kernel: PhantomData })
}

/// The scheme's constants.
#[derive(Clone, Copy, Debug)]
struct Coefficients {
    /// The grad-h force form (else the symmetric kernel's).
    grad_h: bool,
    /// The Monaghan–Gingold viscosity.
    visc: bool,
    /// The energy equation (the EOS has an internal energy).
    energy: bool,
    eos: Eos,
    hfact: f64,
    alpha: f64,
    beta: f64,
    relaxation: f64,
    reset_every: u64,
}

/// The original method with kernel `K`; its constants' flags pick the force form, the
/// Monaghan–Gingold viscosity and the energy equation.
#[derive(Clone, Copy, Debug)]
pub struct Original<K> {
    c: Coefficients,
    _kernel: PhantomData<K>,
}

/// The grad-h factor Omega of a particle (1 for the symmetric form).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Extra {
    /// Omega_i = 1 + h_i/(d rho_i) d rho_i/d h_i (dimensionless).
    pub omega: f64,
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
}

/// The force-pass sums of one particle.
#[derive(Clone, Copy, Debug)]
pub struct ForceSum<V> {
    acc: V,
    dudt: f64,
    /// sum_j m_j dW_ij(h_i)/dr v_ij . r_ij / r (for div v and dh/dt).
    divv: f64,
    vsig: f64,
}

impl<V: Vector, K: Kernel> Scheme<V> for Original<K> {
    type Kernel = K;
    type Extra = Extra;
    type DensityNbr = ();
    type DensitySum = ();
    type ForceNbr = ForceNbr<V>;
    type ForceSum = ForceSum<V>;

    fn name(&self) -> &'static str {
        if self.c.grad_h { "original-grad-h" } else { "original" }
    }
    fn smoothing(&self) -> Smoothing {
        Smoothing::Evolve { relaxation: self.c.relaxation, reset_every: self.c.reset_every }
    }
    fn hfact(&self) -> f64 {
        self.c.hfact
    }
    fn has_energy(&self) -> bool {
        self.c.energy
    }
    fn init_extra(&self, _p: &Particle<V>) -> Extra {
        Extra { omega: 1.0 }
    }

    #[inline]
    fn density_nbr(&self, _p: &Particle<V>, _x: &Extra) {}
    #[inline]
    fn density_pair(&self, _s: &mut (), _j: &(), _w: f64, _dw_dh: f64) {}
    #[inline]
    fn end_density(&self, p: &mut Particle<V>, x: &mut Extra, base: &DensitySum, _s: &()) {
        p.rho = base.rho;
        p.neighbours = base.count;
        x.omega = if self.c.grad_h { omega(p.h, V::DIM, base) } else { 1.0 };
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
        }
    }
    #[inline]
    fn begin_force(&self, i: &ForceNbr<V>) -> ForceSum<V> {
        ForceSum { acc: V::ZERO, dudt: 0.0, divv: 0.0, vsig: i.sound }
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
        // scalar f such that the pair acceleration is -m_j f r_ij / r
        let mut f = if self.c.grad_h { i.p_term * dwi + j.p_term * dwj } else { (i.p_term + j.p_term) * dw_bar };
        if self.c.visc && vdotr < 0.0 {
            let rho_ij = 0.5 * (i.rho + j.rho);
            let c = &self.c;
            let visc =
                monaghan_gingold(c.alpha, c.beta, vdotr, r2, 0.5 * (i.h + j.h), 0.5 * (i.sound + j.sound), rho_ij);
            f += visc * dw_bar;
            if self.c.energy {
                s.dudt += 0.5 * j.mass * visc * dw_bar * w;
            }
        }
        if self.c.energy {
            let dw_self = if self.c.grad_h { dwi } else { dw_bar };
            s.dudt += j.mass * i.p_term * dw_self * w;
        }
        s.acc -= dx * (j.mass * f * inv_r);
        s.divv += j.mass * dwi * vdotr * inv_r;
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
    fn end_force(&self, p: &mut Particle<V>, _x: &mut Extra, s: &ForceSum<V>) {
        p.acc = s.acc;
        if self.c.energy {
            p.dudt = s.dudt;
        }
        p.vsig = s.vsig;
        p.dhdt = crate::physics::dh_dt(p.h, p.rho, V::DIM, s.divv);
    }
}
