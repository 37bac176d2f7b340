//! Diagnostics of a particle state: energies, momenta, extremes, neighbour counts and the
//! front radius (the radius about the centre of mass that encloses 99% of the mass).

use crate::frame::Diagnostics;
use crate::particles::Particle;
use crate::physics::Eos;
use crate::space::Vector;

/// Fraction of the mass inside the front radius.
pub const FRONT_MASS_FRACTION: f64 = 0.99;

/// Computes the diagnostics of `p` (sequential sums, so the result does not depend on the
/// thread count); `energy` says whether u is evolved. `step`, `time` and `dt` are filled in by
/// the caller.
pub fn compute<V: Vector>(p: &[Particle<V>], eos: &Eos, energy: bool) -> Diagnostics {
    let mut d = sums(p, eos, energy);
    d.front_radius = front_radius(p, FRONT_MASS_FRACTION);
    d
}

/// [`compute`] without the front radius (left 0), which sorts the particles by radius: the
/// sums and extremes in one pass.
pub fn sums<V: Vector>(p: &[Particle<V>], eos: &Eos, energy: bool) -> Diagnostics {
    let n = p.len();
    let mut d = Diagnostics {
        density_min: f64::INFINITY,
        density_max: f64::NEG_INFINITY,
        h_min: f64::INFINITY,
        h_max: f64::NEG_INFINITY,
        ..Default::default()
    };
    let mut mom = V::ZERO;
    let mut ang = [0.0; 3];
    let mut neigh = 0u64;
    for q in p {
        let m = q.mass;
        let u = if energy { q.u } else { 0.0 };
        d.kinetic += 0.5 * m * q.vel.norm2();
        d.internal += m * eos.specific_energy(q.rho, u);
        mom += q.vel * m;
        let l = V::cross3(q.pos, q.vel);
        for k in 0..3 {
            ang[k] += m * l[k];
        }
        d.density_min = d.density_min.min(q.rho);
        d.density_max = d.density_max.max(q.rho);
        d.h_min = d.h_min.min(q.h);
        d.h_max = d.h_max.max(q.h);
        neigh += u64::from(q.neighbours);
    }
    d.total = d.kinetic + d.internal;
    d.momentum = mom.norm2().sqrt();
    d.angular_momentum = (ang[0] * ang[0] + ang[1] * ang[1] + ang[2] * ang[2]).sqrt();
    d.neighbours_mean = if n > 0 { neigh as f64 / n as f64 } else { 0.0 };
    d
}

/// Centre of mass.
pub fn centre_of_mass<V: Vector>(p: &[Particle<V>]) -> V {
    let mut c = V::ZERO;
    let mut m = 0.0;
    for q in p {
        c += q.pos * q.mass;
        m += q.mass;
    }
    if m > 0.0 { c * (1.0 / m) } else { c }
}

/// Radius about the centre of mass enclosing `fraction` of the mass.
pub fn front_radius<V: Vector>(p: &[Particle<V>], fraction: f64) -> f64 {
    let c = centre_of_mass(p);
    let mut rm: Vec<(f64, f64)> = p.iter().map(|q| ((q.pos - c).norm2(), q.mass)).collect();
    rm.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = rm.iter().map(|x| x.1).sum();
    let mut acc = 0.0;
    for (r2, m) in &rm {
        acc += m;
        if acc >= fraction * total {
            return r2.sqrt();
        }
    }
    rm.last().map(|x| x.0.sqrt()).unwrap_or(0.0)
}
