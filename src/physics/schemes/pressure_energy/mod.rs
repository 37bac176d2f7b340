//! Pressure–energy SPH (Saitoh & Makino 2013, ApJ 768, 44, "density-independent SPH"; Hopkins
//! 2013, MNRAS 428, 2840, eqs. 16–18): the pressure is itself a kernel sum,
//!   Pbar_i = (gamma - 1) sum_j m_j u_j W(r_ij, h_i),
//! so it stays smooth across a contact discontinuity where the density jumps, and the pressure
//! "blip" and the spurious surface tension of density-based SPH go away. With h from the same
//! constraint as the modern scheme, rho_i h_i^d = m_i hfact^d (Newton–Raphson), the equations of
//! motion from the Lagrangian are
//!   a_i = -sum_j (gamma-1)^2 m_j u_i u_j [f_ij/Pbar_i grad W(h_i) + f_ji/Pbar_j grad W(h_j)] - viscosity,
//!   du_i/dt = (gamma-1)^2 sum_j m_j u_i u_j f_ij/Pbar_i v_ij . grad W(h_i) + viscous heating,
//!   f_ij = 1 - F_i / (m_j u_j),  F_i = m_i (h_i/(d rho_i)) (d Pbar_i/d h_i) / ((gamma-1) Omega_i),
//! (Hopkins 2013, eq. 12 with the mass-density constraint; for equal masses this is SWIFT's
//! PressureEnergy scheme), and the sound speed c_i = sqrt(gamma Pbar_i / rho_i). Viscosity,
//! switches and the optional conductivity are those of the modern scheme. Needs an ideal gas.

use std::marker::PhantomData;

use crate::frame::{ALPHA, FieldDef};
use crate::kernel::{Kernel, Scale};
use crate::particles::Particle;
use crate::physics::eos::Eos;
use crate::physics::scheme::{DensitySum, Scheme, SchemeVisitor, Smoothing};
use crate::physics::viscosity::{Switch, Viscosity, balsara, signal_velocity, update_alpha};
use crate::physics::{APPROACH_WEIGHT, omega};
use crate::space::Vector;

/// The parameters: those of the modern scheme.
pub use crate::physics::schemes::modern::Params;

/// Visits pressure–energy SPH for these parameters (`eos` must be an ideal gas; validation
/// refuses any other).
pub fn visit<V: Vector, K: Kernel, F: SchemeVisitor<V>>(p: &Params, eos: Eos, hfact: f64, f: F) -> F::Out {
    let gamma = eos.gamma().unwrap_or(5.0 / 3.0);
    let (visc, beta, switch, limiter) = match p.viscosity {
        Viscosity::SignalVelocity { beta, switch, balsara, .. } => (true, beta, switch, balsara),
        _ => (false, 0.0, Switch::None, false),
    };
    let c = Coefficients {
        visc,
        cond: p.conductivity > 0.0,
        gamma,
        hfact,
        tolerance: p.tolerance,
        alpha0: p.viscosity.initial_alpha(),
        beta,
        switch,
        balsara: limiter,
        alpha_u: p.conductivity,
        per_particle_alpha: switch != Switch::None,
    };
    f.visit(PressureEnergy::<K> { c, _kernel: PhantomData })
}

/// The scheme's constants.
#[derive(Clone, Copy, Debug)]
struct Coefficients {
    /// The signal-velocity viscosity.
    visc: bool,
    /// The conductivity (a positive coefficient).
    cond: bool,
    gamma: f64,
    hfact: f64,
    tolerance: f64,
    alpha0: f64,
    beta: f64,
    switch: Switch,
    balsara: bool,
    alpha_u: f64,
    per_particle_alpha: bool,
}

/// Pressure–energy SPH with kernel `K`; the constants' flags choose the viscosity and the
/// conductivity.
#[derive(Clone, Copy, Debug)]
pub struct PressureEnergy<K> {
    c: Coefficients,
    _kernel: PhantomData<K>,
}

/// The scheme's per-particle fields.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Extra {
    /// F_i of the grad-h correction f_ij = 1 - F_i / (m_j u_j) (mass x velocity^2).
    pub grad_h: f64,
    /// Viscosity alpha (dimensionless).
    pub alpha: f64,
    /// div v from the last force pass (1 / time).
    pub div_v: f64,
    /// div v one step earlier (1 / time).
    pub div_v_prev: f64,
    /// |curl v| from the last force pass (1 / time); NaN until the first pass.
    pub curl_v: f64,
}

