//! The pair loops, generic over the scheme: for every particle in parallel (gather form: each
//! particle sums its own neighbours, so there are no write conflicts and the sums do not depend
//! on the thread count), the density pass over the gather lists (r < support h_i) and the force
//! pass over the symmetrised lists (r < support max(h_i, h_j)). The loops call the scheme's pair
//! functions and per-particle hooks and never name a physical term; [`Runner`] holds a scheme and
//! its per-particle fields behind the object-safe [`Passes`], so that the rest of the solver is
//! compiled once per dimension, and each scheme's loops once per (dimension, kernel, scheme).

use rayon::prelude::*;

use crate::frame::Column;
use crate::kernel::Kernel;
use crate::neighbours::{self, NeighbourList, NeighbourMethod, Point};
use crate::particles::{Particle, permute};
use crate::physics::scheme::{DensitySum, Scheme, SchemeVisitor, Smoothing, TimestepFactors};
use crate::smoothing;

/// What the solver asks of a scheme, whatever its type.
pub(crate) trait Passes<V: Point>: Send {
    /// The scheme's name.
    fn name(&self) -> &'static str;
    /// Whether u is evolved.
    fn has_energy(&self) -> bool;
    /// How h is found.
    fn smoothing(&self) -> Smoothing;
    /// hfact (dimensionless).
    fn hfact(&self) -> f64;
    /// W(r, h) of the scheme's kernel.
    fn kernel_w(&self, r: f64, h: f64) -> f64;
    /// The scheme's fields of new particles, and h iterated to consistency.
    fn initialise(&mut self, parts: &mut [Particle<V>], method: NeighbourMethod);
    /// Every derivative at the current positions: h (Newton–Raphson schemes), density, forces.
    fn evaluate(&mut self, parts: &mut [Particle<V>], method: NeighbourMethod);
    /// The end of a step of `dt` (time-dependent switches).
    fn end_step(&mut self, parts: &[Particle<V>], dt: f64);
    /// The smallest timestep any particle allows, and that particle's index.
    fn timestep(&self, parts: &[Particle<V>], c: &TimestepFactors) -> (f64, usize);
    /// Reorders the scheme's fields as the particles were (new k = old `perm[k]`).
    fn permute(&mut self, perm: &[usize]);
    /// The scheme's own fields, for a frame.
    fn columns(&self) -> Vec<Column>;
}

/// A scheme and its per-particle fields, with the loops that run it.
pub(crate) struct Runner<V: Point, S: Scheme<V>> {
    scheme: S,
    extra: Vec<S::Extra>,
    _dim: std::marker::PhantomData<V>,
}

/// Builds the [`Runner`] of whatever scheme it is handed.
pub(crate) struct MakeRunner;

impl<V: Point> SchemeVisitor<V> for MakeRunner {
    type Out = Box<dyn Passes<V>>;
    fn visit<S: Scheme<V>>(self, scheme: S) -> Box<dyn Passes<V>> {
        Box::new(Runner { scheme, extra: Vec::new(), _dim: std::marker::PhantomData })
    }
}

impl<V: Point, S: Scheme<V>> Runner<V, S> {
    /// The density pass at fixed h over `gather` (each row a superset, sorted by index, of the
    /// particles inside the support): the shared estimate, the scheme's sums, its hook.
    fn density_pass(&mut self, parts: &mut [Particle<V>], pos: &[V], mass: &[f64], gather: &NeighbourList) {
        type K<V, S> = <S as Scheme<V>>::Kernel;
        let d = V::DIM;
        let scheme = &self.scheme;
        let nbr: Vec<S::DensityNbr> =
            parts.par_iter().zip(self.extra.par_iter()).map(|(p, x)| scheme.density_nbr(p, x)).collect();
        let sums: Vec<(DensitySum, S::DensitySum)> = (0..parts.len())
            .into_par_iter()
            .map(|i| {
                let h = parts[i].h;
                let pi = pos[i];
                let support2 = (K::<V, S>::SUPPORT * h) * (K::<V, S>::SUPPORT * h);
                let mut base = DensitySum::default();
                let mut own = S::DensitySum::default();
                for &j in gather.of(i) {
                    let j = j as usize;
                    let r2 = (pi - pos[j]).norm2();
                    if r2 >= support2 {
                        continue;
                    }
                    let r = r2.sqrt();
                    let w = K::<V, S>::w(r, h, d);
                    let dw_dh = K::<V, S>::dw_dh(r, h, d);
                    base.rho += mass[j] * w;
                    base.drho_dh += mass[j] * dw_dh;
                    base.count += 1;
                    scheme.density_pair(&mut own, &nbr[j], w, dw_dh);
                }
                (base, own)
            })
            .collect();
        parts
            .par_iter_mut()
            .zip(self.extra.par_iter_mut())
            .zip(sums.par_iter())
            .for_each(|((p, x), (base, own))| scheme.end_density(p, x, base, own));
    }

