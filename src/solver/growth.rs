//! The doubling of a growing box (`[growth]`, [`crate::scene::growth`]): at each time of the
//! scene's schedule, with every particle synchronised, each 2 x 2 x 2 block of the lattice the
//! run started from becomes one particle in the middle of a periodic box twice as wide, and the
//! rest of that box is tiled with the ambient gas at the doubled spacing. The particle count
//! stays the same and every particle keeps its resolution relative to the blast: a shock
//! 25 spacings wide at 1 ms is still about 20 wide at 60 ms, where one fixed box would have
//! had 4 at 1 ms (trinity-3d).
//!
//! A block is the particles whose ids (their lattice indices at the start of the stage: axis 0
//! fastest, as the generator lays a box lattice) share each index halved. Its particle gets the
//! block's mass, momentum and total energy (kinetic + internal): mass, momentum and energy are
//! conserved exactly, the kinetic energy of the block's internal motion going to heat; its
//! position is the block's centre of mass (in the periodic box's minimum image) and its scheme
//! fields (the viscosity switch) those of the block's member of highest pressure, the most
//! shocked one. Equal masses stay equal: a block holds 8 particles of the ambient cell's mass,
//! as a new cell of the doubled spacing does. The new particles' ids are their lattice indices
//! in the doubled box, so that the next doubling finds its blocks the same way. h and density
//! are iterated afresh on the new particles; individual stepping opens a new timeline there.

use super::timebins::Timeline;
use super::{GROUP_SIZE, Simulation, in_domain};
use crate::domain::{Domain, PeriodicBox};
use crate::error::{Error, Result};
use crate::neighbours::Point;
use crate::neighbours::groups::leaf_groups;
use crate::particles::{Particle, morton_bits, morton_sort, permute};
use crate::scene::growth::{lattice_count, stage_box};
use crate::scene::{Layout, Scene, Shape};
use crate::smoothing;

/// The lattice of a growing scene: particles a side, and the box of each stage.
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    /// Particles a side (each a multiple of 4).
    pub counts: Vec<usize>,
    /// The box at the start (lower and upper corners).
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// The ambient gas: density and internal energy per unit mass.
    pub density: f64,
    pub u: f64,
}

impl Lattice {
    /// The lattice of `scene`'s one box region (`None` if the scene does not grow).
    pub fn of(scene: &Scene) -> Option<Lattice> {
        scene.growth?;
        let r = scene.regions.first()?;
        let (Shape::Box { min, max }, &Layout::Lattice { spacing }) = (&r.shape, &r.layout) else { return None };
        let gamma = match scene.physics.eos {
            crate::physics::Eos::IdealGas { gamma } => gamma,
            _ => return None,
        };
        Some(Lattice {
            counts: min.iter().zip(max).map(|(a, b)| lattice_count(b - a, spacing)).collect(),
            lo: min.clone(),
            hi: max.clone(),
            density: r.density,
            u: r.pressure.unwrap_or(0.0) / ((gamma - 1.0) * r.density),
        })
    }

    /// The box after `stage` doublings.
    pub fn stage_box(&self, stage: usize) -> (Vec<f64>, Vec<f64>) {
        stage_box(&self.lo, &self.hi, stage)
    }

    /// The lattice index of id `id` (axis 0 fastest).
    fn index(&self, id: u32) -> [usize; 3] {
        let mut rem = id as usize;
        let mut i = [0; 3];
        for (a, n) in self.counts.iter().enumerate() {
            i[a] = rem % n;
            rem /= n;
        }
        i
    }

    /// The id of lattice index `i`.
    fn id(&self, i: &[usize; 3]) -> u32 {
        let mut id = 0;
        for (a, n) in self.counts.iter().enumerate().rev() {
            id = id * n + i[a];
        }
        id as u32
    }

    /// Particles in all.
    fn len(&self) -> usize {
        self.counts.iter().product()
    }
}

/// The particles of the doubled box.
pub(super) struct Grown<V> {
    /// In id order (the lattice indices of the doubled box).
    pub particles: Vec<Particle<V>>,
    /// For each, the old particle whose scheme fields it takes (`None`: new ambient gas).
    pub carry: Vec<Option<usize>>,
    /// The energy of the ambient gas added (energy).
    pub added: f64,
}

