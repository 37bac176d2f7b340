//! The dimension abstraction: one vector type per dimension (1D: [`V1`], 2D: `glam::DVec2`,
//! 3D: `glam::DVec3`), all f64. The solver is generic over [`Vector`] and monomorphised per
//! dimension, so the pair loops never branch on the dimension.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

pub use glam::{DVec2, DVec3};

/// A position or velocity in 1, 2 or 3 dimensions.
pub trait Vector:
    Copy
    + Send
    + Sync
    + Default
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + SubAssign
    + Neg<Output = Self>
    + serde::Serialize
    + serde::de::DeserializeOwned
    + 'static
{
    /// Number of spatial dimensions.
    const DIM: usize;
    /// The zero vector.
    const ZERO: Self;
    /// Dot product.
    fn dot(self, other: Self) -> f64;
    /// Squared length.
    #[inline]
    fn norm2(self) -> f64 {
        self.dot(self)
    }
    /// Component `k` (k < DIM).
    fn get(self, k: usize) -> f64;
    /// Builds a vector from the first DIM entries of `c` (missing entries are zero).
    fn from_slice(c: &[f64]) -> Self;
    /// The vector padded with zeros to three components.
    fn to3(self) -> [f64; 3];
    /// The angular momentum r x v as a 3-vector (zero in 1D; only z in 2D).
    fn cross3(r: Self, v: Self) -> [f64; 3];
    /// The vector of `f(self_k, a_k, b_k)` in each component k (e.g. a periodic wrap, with the
    /// box's bounds in `a` and `b`).
    fn zip_map3(self, a: Self, b: Self, f: impl Fn(f64, f64, f64) -> f64) -> Self;
    /// Whether every component is finite.
    #[inline]
    fn is_finite_vec(self) -> bool {
        (0..Self::DIM).all(|k| self.get(k).is_finite())
    }
}

/// A one-dimensional vector.
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd, serde::Serialize, serde::Deserialize)]
pub struct V1(pub f64);

impl Add for V1 {
    type Output = V1;
    #[inline]
    fn add(self, o: V1) -> V1 {
        V1(self.0 + o.0)
    }
}
impl Sub for V1 {
    type Output = V1;
    #[inline]
    fn sub(self, o: V1) -> V1 {
        V1(self.0 - o.0)
    }
}
impl Mul<f64> for V1 {
    type Output = V1;
    #[inline]
    fn mul(self, s: f64) -> V1 {
        V1(self.0 * s)
    }
}
impl Neg for V1 {
    type Output = V1;
    #[inline]
    fn neg(self) -> V1 {
        V1(-self.0)
    }
}
impl AddAssign for V1 {
    #[inline]
    fn add_assign(&mut self, o: V1) {
        self.0 += o.0;
    }
}
impl SubAssign for V1 {
    #[inline]
    fn sub_assign(&mut self, o: V1) {
        self.0 -= o.0;
    }
}

impl Vector for V1 {
    const DIM: usize = 1;
    const ZERO: Self = V1(0.0);
    #[inline]
    fn dot(self, o: Self) -> f64 {
        self.0 * o.0
    }
    #[inline]
    fn get(self, _k: usize) -> f64 {
        self.0
    }
    fn from_slice(c: &[f64]) -> Self {
        V1(c.first().copied().unwrap_or(0.0))
    }
    #[inline]
    fn to3(self) -> [f64; 3] {
        [self.0, 0.0, 0.0]
    }
    #[inline]
    fn cross3(_r: Self, _v: Self) -> [f64; 3] {
        [0.0; 3]
    }
    #[inline]
    fn zip_map3(self, a: Self, b: Self, f: impl Fn(f64, f64, f64) -> f64) -> Self {
        V1(f(self.0, a.0, b.0))
    }
}

impl Vector for DVec2 {
    const DIM: usize = 2;
    const ZERO: Self = DVec2::ZERO;
    #[inline]
    fn dot(self, o: Self) -> f64 {
        DVec2::dot(self, o)
    }
    #[inline]
    fn get(self, k: usize) -> f64 {
        if k == 0 { self.x } else { self.y }
    }
    fn from_slice(c: &[f64]) -> Self {
        let g = |k: usize| c.get(k).copied().unwrap_or(0.0);
        DVec2::new(g(0), g(1))
    }
    #[inline]
    fn to3(self) -> [f64; 3] {
        [self.x, self.y, 0.0]
    }
    #[inline]
    fn cross3(r: Self, v: Self) -> [f64; 3] {
        [0.0, 0.0, r.x * v.y - r.y * v.x]
    }
    #[inline]
    fn zip_map3(self, a: Self, b: Self, f: impl Fn(f64, f64, f64) -> f64) -> Self {
        DVec2::new(f(self.x, a.x, b.x), f(self.y, a.y, b.y))
    }
}

