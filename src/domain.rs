//! The space the particles live in: free space (vacuum all round, the default) or a periodic
//! box, where a particle leaving through one face comes back through the opposite one.
//!
//! The loops and the searches see the domain through four operations: [`Domain::delta`], the
//! separation r_i - r_j of two particles (in a periodic box its minimum image, the nearest of
//! the periodic copies); [`Domain::near`], the copy of a position nearest an anchor (a group's
//! centre: the loops gather every candidate of a group as its copy nearest the centre, once a
//! group, so that their pair tests stay plain subtractions with no branch on the domain);
//! [`Domain::wrap`], which brings a drifted position back into the box; and
//! [`Domain::images`], the copies of a query sphere that reach into the box across its faces
//! (the searches ask each of them). In free space the four are `a - b`, `x`, `x` and the
//! sphere itself, so free-space results are bitwise those of a solver that knows nothing of
//! boxes.
//!
//! The copy nearest a group's centre is the right one for every pair within a kernel support
//! only while the group's radius plus the support is below half the box in every axis: the
//! scene validation checks the initial lattice against [`PERIODIC_MIN_SUPPORTS`], and the loops
//! record the widest reach they met, which the solver checks after every evaluation.

use crate::space::{Bounds, Vector};

/// A periodic box must be at least this many kernel supports wide in every axis (the scene's
/// initial supports, and every support as the run goes on): a group's search (its radius, about
/// half a support, plus the support with the smoothing-length margin) then stays below half the
/// box, where the nearest copy of a neighbour is the only one inside a support.
pub const PERIODIC_MIN_SUPPORTS: f64 = 4.0;

/// Free space or a periodic box.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Domain<V> {
    /// Vacuum all round: no wrap, no images.
    #[default]
    Free,
    /// A periodic box.
    Periodic(PeriodicBox<V>),
}

/// An axis-aligned periodic box [lo, hi) in every axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicBox<V> {
    lo: V,
    hi: V,
    /// hi - lo (length).
    len: V,
    /// Half of `len` (length).
    half: V,
}

impl<V: Vector> PeriodicBox<V> {
    /// The box [lo, hi); the caller has checked hi > lo, both finite (the scene validation).
    pub fn new(lo: V, hi: V) -> Self {
        let len = hi - lo;
        PeriodicBox { lo, hi, len, half: len * 0.5 }
    }
    /// The lower corner.
    pub fn lo(&self) -> V {
        self.lo
    }
    /// The upper corner.
    pub fn hi(&self) -> V {
        self.hi
    }
    /// The shortest edge (length).
    pub fn shortest(&self) -> f64 {
        (0..V::DIM).map(|k| self.len.get(k)).fold(f64::INFINITY, f64::min)
    }
    /// The minimum image of a separation `d` whose components lie within one box length
    /// (the separation of two positions in the box): each component folded into [-L/2, L/2].
    #[inline(always)]
    pub fn min_image(&self, d: V) -> V {
        d.zip_map3(self.len, self.half, |d, l, h| {
            if d > h {
                d - l
            } else if d < -h {
                d + l
            } else {
                d
            }
        })
    }
    /// `x` brought into [lo, hi) by whole box lengths.
    #[inline]
    pub fn wrap(&self, x: V) -> V {
        x.zip_map3(self.lo, self.hi, wrap1)
    }
}

/// `x` brought into [lo, hi) by whole multiples of hi - lo (NaN stays NaN: the solver's checks
/// report it).
#[inline]
fn wrap1(x: f64, lo: f64, hi: f64) -> f64 {
    if x >= lo && x < hi {
        return x;
    }
    let l = hi - lo;
    // one box length covers every drift the timestep allows; rem_euclid the rest
    let y = if x >= hi && x - l < hi {
        x - l
    } else if x < lo && x + l >= lo {
        x + l
    } else {
        lo + (x - lo).rem_euclid(l)
    };
    // rounding can land on hi itself (x a hair below lo)
    if y >= hi { lo } else { y }
}

/// The bounding box of a group's points taken as their copies nearest the first point added
/// (free space: their plain box), so that a group straddling a face of a periodic box is one
/// compact box and not one spanning the whole box. Grown a point at a time.
#[derive(Clone, Copy, Debug)]
pub struct NearBounds<'a, V> {
    domain: &'a Domain<V>,
    anchor: Option<V>,
    bounds: Bounds<V>,
}

