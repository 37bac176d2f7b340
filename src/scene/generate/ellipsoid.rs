//! Initial conditions for Dyson's ellipsoidal polytrope (`exact::dyson`): a `polytrope` profile
//! on an `ellipsoid` shape, `rho = rho_c (1 - s)^n` with `s = sum_k (x_k - c_k)^2 / a_k^2`.
//!
//! The Dyson density is the affine image `x_k = c_k + a_k y_k` of the unit-ball polytrope
//! `rho_c (1 - |y|^2)^n`, and the ball's recipe carries over through that map: in the unit-ball
//! coordinates `y` the uniform layout is stretched along rays from the centre so that the mass
//! enclosed within `|y|` follows the profile, `F(|y_new|) = (|y| / y_eff)^d`, with
//! `F(x) = int_0^x (1 - r^2)^n r^(d-1) dr / int_0^1 (...)` (the table of the parent module). Rays
//! through the centre are the same in both coordinates, so each particle moves along its own ray
//! by the factor `|y_new| / |y|`.
//!
//! Lattice spacing. The layout that is stretched is the one the region asks for, laid in the
//! physical ellipsoid: for a lattice, a square/cubic lattice of the given `spacing` in physical
//! units, symmetric about the centre, exactly as an ellipsoid without a profile (so
//! `Scene::estimated_particles`, volume / spacing^d, and `--particles` keep their meaning). In
//! unit-ball coordinates it is the rectangular lattice of spacings `spacing / a_k`. The
//! alternative, a cubic lattice in `y` mapped per axis, would leave the physical lattice
//! anisotropic by the axis ratio (2:1 for `gas-ellipse-2d`) even in the core, where the stretch
//! is nearly uniform; this way the core stays an isotropic lattice. With equal semi-axes the
//! result is the ball's, bit for bit at radius 1 (tested).
//!
//! Equal masses `M / N`, `M = rho_c prod_k a_k S_d int_0^1 (1 - r^2)^n r^(d-1) dr`: the particles
//! then represent the profile itself, the SPH resolution follows the mass exactly as in the
//! ball, and the exact solution applies from t = 0.
//!
//! Per-axis moments. The verify cases measure each semi-axis by `a_k^2 = (d + 2n + 2) <x_k^2>`,
//! and the outer layers, where the profile is steep in the enclosed mass, weigh most in
//! `<x_k^2>`. There a lattice cut by the ellipsoid samples the edge differently along each axis
//! (in unit-ball coordinates its spacing is `spacing / a_k`, twice as coarse along the short
//! axis of `gas-ellipse-2d`), so the stretched lattice has per-axis moments off by up to 1e-3
//! (gas-ellipse-2d at its preset spacing 0.0177: semi-axes +0.55e-3 and -1.03e-3; at 0.025:
//! -2.8e-3 and +1.9e-3), of the order of the accuracy asked of the whole run. Each axis is
//! therefore scaled about the centre by `sqrt(exact <x_k^2> / sampled <x_k^2>)` (a change of
//! that order in the positions, the density guess taken at the scaled position), which makes
//! the moments exact at t = 0 to rounding. With equal semi-axes the lattice's symmetry makes the
//! moments equal and the layout is left as the ball's. Random and glass layouts are left as they
//! are: their moments scatter by about 1/sqrt(N) (a few per cent), and scaling them would move
//! the outermost particles past the surface.

use super::EnclosedMass;
use crate::space::{unit_ball_volume, unit_sphere_surface};

/// Density given to the outermost particles for their first h guess, as a fraction of `rho_c`
/// (the profile vanishes on the surface; the ball uses the same floor).
const EDGE_DENSITY_FLOOR: f64 = 1e-3;