impl Vector for DVec3 {
    const DIM: usize = 3;
    const ZERO: Self = DVec3::ZERO;
    #[inline]
    fn dot(self, o: Self) -> f64 {
        DVec3::dot(self, o)
    }
    #[inline]
    fn get(self, k: usize) -> f64 {
        match k {
            0 => self.x,
            1 => self.y,
            _ => self.z,
        }
    }
    fn from_slice(c: &[f64]) -> Self {
        let g = |k: usize| c.get(k).copied().unwrap_or(0.0);
        DVec3::new(g(0), g(1), g(2))
    }
    #[inline]
    fn to3(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
    #[inline]
    fn cross3(r: Self, v: Self) -> [f64; 3] {
        r.cross(v).to_array()
    }
    #[inline]
    fn zip_map3(self, a: Self, b: Self, f: impl Fn(f64, f64, f64) -> f64) -> Self {
        DVec3::new(f(self.x, a.x, b.x), f(self.y, a.y, b.y), f(self.z, a.z, b.z))
    }
}

/// An axis-aligned bounding box of points of `V`, grown a point at a time (empty until the
/// first): the groups' search spheres are built from it.
#[derive(Clone, Copy, Debug)]
pub struct Bounds<V> {
    lo: [f64; 3],
    hi: [f64; 3],
    _dim: std::marker::PhantomData<V>,
}

impl<V: Vector> Default for Bounds<V> {
    fn default() -> Self {
        Bounds { lo: [f64::INFINITY; 3], hi: [f64::NEG_INFINITY; 3], _dim: std::marker::PhantomData }
    }
}

impl<V: Vector> Bounds<V> {
    /// The box of `points`.
    pub fn of(points: &[V]) -> Self {
        let mut b = Self::default();
        for &p in points {
            b.add(p);
        }
        b
    }

    /// Grows the box to hold `p`.
    #[inline]
    pub fn add(&mut self, p: V) {
        for k in 0..V::DIM {
            self.lo[k] = self.lo[k].min(p.get(k));
            self.hi[k] = self.hi[k].max(p.get(k));
        }
    }

    /// The box holding both.
    pub fn union(&self, other: &Self) -> Self {
        let mut b = *self;
        for k in 0..V::DIM {
            b.lo[k] = self.lo[k].min(other.lo[k]);
            b.hi[k] = self.hi[k].max(other.hi[k]);
        }
        b
    }

    /// The squared distance from `p` to the box (length^2; 0 inside, infinite for an empty box):
    /// never more than the squared distance from `p` to any point in the box, in floating point
    /// as in exact arithmetic (each term is monotone in the coordinate). Plain comparisons, not
    /// `f64::max`: one max instruction each instead of five for `max`'s NaN rule (the tree tests
    /// a node's box with it on every visit); a NaN coordinate gives 0 (the box is visited).
    #[inline]
    pub fn distance2(&self, p: &V) -> f64 {
        let mut d2 = 0.0;
        for k in 0..V::DIM {
            let x = p.get(k);
            let (below, above) = (self.lo[k] - x, x - self.hi[k]);
            let d = if below > above { below } else { above };
            let d = if d > 0.0 { d } else { 0.0 };
            d2 += d * d;
        }
        d2
    }

    /// The lowest and highest corner (each coordinate's minimum and maximum; infinite for an
    /// empty box, unused coordinates of fewer than 3 dimensions too).
    pub fn corners(&self) -> ([f64; 3], [f64; 3]) {
        (self.lo, self.hi)
    }

    /// The squared half-diagonal (length^2).
    pub fn half_diagonal2(&self) -> f64 {
        (0..V::DIM).map(|k| (0.5 * (self.hi[k] - self.lo[k])).powi(2)).fold(0.0, |a, x| a + x)
    }

    /// A sphere (centre, radius) around the box: its centre and a hair more than its
    /// half-diagonal, since the centre is rounded. Meaningless for an empty box.
    pub fn sphere(&self) -> (V, f64) {
        let mut c = [0.0; 3];
        for k in 0..V::DIM {
            c[k] = 0.5 * (self.lo[k] + self.hi[k]);
        }
        (V::from_slice(&c), self.half_diagonal2().sqrt() * (1.0 + 1e-12))
    }
}

/// Volume of the unit ball in d dimensions (1D: 2, 2D: pi, 3D: 4 pi / 3).
pub fn unit_ball_volume(dim: usize) -> f64 {
    match dim {
        1 => 2.0,
        2 => std::f64::consts::PI,
        _ => 4.0 / 3.0 * std::f64::consts::PI,
    }
}

/// Surface of the unit sphere in d dimensions (1D: 2, 2D: 2 pi, 3D: 4 pi).
pub fn unit_sphere_surface(dim: usize) -> f64 {
    unit_ball_volume(dim) * dim as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_to_a_box_is_that_to_its_nearest_point() {
        let b = Bounds::of(&[DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 2.0, 3.0)]);
        assert_eq!(b.distance2(&DVec3::new(0.5, 1.0, 1.5)), 0.0, "inside");
        assert_eq!(b.distance2(&DVec3::new(1.0, 2.0, 3.0)), 0.0, "on a corner");
        assert_eq!(b.distance2(&DVec3::new(-2.0, 1.0, 1.0)), 4.0, "beside a face");
        assert_eq!(b.distance2(&DVec3::new(4.0, 6.0, 3.5)), 9.0 + 16.0 + 0.25, "beyond a corner");
        assert_eq!(Bounds::<DVec2>::default().distance2(&DVec2::new(0.0, 0.0)), f64::INFINITY, "empty");
        // never more than the distance to a point in the box
        let p = DVec3::new(-0.3, 2.7, 0.1);
        for q in [DVec3::new(0.0, 2.0, 0.1), DVec3::new(0.2, 1.9, 2.0), DVec3::new(1.0, 0.0, 3.0)] {
            assert!(b.distance2(&p) <= (p - q).norm2());
        }
    }
}