/// The density sums beyond rho: sum_j m_j u_j W and its h-derivative.
#[derive(Clone, Copy, Debug, Default)]
pub struct PressureSum {
    mu_w: f64,
    mu_dw_dh: f64,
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
    u: f64,
    /// m u.
    mu: f64,
    /// Pbar.
    pbar: f64,
    grad_h: f64,
    alpha: f64,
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

impl<K> PressureEnergy<K> {
    #[inline]
    fn limiter<V: Vector>(&self, p: &Particle<V>, x: &Extra) -> f64 {
        if self.c.balsara && x.curl_v.is_finite() { balsara(x.div_v, x.curl_v, p.sound, p.h) } else { 1.0 }
    }
    /// f_ij = 1 - F_i / (m_j u_j) (1 where particle j carries no energy).
    #[inline]
    fn correction(grad_h_i: f64, mu_j: f64) -> f64 {
        if mu_j > 0.0 { 1.0 - grad_h_i / mu_j } else { 1.0 }
    }
}

impl<V: Vector, K: Kernel> Scheme<V> for PressureEnergy<K> {
    type Kernel = K;
    type Extra = Extra;
    type DensityNbr = f64;
    type DensitySum = PressureSum;
    type ForceNbr = ForceNbr<V>;
    type ForceSum = ForceSum<V>;

    fn name(&self) -> &'static str {
        "pressure-energy"
    }
    fn smoothing(&self) -> Smoothing {
        Smoothing::NewtonRaphson { tolerance: self.c.tolerance }
    }
    fn hfact(&self) -> f64 {
        self.c.hfact
    }
    fn has_energy(&self) -> bool {
        true
    }
    fn init_extra(&self, _p: &Particle<V>) -> Extra {
        Extra { grad_h: 0.0, alpha: self.c.alpha0, div_v: 0.0, div_v_prev: 0.0, curl_v: f64::NAN }
    }

    #[inline]
    fn density_nbr(&self, p: &Particle<V>, _x: &Extra) -> f64 {
        p.mass * p.u
    }
    #[inline]
    fn density_pair(&self, s: &mut PressureSum, mu_j: &f64, w: f64, dw_dh: f64) {
        s.mu_w += mu_j * w;
        s.mu_dw_dh += mu_j * dw_dh;
    }
    #[inline]
    fn end_density(&self, p: &mut Particle<V>, x: &mut Extra, base: &DensitySum, s: &PressureSum) {
        let g1 = self.c.gamma - 1.0;
        p.rho = base.rho;
        p.neighbours = base.count;
        let pbar = g1 * s.mu_w;
        // d Pbar/dh / (gamma - 1) = sum m u dW/dh, so the (gamma - 1) of F cancels
        x.grad_h = p.mass * p.h / (V::DIM as f64 * p.rho) * s.mu_dw_dh / omega(p.h, V::DIM, base);
        p.pressure = pbar;
        p.sound = (self.c.gamma * pbar / p.rho).max(0.0).sqrt();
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
            u: p.u,
            mu: p.mass * p.u,
            pbar: p.pressure,
            grad_h: x.grad_h,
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
        let g1 = self.c.gamma - 1.0;
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let dwi = K::dw_dr_norm(r, i.h, i.dw_norm, d);
        let dwj = K::dw_dr_norm(r, j.h, j.dw_norm, d);
        let dw_bar = 0.5 * (dwi + dwj);
        let dv = i.vel - j.vel;
        let vdotr = dv.dot(dx);
        let w = vdotr * inv_r;
        let uu = g1 * g1 * i.u * j.u;
        let term_i = Self::correction(i.grad_h, j.mu) / i.pbar;
        let term_j = Self::correction(j.grad_h, i.mu) / j.pbar;
        let mut f = uu * (term_i * dwi + term_j * dwj);
        if self.c.visc && vdotr < 0.0 {
            let rho_ij = 0.5 * (i.rho + j.rho);
            let lim = if self.c.balsara { 0.5 * (i.limiter + j.limiter) } else { 1.0 };
            let visc = lim * signal_velocity(0.5 * (i.alpha + j.alpha), self.c.beta, w, i.sound, j.sound, rho_ij);
            f += visc * dw_bar;
            s.dudt += 0.5 * j.mass * visc * dw_bar * w;
        }
        s.dudt += j.mass * uu * term_i * dwi * w;
        if self.c.cond {
            let rho_ij = 0.5 * (i.rho + j.rho);
            let vsig_u = ((i.pbar - j.pbar).abs() / rho_ij).sqrt();
            s.dudt += j.mass * self.c.alpha_u * vsig_u * (i.u - j.u) * dw_bar / rho_ij;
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
        s.vsig = s.vsig.max(i.sound.max(j.sound) + APPROACH_WEIGHT * (-w).max(0.0));
    }

    #[inline]
    fn rates(&self, s: &ForceSum<V>) -> (V, f64) {
        (s.acc, s.dudt)
    }

    #[inline]
    fn velocity(&self, n: &ForceNbr<V>) -> V {
        n.vel
    }

    #[inline]
    fn end_force(&self, p: &mut Particle<V>, x: &mut Extra, s: &ForceSum<V>) {
        p.acc = s.acc;
        p.dudt = s.dudt;
        p.vsig = s.vsig;
        p.dhdt = crate::physics::dh_dt(p.h, p.rho, V::DIM, s.divv);
        x.div_v = -s.divv / p.rho;
        if self.c.balsara {
            let c = s.curl;
            x.curl_v = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt() / p.rho;
        }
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