/// Maps a uniform layout in the ellipsoid (`center`, `semi_axes`; `cell_volume` per particle)
/// onto `rho = rho_c (1 - s)^n` by matching enclosed mass fractions in the ellipsoidal radius;
/// all particles get the same mass M / N; with `exact_moments` (the lattice layout) each axis is
/// then scaled to the exact second moment (module docs). Returns (position, mass, density).
pub(super) fn stretch_polytrope_ellipsoid(
    exact_moments: bool,
    dim: usize,
    pts: &[[f64; 3]],
    center: &[f64],
    semi_axes: &[f64],
    n: f64,
    rho_c: f64,
    cell_volume: f64,
) -> Vec<([f64; 3], f64, f64)> {
    let table = EnclosedMass::polytrope(dim, n);
    let axes_product: f64 = semi_axes[..dim].iter().product();
    let total_mass = rho_c * axes_product * unit_sphere_surface(dim) * table.integral;
    let m = total_mass / pts.len() as f64;
    // ellipsoidal radius of the ellipsoid the layout actually fills, so fractions run over (0, 1)
    let s_eff = (pts.len() as f64 * cell_volume / (unit_ball_volume(dim) * axes_product)).powf(1.0 / dim as f64);
    // offsets from the centre, stretched along their rays, with their new ellipsoidal radius
    let stretched: Vec<([f64; 3], f64)> = pts
        .iter()
        .map(|x| {
            let mut d = [0.0; 3];
            let mut s2 = 0.0;
            for a in 0..dim {
                d[a] = x[a] - center[a];
                let y = d[a] / semi_axes[a];
                s2 += y * y;
            }
            let s = s2.sqrt();
            let frac = (s / s_eff).powi(dim as i32).min(1.0);
            let s_new = table.inverse(frac);
            let scale = if s > 0.0 { s_new / s } else { 0.0 };
            for c in d.iter_mut().take(dim) {
                *c *= scale;
            }
            (d, s_new)
        })
        .collect();
    let offsets: Vec<[f64; 3]> = stretched.iter().map(|(d, _)| *d).collect();
    let scale = if exact_moments { axis_scales(dim, &offsets, semi_axes, n) } else { [1.0; 3] };
    let unscaled = scale == [1.0; 3];
    stretched
        .iter()
        .map(|(d, s_new)| {
            let mut p = [0.0; 3];
            let mut s2 = 0.0;
            for a in 0..dim {
                let x = d[a] * scale[a];
                p[a] = center[a] + x;
                s2 += (x / semi_axes[a]).powi(2);
            }
            // unscaled (equal semi-axes), the density is the ball's to the bit
            let s2 = if unscaled { s_new * s_new } else { s2 };
            let rho = rho_c * (1.0 - s2).max(0.0).powf(n);
            (p, m, rho.max(EDGE_DENSITY_FLOOR * rho_c))
        })
        .collect()
}

/// Per-axis factors that give the equal-mass `offsets` (about the centre) the exact second
/// moments `a_k^2 / (d + 2n + 2)`; all 1 when the semi-axes are equal (see the module docs).
fn axis_scales(dim: usize, offsets: &[[f64; 3]], semi_axes: &[f64], n: f64) -> [f64; 3] {
    let mut scale = [1.0; 3];
    if offsets.is_empty() || semi_axes[..dim].iter().all(|a| *a == semi_axes[0]) {
        return scale;
    }
    let denom = dim as f64 + 2.0 * n + 2.0;
    for (a, f) in scale.iter_mut().enumerate().take(dim) {
        let sampled = offsets.iter().map(|d| d[a] * d[a]).sum::<f64>() / offsets.len() as f64;
        let exact = semi_axes[a] * semi_axes[a] / denom;
        if sampled > 0.0 {
            *f = (exact / sampled).sqrt();
        }
    }
    scale
}

#[cfg(test)]
mod tests {
    use super::super::{Initial, generate};
    use crate::exact::DysonEllipsoid;
    use crate::scene::presets::preset;
    use crate::scene::{Layout, RadialProfile, Scene, Shape};

    /// gamma = 5/3 of the presets: n = 1.5.
    const INDEX: f64 = 1.5;
    const GAMMA: f64 = 5.0 / 3.0;
    const K: f64 = 0.6;

    /// The gas-ball preset of `dim` with its region turned into `shape` and `layout`.
    fn scene(dim: usize, shape: Shape, layout: Layout) -> Result<Scene, String> {
        let mut s = preset(&format!("gas-ball-{dim}d")).ok_or("no gas-ball preset")?;
        s.regions[0].shape = shape;
        s.regions[0].layout = layout;
        s.regions[0].profile = Some(RadialProfile::Polytrope { index: INDEX });
        s.exact = None;
        Ok(s)
    }

