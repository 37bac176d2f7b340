//! Quantities computed from a [`Frame`] for looking at a run: the cloud's bounding box, the blast's
//! shock radius ([`shock`]) and the blast energy fitted to it ([`blast_fit`]), the particles near
//! a plane ([`slice`](mod@slice)) and the SPH-interpolated density on a pixel grid ([`map`]).
//!
//! Pure functions of a frame, without any dependency on the viewer: the recorder draws what they
//! return, and the tests check them against fields whose answer is known.

pub mod blast_fit;
pub mod map;
pub mod shock;
pub mod slice;

use crate::frame::Frame;

/// An axis-aligned box (simulation length units); components past the dimension are 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: [f64; 3],
    /// Largest corner.
    pub max: [f64; 3],
}

impl Aabb {
    /// The box of the finite particle positions of `frame`; `None` when there is none.
    pub fn of(frame: &Frame) -> Option<Aabb> {
        let mut b = Aabb { min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] };
        let mut any = false;
        for p in &frame.positions {
            if p.iter().all(|x| x.is_finite()) {
                any = true;
                for k in 0..3 {
                    b.min[k] = b.min[k].min(p[k]);
                    b.max[k] = b.max[k].max(p[k]);
                }
            }
        }
        any.then_some(b)
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Aabb) -> Aabb {
        let mut b = *self;
        for k in 0..3 {
            b.min[k] = b.min[k].min(other.min[k]);
            b.max[k] = b.max[k].max(other.max[k]);
        }
        b
    }

    /// Side length along axis `k` (length).
    pub fn size(&self, k: usize) -> f64 {
        self.max[k] - self.min[k]
    }

    /// The largest side (length).
    pub fn largest_side(&self) -> f64 {
        (0..3).map(|k| self.size(k)).fold(0.0, f64::max)
    }

    /// The centre.
    pub fn center(&self) -> [f64; 3] {
        [0.5 * (self.min[0] + self.max[0]), 0.5 * (self.min[1] + self.max[1]), 0.5 * (self.min[2] + self.max[2])]
    }
}

/// Mass-weighted second moments `<(x_k - x_com,k)^2>` of `frame` per axis, about its centre of
/// mass (length^2; zero past the dimension).
pub fn second_moments(frame: &Frame) -> [f64; 3] {
    let (pos, mass) = (&frame.positions, &frame.masses);
    let total: f64 = mass.iter().sum();
    if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return [0.0; 3];
    }
    let mut c = [0.0; 3];
    for (p, m) in pos.iter().zip(mass) {
        for k in 0..3 {
            c[k] += m * p[k] / total;
        }
    }
    let mut out = [0.0; 3];
    for (p, m) in pos.iter().zip(mass) {
        for k in 0..3 {
            out[k] += m * (p[k] - c[k]).powi(2) / total;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_moments_about_the_centre_of_mass() {
        let frame = Frame {
            dim: 2,
            positions: vec![[1.0, 5.0, 0.0], [3.0, 5.0, 0.0], [2.0, 7.0, 0.0]],
            masses: vec![1.0, 1.0, 2.0],
            ..Default::default()
        };
        // centre (2, 6): x offsets -1, 1, 0; y offsets -1, -1, 1
        assert_eq!(second_moments(&frame), [0.5, 1.0, 0.0]);
        assert_eq!(second_moments(&Frame::default()), [0.0; 3]);
    }

    #[test]
    fn box_of_a_frame_skips_non_finite_positions() {
        let frame = Frame {
            dim: 2,
            positions: vec![[1.0, -2.0, 0.0], [f64::NAN, 5.0, 0.0], [-3.0, 4.0, 0.0]],
            ..Default::default()
        };
        let b = Aabb::of(&frame).expect("a box");
        assert_eq!(b.min, [-3.0, -2.0, 0.0]);
        assert_eq!(b.max, [1.0, 4.0, 0.0]);
        assert_eq!(b.largest_side(), 6.0);
        assert_eq!(b.center(), [-1.0, 1.0, 0.0]);
        assert!(Aabb::of(&Frame::default()).is_none());
        let u = b.union(&Aabb { min: [0.0, -5.0, -1.0], max: [2.0, 0.0, 1.0] });
        assert_eq!((u.min, u.max), ([-3.0, -5.0, -1.0], [2.0, 4.0, 1.0]));
    }
}
