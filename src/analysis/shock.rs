//! The shock radius of a blast, measured on the particles: the radius of the density peak
//! (radial bins about one particle spacing wide, refined by a parabola through the highest bin
//! and its neighbours). This is the measurement `verify` uses for the Sedov cases (DESIGN 6), so
//! the live `stats/shock_radius` and the verified front error agree.

use crate::frame::Frame;

/// Radius of the particle density peak about the origin (length; the presets put the blast at
/// the origin); `None` for fewer than three particles or a cloud with no extent.
pub fn shock_radius(frame: &Frame) -> Option<f64> {
    crate::verify::metrics::particle_density_peak(frame)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Column, DENSITY};

    /// A 2D lattice whose density is a Gaussian shell of radius `r_s`.
    fn shell(r_s: f64) -> Frame {
        let n = 120;
        let mut positions = Vec::new();
        let mut rho = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (-1.0 + 2.0 * (i as f64 + 0.5) / n as f64, -1.0 + 2.0 * (j as f64 + 0.5) / n as f64);
                let r = (x * x + y * y).sqrt();
                positions.push([x, y, 0.0]);
                rho.push(1.0 + 3.0 * (-((r - r_s) / 0.05).powi(2)).exp());
            }
        }
        Frame { dim: 2, columns: vec![Column { field: DENSITY, values: rho }], positions, ..Default::default() }
    }

    #[test]
    fn finds_the_density_shell() {
        for r_s in [0.3, 0.55] {
            let r = shock_radius(&shell(r_s)).expect("a peak");
            assert!((r - r_s).abs() < 0.01, "shell at {r_s}, found {r}");
        }
        assert_eq!(shock_radius(&Frame::default()), None);
    }
}