    fn ellipsoid(axes: &[f64], layout: Layout) -> Result<Initial, String> {
        let shape = Shape::Ellipsoid { center: vec![0.0; axes.len()], semi_axes: axes.to_vec() };
        generate(&scene(axes.len(), shape, layout)?).map_err(|e| e.to_string())
    }

    /// Mass-weighted <x_k^2> per axis.
    fn moments(init: &Initial, dim: usize) -> Vec<f64> {
        let m: f64 = init.mass.iter().sum();
        (0..dim).map(|k| init.pos.iter().zip(&init.mass).map(|(x, mi)| mi * x[k] * x[k]).sum::<f64>() / m).collect()
    }

    /// Worst relative error of the moments against a_k^2 / (d + 2n + 2), of the total mass
    /// against the exact one, and the largest ellipsoidal radius.
    fn check(axes: &[f64], init: &Initial) -> Result<(f64, f64, f64), String> {
        let dim = axes.len();
        let exact = DysonEllipsoid::new(GAMMA, K, 1.0, axes)?.at(0.0);
        let want = exact.second_moments();
        let got = moments(init, dim);
        let moment_err = (0..dim).map(|k| ((got[k] - want[k]) / want[k]).abs()).fold(0.0, f64::max);
        let mass: f64 = init.mass.iter().sum();
        let mass_err = (mass / exact.ellipsoid.mass() - 1.0).abs();
        let outer = init.pos.iter().map(|x| exact.ellipsoidal_radius(x)).fold(0.0, f64::max);
        let m0 = init.mass[0];
        assert!(init.mass.iter().all(|m| *m == m0), "equal masses");
        for (x, rho) in init.pos.iter().zip(&init.density) {
            let want = exact.density(x).max(1e-3);
            assert!((rho / want - 1.0).abs() < 1e-12, "density guess at {x:?}: {rho} vs {want}");
        }
        Ok((moment_err, mass_err, outer))
    }

    #[test]
    fn ellipse_2d_lattice_moments_mass_and_extent() -> Result<(), String> {
        let axes = [1.0, 0.5];
        let init = ellipsoid(&axes, Layout::Lattice { spacing: 0.025 })?;
        let (moment_err, mass_err, outer) = check(&axes, &init)?;
        // Measured: 2516 particles; the stretched lattice had <x^2> -0.56%, <y^2> +0.36%, the
        // axis scaling (x by 1.0028, y by 0.9981) makes them exact to rounding; mass 3.5e-11
        // (the tabulated enclosed-mass integral); outermost particle at ellipsoidal radius 0.962.
        assert!(init.len() > 2400 && init.len() < 2600, "{} particles", init.len());
        assert!(moment_err < 1e-12, "moments off by {moment_err:e}");
        assert!(mass_err < 1e-9, "mass off by {mass_err:e}");
        assert!(outer < 1.0, "a particle at ellipsoidal radius {outer}");
        Ok(())
    }

    #[test]
    fn ellipsoid_3d_lattice_moments_mass_and_extent() -> Result<(), String> {
        let axes = [1.0, 0.75, 0.5];
        let init = ellipsoid(&axes, Layout::Lattice { spacing: 0.06 })?;
        let (moment_err, mass_err, outer) = check(&axes, &init)?;
        // Measured: 7307 particles; the stretched lattice had <x^2> +0.88%, <y^2> -1.06%,
        // <z^2> +0.01%, exact to rounding after the axis scaling (0.9962, 1.0045, 1.0005); mass
        // 7.1e-11; outermost particle at ellipsoidal radius 0.948.
        assert!(init.len() > 7000 && init.len() < 7600, "{} particles", init.len());
        assert!(moment_err < 1e-12, "moments off by {moment_err:e}");
        assert!(mass_err < 1e-9, "mass off by {mass_err:e}");
        assert!(outer < 1.0, "a particle at ellipsoidal radius {outer}");
        Ok(())
    }