/// Merges the blocks of `old` (the particles of stage `stage`, in any order, in `domain`) and
/// tiles the rest of the doubled box; `hfact` gives the first h.
pub(super) fn grow<V: Point>(
    lattice: &Lattice,
    stage: usize,
    old: &[Particle<V>],
    domain: &Domain<V>,
    hfact: f64,
) -> Result<Grown<V>> {
    let d = V::DIM;
    let n = lattice.len();
    if old.len() != n {
        return Err(Error::input(format!("the box cannot grow: {} particles, its lattice has {n}", old.len())));
    }
    let (lo, hi) = lattice.stage_box(stage + 1);
    let spacing: Vec<f64> = (0..d).map(|a| (hi[a] - lo[a]) / lattice.counts[a] as f64).collect();
    let site = |i: &[usize; 3]| {
        let c: Vec<f64> = (0..d).map(|a| lo[a] + (i[a] as f64 + 0.5) * spacing[a]).collect();
        V::from_slice(&c)
    };
    let cell: f64 = spacing.iter().product();
    let mass = lattice.density * cell;
    // every new site: ambient gas unless a block lands on it (overwritten below)
    let mut particles = Vec::with_capacity(n);
    let h = smoothing::target(hfact, mass, lattice.density, d);
    for id in 0..n as u32 {
        let i = lattice.index(id);
        particles.push(Particle::new(id, site(&i), V::ZERO, mass, h, lattice.u));
    }
    let mut carry = vec![None; n];
    // the blocks, each summed in the order of its members' ids (the same sums for any order of
    // `old`)
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_unstable_by_key(|&k| old[k].id);
    if order.iter().enumerate().any(|(k, &j)| old[j].id as usize != k) {
        return Err(Error::input("the box cannot grow: the particle ids are not its lattice indices".to_string()));
    }
    #[derive(Clone, Copy)]
    struct Sums<V> {
        mass: f64,
        moment: V,
        momentum: V,
        energy: f64,
        volume: f64,
        top: Option<(f64, usize)>,
    }
    let zero = Sums { mass: 0.0, moment: V::ZERO, momentum: V::ZERO, energy: 0.0, volume: 0.0, top: None };
    let mut sums = vec![zero; n];
    let new_index = |i: &[usize; 3]| {
        let mut j = [0; 3];
        for a in 0..d {
            j[a] = i[a] / 2 + lattice.counts[a] / 4;
        }
        j
    };
    for &k in &order {
        let p = &old[k];
        let j = new_index(&lattice.index(p.id));
        let to = lattice.id(&j) as usize;
        let s = &mut sums[to];
        // the member's place relative to the new site, by the old box's minimum image
        let rel = domain.delta(p.pos, site(&j));
        s.mass += p.mass;
        s.moment += rel * p.mass;
        s.momentum += p.vel * p.mass;
        s.energy += p.mass * (p.u + 0.5 * p.vel.norm2());
        s.volume += p.mass / p.rho;
        if s.top.is_none_or(|(pressure, _)| p.pressure > pressure) {
            s.top = Some((p.pressure, k));
        }
    }
    let mut added = 0.0;
    for (q, (s, c)) in particles.iter_mut().zip(sums.iter().zip(carry.iter_mut())) {
        let Some((_, top)) = s.top else {
            added += q.mass * q.u;
            continue;
        };
        let vel = s.momentum * (1.0 / s.mass);
        q.pos += s.moment * (1.0 / s.mass);
        q.vel = vel;
        q.mass = s.mass;
        q.u = (s.energy / s.mass - 0.5 * vel.norm2()).max(0.0);
        q.h = smoothing::target(hfact, s.mass, s.mass / s.volume, d);
        *c = Some(top);
    }
    Ok(Grown { particles, carry, added })
}