    /// The force pass over `pairs` (each row a superset, sorted by index, of the particles within
    /// either support): the scheme's pair function for every pair, then its hook.
    fn force_pass(&mut self, parts: &mut [Particle<V>], pos: &[V], pairs: &NeighbourList) {
        type K<V, S> = <S as Scheme<V>>::Kernel;
        let scheme = &self.scheme;
        let nbr: Vec<S::ForceNbr> =
            parts.par_iter().zip(self.extra.par_iter()).map(|(p, x)| scheme.force_nbr(p, x)).collect();
        let support2: Vec<f64> = parts
            .iter()
            .map(|p| {
                let s = K::<V, S>::SUPPORT * p.h;
                s * s
            })
            .collect();
        let sums: Vec<S::ForceSum> = (0..parts.len())
            .into_par_iter()
            .map(|i| {
                let me = &nbr[i];
                let mut s = scheme.begin_force(me);
                let ri = pos[i];
                for &j in pairs.of(i) {
                    let j = j as usize;
                    if j == i {
                        continue;
                    }
                    let dx = ri - pos[j];
                    let r2 = dx.norm2();
                    // coincident particles exert no force (grad W(0) = 0)
                    if r2 == 0.0 || !(r2 < support2[i] || r2 < support2[j]) {
                        continue;
                    }
                    scheme.force_pair(&mut s, me, &nbr[j], dx, r2);
                }
                s
            })
            .collect();
        parts
            .par_iter_mut()
            .zip(self.extra.par_iter_mut())
            .zip(sums.par_iter())
            .for_each(|((p, x), s)| scheme.end_force(p, x, s));
    }
}

impl<V: Point, S: Scheme<V>> Passes<V> for Runner<V, S> {
    fn name(&self) -> &'static str {
        self.scheme.name()
    }
    fn has_energy(&self) -> bool {
        self.scheme.has_energy()
    }
    fn smoothing(&self) -> Smoothing {
        self.scheme.smoothing()
    }
    fn hfact(&self) -> f64 {
        self.scheme.hfact()
    }
    fn kernel_w(&self, r: f64, h: f64) -> f64 {
        S::Kernel::w(r, h, V::DIM)
    }

    fn initialise(&mut self, parts: &mut [Particle<V>], method: NeighbourMethod) {
        self.extra = parts.iter().map(|p| self.scheme.init_extra(p)).collect();
        let pos: Vec<V> = parts.iter().map(|p| p.pos).collect();
        let mass: Vec<f64> = parts.iter().map(|p| p.mass).collect();
        let mut h: Vec<f64> = parts.iter().map(|p| p.h).collect();
        let sums = smoothing::initial::<V, S::Kernel>(method, &pos, &mass, &mut h, self.scheme.hfact());
        for ((p, h), s) in parts.iter_mut().zip(h).zip(sums) {
            p.h = h;
            p.rho = s.rho;
            p.neighbours = s.count;
        }
    }

    fn evaluate(&mut self, parts: &mut [Particle<V>], method: NeighbourMethod) {
        let pos: Vec<V> = parts.iter().map(|p| p.pos).collect();
        let mass: Vec<f64> = parts.iter().map(|p| p.mass).collect();
        let gather = match self.scheme.smoothing() {
            Smoothing::Evolve { .. } => {
                let radius: Vec<f64> = parts.iter().map(|p| S::Kernel::SUPPORT * p.h).collect();
                neighbours::gather(method, &pos, &radius)
            }
            Smoothing::NewtonRaphson { tolerance } => {
                let mut h: Vec<f64> = parts.iter().map(|p| p.h).collect();
                let rho: Vec<f64> = parts.iter().map(|p| p.rho).collect();
                let lists = smoothing::solve_all::<V, S::Kernel>(
                    method,
                    &pos,
                    &mass,
                    &mut h,
                    self.scheme.hfact(),
                    tolerance,
                    &rho,
                );
                for (p, h) in parts.iter_mut().zip(h) {
                    p.h = h;
                }
                lists
            }
        };
        self.density_pass(parts, &pos, &mass, &gather);
        let pairs = gather.symmetrised();
        self.force_pass(parts, &pos, &pairs);
    }

    fn end_step(&mut self, parts: &[Particle<V>], dt: f64) {
        let scheme = &self.scheme;
        parts.par_iter().zip(self.extra.par_iter_mut()).for_each(|(p, x)| scheme.end_step(p, x, dt));
    }

    fn timestep(&self, parts: &[Particle<V>], c: &TimestepFactors) -> (f64, usize) {
        let mut best = (f64::INFINITY, 0);
        for (i, (p, x)) in parts.iter().zip(&self.extra).enumerate() {
            let dt = self.scheme.timestep(p, x, c);
            if dt < best.0 {
                best = (dt, i);
            }
        }
        best
    }

    fn permute(&mut self, perm: &[usize]) {
        permute(&mut self.extra, perm);
    }

    fn columns(&self) -> Vec<Column> {
        let s = &self.scheme;
        s.fields()
            .iter()
            .enumerate()
            .map(|(k, field)| Column { field: *field, values: self.extra.iter().map(|x| s.field(x, k)).collect() })
            .collect()
    }
}
