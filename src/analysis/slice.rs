//! A cross-section of a 3D cloud: the particles whose kernel support reaches the plane z = 0,
//! that is |z_i| < SUPPORT h_i (SUPPORT = 2 for every kernel here), as splash draws a slice.

use crate::frame::Frame;

/// Support radius of every kernel of the project, in units of h (Phantom's convention).
pub const SUPPORT_PER_H: f64 = 2.0;

/// Indices of the particles of `frame` within their support of the plane z = `z0` (length), in
/// particle order. Particles with a non-finite position or h are left out.
pub fn near_plane(frame: &Frame, z0: f64) -> Vec<usize> {
    let h = frame.h();
    (0..frame.len().min(h.len()))
        .filter(|&i| {
            let dz = (frame.positions[i][2] - z0).abs();
            dz.is_finite() && h[i].is_finite() && dz < SUPPORT_PER_H * h[i]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Column, H};

    #[test]
    fn keeps_the_particles_whose_support_reaches_the_plane() {
        let frame = Frame {
            dim: 3,
            positions: vec![[0.0, 0.0, 0.05], [1.0, 0.0, -0.19], [0.0, 1.0, 0.21], [0.0, 0.0, f64::NAN]],
            columns: vec![Column { field: H, values: vec![0.1, 0.1, 0.1, 0.1] }],
            ..Default::default()
        };
        assert_eq!(near_plane(&frame, 0.0), vec![0, 1]);
        assert_eq!(near_plane(&frame, 0.2), vec![0, 2]);
    }
}