impl<V: Point> Simulation<V> {
    /// The time the current stage ends: the next doubling of a growing box, else t_end.
    pub(super) fn stop_time(&self) -> f64 {
        self.schedule.get(self.stage).copied().unwrap_or(self.scene.t_end)
    }

    /// The domain of stage `stage` of `scene` (its own domain if it does not grow).
    pub(super) fn stage_domain(scene: &Scene, stage: usize) -> Domain<V> {
        match Lattice::of(scene) {
            Some(l) if stage > 0 => {
                let (lo, hi) = l.stage_box(stage);
                Domain::Periodic(PeriodicBox::new(V::from_slice(&lo), V::from_slice(&hi)))
            }
            _ => scene.domain::<V>(),
        }
    }

    /// Doubles the box if the stage has ended (see the module documentation).
    pub(super) fn grow_if_due(&mut self) -> Result<()> {
        if self.stage >= self.schedule.len() || self.time < self.stop_time() {
            return Ok(());
        }
        let Some(lattice) = Lattice::of(&self.scene) else { return Ok(()) };
        let grown = grow(&lattice, self.stage, &self.particles, &self.domain, self.passes.hfact())?;
        self.stage += 1;
        self.added += grown.added;
        self.domain = Self::stage_domain(&self.scene, self.stage);
        let (mut particles, carry) = (grown.particles, grown.carry);
        let (perm, keys) = morton_sort(particles.iter().map(|p| p.pos));
        permute(&mut particles, &perm);
        let carry: Vec<Option<usize>> = perm.iter().map(|&k| carry[k]).collect();
        let groups = leaf_groups(&keys, V::DIM, morton_bits(V::DIM), GROUP_SIZE);
        self.groups = in_domain(&self.domain, &particles, groups);
        self.passes.regrow(self.domain, &mut particles, &carry, self.opts.neighbours, &self.groups);
        self.particles = particles;
        self.updates_since_sort = 0;
        self.refresh();
        self.check()?;
        if let Some((_, count)) = self.scene.physics.stepping.dt_max(self.stop_time() - self.time) {
            self.now = 0;
            self.start_clocks(Timeline::between(self.time, self.stop_time(), count))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::presets::preset;
    use crate::space::{DVec3, Vector};

    /// trinity-3d at 16^3 (the smallest periodic box of 4 kernel supports), its particles moved and kicked about as a blast would.
    fn stirred() -> (Lattice, Vec<Particle<DVec3>>, Domain<DVec3>) {
        let scene = preset("trinity-3d").expect("preset").with_particles(4096).expect("rescale");
        let lattice = Lattice::of(&scene).expect("grows");
        assert_eq!(lattice.counts, vec![16, 16, 16]);
        let domain = scene.domain::<DVec3>();
        let init = crate::scene::generate::generate(&scene).expect("generate");
        let mut parts: Vec<Particle<DVec3>> = (0..init.len())
            .map(|i| {
                let x = DVec3::from_slice(&init.pos[i]);
                let k = i as f64;
                // a shift of up to 0.4 spacings (6 m), and particle 0, at the box's lower corner,
                // moved 0.6 spacings down across all three periodic faces
                let shift = if i == 0 {
                    DVec3::from_slice(&[-3.6, -3.6, -3.6])
                } else {
                    DVec3::from_slice(&[(k * 0.37).sin(), (k * 0.91).cos(), (k * 1.3).sin()]) * 2.4
                };
                let mut p =
                    Particle::new(i as u32, domain.wrap(x + shift), x * (3.0 + k.sin()), init.mass[i], 1.0, 2e5 + k);
                p.rho = 1.2 + 0.1 * k.cos();
                p.pressure = p.rho * p.u * 0.4;
                p
            })
            .collect();
        // any order
        parts.reverse();
        (lattice, parts, domain)
    }

    #[test]
    fn a_doubling_conserves_mass_momentum_and_energy_and_keeps_equal_masses() {
        let (lattice, old, domain) = stirred();
        let g = grow(&lattice, 0, &old, &domain, 1.2).expect("grow");
        assert_eq!(g.particles.len(), old.len());
        let sum = |p: &[Particle<DVec3>], f: &dyn Fn(&Particle<DVec3>) -> f64| p.iter().map(f).sum::<f64>();
        let (m0, m1) = (sum(&old, &|p| p.mass), sum(&g.particles, &|p| p.mass));
        assert!((m1 / (2.0f64.powi(3) * m0) - 1.0).abs() < 1e-12, "the doubled box holds 8x the mass: {m0} -> {m1}");
        for k in 0..3 {
            let (a, b) = (sum(&old, &|p| p.mass * p.vel.get(k)), sum(&g.particles, &|p| p.mass * p.vel.get(k)));
            assert!((a - b).abs() <= 1e-12 * sum(&old, &|p| p.mass * p.vel.norm2().sqrt()), "momentum {k}: {a} -> {b}");
        }
        let energy = |p: &[Particle<DVec3>]| sum(p, &|q| q.mass * (q.u + 0.5 * q.vel.norm2()));
        let (e0, e1) = (energy(&old), energy(&g.particles));
        assert!(((e1 - g.added) / e0 - 1.0).abs() < 1e-12, "energy {e0} -> {e1} with {} added", g.added);
        let merged = g.carry.iter().filter(|c| c.is_some()).count();
        assert_eq!(merged, old.len() / 8, "one particle a block");
        let m_new = g.particles[0].mass;
        assert!(g.particles.iter().all(|p| (p.mass / m_new - 1.0).abs() < 1e-12), "masses stay equal");
        // the new ids are the doubled box's lattice indices, the merged blocks in its middle
        for (id, p) in g.particles.iter().enumerate() {
            assert_eq!(p.id as usize, id);
            let i = lattice.index(p.id);
            let inner = i.iter().all(|&x| (4..12).contains(&x));
            assert_eq!(inner, g.carry[id].is_some(), "id {id} at {i:?}");
        }
        // the carried fields are those of the block's member of highest pressure
        for (id, c) in g.carry.iter().enumerate() {
            let Some(k) = *c else { continue };
            let j = lattice.index(id as u32);
            let members: Vec<&Particle<DVec3>> = old
                .iter()
                .filter(|p| {
                    let i = lattice.index(p.id);
                    (0..3).all(|a| i[a] / 2 + 4 == j[a])
                })
                .collect();
            assert_eq!(members.len(), 8);
            let top = members.iter().map(|p| p.pressure).fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(old[k].pressure, top);
        }
    }

    #[test]
    fn a_block_lands_at_its_centre_of_mass_even_across_a_face() {
        let (lattice, old, domain) = stirred();
        let g = grow(&lattice, 0, &old, &domain, 1.2).expect("grow");
        let (lo, hi) = lattice.stage_box(1);
        for p in &g.particles {
            for a in 0..3 {
                assert!(p.pos.get(a) > lo[a] && p.pos.get(a) < hi[a], "{:?} outside the doubled box", p.pos);
            }
        }
        // a block at the old box's corner: members on both sides of the periodic faces
        let corner = g.carry.iter().position(|c| c.is_some()).expect("a block");
        let j = lattice.index(corner as u32);
        let members: Vec<&Particle<DVec3>> =
            old.iter().filter(|p| (0..3).all(|a| lattice.index(p.id)[a] / 2 + 4 == j[a])).collect();
        for a in 0..3 {
            let (lo, hi) =
                members.iter().map(|p| p.pos.get(a)).fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(x), h.max(x)));
            assert!(hi - lo > 48.0, "axis {a}: the corner block's members lie on both sides of the face");
        }
        let anchor = members[0].pos;
        let mut centre = DVec3::ZERO;
        for p in &members {
            centre += (anchor + domain.delta(p.pos, anchor)) * (p.mass / g.particles[corner].mass);
        }
        let miss = domain.delta(g.particles[corner].pos, centre).norm2().sqrt();
        assert!(miss < 1e-9, "the block's particle is {miss} m from its centre of mass");
    }

    #[test]
    fn wrong_particles_are_refused() {
        let (lattice, mut old, domain) = stirred();
        old.pop();
        assert!(grow(&lattice, 0, &old, &domain, 1.2).is_err());
    }
}
