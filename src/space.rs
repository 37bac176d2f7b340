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