impl<V: Vector> NearBounds<'_, V> {
    /// Adds `p` (as its copy nearest the first point added).
    #[inline]
    pub fn add(&mut self, p: V) {
        let a = *self.anchor.get_or_insert(p);
        self.bounds.add(self.domain.near(p, a));
    }

    /// The box, or `None` when no point was added.
    pub fn get(&self) -> Option<Bounds<V>> {
        self.anchor.map(|_| self.bounds)
    }
}

impl<V: Vector> Domain<V> {
    /// Whether the domain is a periodic box.
    #[inline]
    pub fn is_periodic(&self) -> bool {
        matches!(self, Domain::Periodic(_))
    }

    /// An empty [`NearBounds`] in this domain.
    pub fn bounds(&self) -> NearBounds<'_, V> {
        NearBounds { domain: self, anchor: None, bounds: Bounds::default() }
    }

    /// The [`NearBounds`] of `points`.
    pub fn bounds_of(&self, points: impl IntoIterator<Item = V>) -> NearBounds<'_, V> {
        let mut b = self.bounds();
        for p in points {
            b.add(p);
        }
        b
    }

    /// The separation `a - b` of two positions in the domain: in a periodic box, its minimum
    /// image (both positions in the box).
    #[inline(always)]
    pub fn delta(&self, a: V, b: V) -> V {
        match self {
            Domain::Free => a - b,
            Domain::Periodic(p) => p.min_image(a - b),
        }
    }

    /// `x` brought into the domain (a periodic box's [lo, hi); free space: `x` itself).
    #[inline(always)]
    pub fn wrap(&self, x: V) -> V {
        match self {
            Domain::Free => x,
            Domain::Periodic(p) => p.wrap(x),
        }
    }

    /// The periodic copy of `x` nearest `anchor` (free space: `x` itself), so that a group of
    /// particles straddling a face has a compact bounding sphere.
    #[inline]
    pub fn near(&self, x: V, anchor: V) -> V {
        match self {
            Domain::Free => x,
            Domain::Periodic(p) => anchor + p.min_image(x - anchor),
        }
    }

    /// Calls `visit` with every centre a search about `center` of radius `r` must query so that
    /// it finds each position of the domain whose minimum-image distance from `center` is at
    /// most `r`: free space, `center` itself; a periodic box, the centre wrapped into the box and
    /// its copies shifted by a box length across each face the sphere reaches (up to 3^d of
    /// them when r exceeds half the box). A position can be found from more than one copy.
    pub fn images(&self, center: V, r: f64, mut visit: impl FnMut(V)) {
        let Domain::Periodic(p) = self else {
            visit(center);
            return;
        };
        let c = p.wrap(center);
        let mut shifts = [[0.0f64; 3]; 3];
        let mut counts = [1usize; 3];
        for k in 0..V::DIM {
            let (x, lo, hi, l) = (c.get(k), p.lo.get(k), p.hi.get(k), p.len.get(k));
            // positions near hi are within r of the copy of the centre one length up
            if x - r <= lo {
                shifts[k][counts[k]] = l;
                counts[k] += 1;
            }
            if x + r >= hi {
                shifts[k][counts[k]] = -l;
                counts[k] += 1;
            }
        }
        for a in 0..counts[0] {
            for b in 0..counts[1] {
                for z in 0..counts[2] {
                    let s = [shifts[0][a], shifts[1][b], shifts[2][z]];
                    if s == [0.0; 3] {
                        visit(c);
                    } else {
                        visit(c + V::from_slice(&s[..V::DIM]));
                    }
                }
            }
        }
    }

    /// Half the shortest edge of a periodic box (length): a search about a centre reaching
    /// beyond it would meet two copies of one particle. Infinite in free space.
    pub fn half_shortest(&self) -> f64 {
        0.5 * self.shortest()
    }

    /// The shortest edge of a periodic box (length); infinite in free space.
    pub fn shortest(&self) -> f64 {
        match self {
            Domain::Free => f64::INFINITY,
            Domain::Periodic(p) => p.shortest(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{DVec2, DVec3, V1};

    fn unit_box() -> Domain<DVec2> {
        Domain::Periodic(PeriodicBox::new(DVec2::splat(-0.5), DVec2::splat(0.5)))
    }

    #[test]
    fn free_space_is_plain_subtraction() {
        let d = Domain::<DVec3>::Free;
        let (a, b) = (DVec3::new(0.1, 0.7, -3.0), DVec3::new(0.3, -0.2, 1e9));
        assert_eq!(d.delta(a, b), a - b);
        assert_eq!(d.wrap(a), a);
        let mut seen = Vec::new();
        d.images(a, 10.0, |c| seen.push(c));
        assert_eq!(seen, vec![a]);
    }

    #[test]
    fn bounds_of_a_group_straddling_a_face_are_compact() {
        let pts = [DVec2::new(0.45, 0.0), DVec2::new(-0.45, 0.1), DVec2::new(0.4, -0.1)];
        assert!(unit_box().bounds().get().is_none(), "no point, no box");
        let (c, r) = unit_box().bounds_of(pts).get().expect("three points").sphere();
        // the copies nearest the first: x in [0.4, 0.55], y in [-0.1, 0.1]
        assert!((c - DVec2::new(0.475, 0.0)).length() < 1e-12, "{c}");
        assert!((r - (0.075f64.powi(2) + 0.01).sqrt()).abs() < 1e-9, "{r}");
        // free space: the plain box, spanning 0.9 in x
        let (c, r) = Domain::<DVec2>::Free.bounds_of(pts).get().expect("three points").sphere();
        assert!((c - DVec2::new(0.0, 0.0)).length() < 1e-12 && r > 0.45, "{c} {r}");
    }

    #[test]
    fn minimum_image_and_wrap() {
        let d = unit_box();
        let dx = d.delta(DVec2::new(0.45, 0.0), DVec2::new(-0.45, 0.1));
        assert!((dx - DVec2::new(-0.1, -0.1)).norm2().sqrt() < 1e-15, "{dx:?}");
        assert_eq!(d.wrap(DVec2::new(0.5, -0.5)), DVec2::new(-0.5, -0.5));
        assert!((d.wrap(DVec2::new(0.6, -0.7)) - DVec2::new(-0.4, 0.3)).norm2() < 1e-30);
        assert!((d.wrap(DVec2::new(3.2, 0.0)) - DVec2::new(0.2, 0.0)).norm2() < 1e-28);
        // a hair below lo lands in the box, never on hi
        let x = d.wrap(DVec2::new(-0.5 - 1e-18, 0.0)).x;
        assert!((-0.5..0.5).contains(&x), "{x}");
        let one = Domain::Periodic(PeriodicBox::new(V1(0.0), V1(2.0)));
        assert_eq!(one.delta(V1(1.9), V1(0.1)).0, 1.9 - 0.1 - 2.0);
        assert!(one.wrap(V1(f64::NAN)).0.is_nan());
    }

    #[test]
    fn images_reach_across_each_face_the_sphere_touches() {
        let d = unit_box();
        let mut seen = Vec::new();
        d.images(DVec2::new(0.0, 0.0), 0.1, |c| seen.push(c));
        assert_eq!(seen.len(), 1);
        seen.clear();
        d.images(DVec2::new(0.45, 0.0), 0.1, |c| seen.push(c));
        assert_eq!(seen, vec![DVec2::new(0.45, 0.0), DVec2::new(-0.55, 0.0)]);
        seen.clear();
        // a corner: 4 copies; a sphere wider than the box: 3 a side
        d.images(DVec2::new(-0.45, 0.45), 0.1, |c| seen.push(c));
        assert_eq!(seen.len(), 4);
        seen.clear();
        d.images(DVec2::new(0.0, 0.0), 0.6, |c| seen.push(c));
        assert_eq!(seen.len(), 9);
        // every position within r (minimum image) of the centre is within r of some copy
        for &(cx, cy) in &[(0.49, -0.49), (0.2, 0.3), (-0.3, 0.45)] {
            let c = DVec2::new(cx, cy);
            let mut copies = Vec::new();
            d.images(c, 0.15, |q| copies.push(q));
            for i in 0..40 {
                for j in 0..40 {
                    let x = DVec2::new(-0.5 + i as f64 / 40.0, -0.5 + j as f64 / 40.0);
                    if d.delta(x, c).norm2() <= 0.15 * 0.15 {
                        assert!(copies.iter().any(|q| (x - *q).norm2() <= 0.15 * 0.15 * (1.0 + 1e-12)));
                    }
                }
            }
        }
    }
}