    #[test]
    fn random_layout_on_an_ellipse() -> Result<(), String> {
        let axes = [1.0, 0.5];
        let init = ellipsoid(&axes, Layout::Random { count: 4000 })?;
        let (moment_err, mass_err, outer) = check(&axes, &init)?;
        // Measured (seed 1): <x^2> +0.38%, <y^2> -3.0%, sampling errors of order 1/sqrt(N),
        // left as they are (no axis scaling off a lattice); outermost particle at ellipsoidal
        // radius 0.995.
        assert_eq!(init.len(), 4000);
        assert!(moment_err < 0.05, "moments off by {moment_err:e}");
        assert!(mass_err < 1e-9, "mass off by {mass_err:e}");
        assert!(outer <= 1.0, "a particle at ellipsoidal radius {outer}");
        Ok(())
    }

    #[test]
    fn equal_axes_give_the_ball() -> Result<(), String> {
        for (dim, spacing) in [(1, 0.01), (2, 0.05), (3, 0.1)] {
            let ball = Shape::Ball { center: vec![0.0; dim], radius: 1.0 };
            let egg = Shape::Ellipsoid { center: vec![0.0; dim], semi_axes: vec![1.0; dim] };
            let lattice = Layout::Lattice { spacing };
            let a = generate(&scene(dim, ball, lattice.clone())?).map_err(|e| e.to_string())?;
            let b = generate(&scene(dim, egg, lattice)?).map_err(|e| e.to_string())?;
            assert_eq!(a.pos, b.pos, "{dim}D positions");
            assert_eq!(a.mass, b.mass, "{dim}D masses");
            assert_eq!(a.density, b.density, "{dim}D densities");
        }
        // Off the unit radius and centre only rounding differs.
        let ball = Shape::Ball { center: vec![0.3, -0.2], radius: 0.7 };
        let egg = Shape::Ellipsoid { center: vec![0.3, -0.2], semi_axes: vec![0.7; 2] };
        let lattice = Layout::Lattice { spacing: 0.02 };
        let a = generate(&scene(2, ball, lattice.clone())?).map_err(|e| e.to_string())?;
        let b = generate(&scene(2, egg, lattice)?).map_err(|e| e.to_string())?;
        assert_eq!(a.len(), b.len());
        for (x, y) in a.pos.iter().zip(&b.pos) {
            assert!((x[0] - y[0]).abs() < 1e-14 && (x[1] - y[1]).abs() < 1e-14, "{x:?} vs {y:?}");
        }
        assert!((a.mass[0] / b.mass[0] - 1.0).abs() < 1e-14);
        Ok(())
    }

    #[test]
    fn offset_centre_moves_the_cloud() -> Result<(), String> {
        let axes = [1.0, 0.5];
        let centered = ellipsoid(&axes, Layout::Lattice { spacing: 0.05 })?;
        let shape = Shape::Ellipsoid { center: vec![2.0, -1.0], semi_axes: axes.to_vec() };
        let moved = generate(&scene(2, shape, Layout::Lattice { spacing: 0.05 })?).map_err(|e| e.to_string())?;
        assert_eq!(centered.len(), moved.len());
        for (x, y) in centered.pos.iter().zip(&moved.pos) {
            assert!((x[0] + 2.0 - y[0]).abs() < 1e-12 && (x[1] - 1.0 - y[1]).abs() < 1e-12);
        }
        Ok(())
    }

    #[test]
    fn profile_shape_validation() -> Result<(), String> {
        let egg = Shape::Ellipsoid { center: vec![0.0; 2], semi_axes: vec![1.0, 0.5] };
        scene(2, egg, Layout::Lattice { spacing: 0.05 })?.validate().map_err(|e| e.to_string())?;
        let square = Shape::Box { min: vec![-1.0; 2], max: vec![1.0; 2] };
        let msg = match scene(2, square, Layout::Lattice { spacing: 0.05 })?.validate() {
            Ok(()) => return Err("a polytrope on a box was accepted".into()),
            Err(e) => e.to_string(),
        };
        assert!(msg.contains("region[0].profile") && msg.contains("ball or ellipsoid"), "{msg}");
        Ok(())
    }
}
