//! Initial conditions from a scene: particle positions, velocities, masses (and internal
//! energies) for each region, as dimension-free arrays.
//!
//! Lattices are laid symmetrically about the shape's centre; random layouts are seeded; glass
//! layouts are relaxed random ones (`glass.rs`), cut to the shape. A ball
//! with a radial profile takes a uniform lattice and stretches it radially so that the enclosed
//! mass follows the profile, with equal particle masses: the particles then represent the
//! profile itself, so the exact solution applies from t = 0. An ellipsoid with that profile
//! (Dyson's exact expansion) is the affine image of the ball (`generate/ellipsoid.rs`).

mod ellipsoid;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use super::{Layout, RadialProfile, Region, Scene, Shape};
use crate::error::{Error, Result};
use crate::space::unit_sphere_surface;

/// Dimension-free initial conditions.
#[derive(Clone, Debug, Default)]
pub struct Initial {
    /// Positions (components past dim are zero).
    pub pos: Vec<[f64; 3]>,
    /// Velocities.
    pub vel: Vec<[f64; 3]>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Local density the particle was laid out for (for the first h guess).
    pub density: Vec<f64>,
    /// Internal energy per unit mass, for an ideal gas.
    pub u: Option<Vec<f64>>,
}

impl Initial {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}

/// Generates the particles of `scene`.
pub fn generate(scene: &Scene) -> Result<Initial> {
    scene.validate()?;
    let dim = scene.dim;
    let gamma_ideal = match scene.physics.eos {
        crate::physics::Eos::IdealGas { gamma } => Some(gamma),
        _ => None,
    };
    let mut out = Initial { u: gamma_ideal.map(|_| Vec::new()), ..Default::default() };
    for (k, region) in scene.regions.iter().enumerate() {
        let pts = region_points(scene, k, region)?;
        for (x, m, rho) in pts {
            // a later region overrides the earlier ones where they overlap
            if scene.regions[k + 1..].iter().any(|later| later.shape.contains(&x[..dim])) {
                continue;
            }
            let mut v = [0.0; 3];
            for (c, vc) in v.iter_mut().zip(&region.velocity) {
                *c = *vc;
            }
            out.pos.push(x);
            out.vel.push(v);
            out.mass.push(m);
            out.density.push(rho);
            if let (Some(u), Some(g)) = (out.u.as_mut(), gamma_ideal) {
                u.push(region.pressure.unwrap_or(0.0) / ((g - 1.0) * rho));
            }
        }
    }
    if out.is_empty() {
        return Err(Error::input(format!("scene '{}': the regions produce no particles", scene.name)));
    }
    if let Some(blast) = &scene.blast {
        check_blast_reaches_gas(scene, blast, &out)?;
    }
    Ok(out)
}

/// Refuses a blast whose centre has no particle within the kernel support: the energy is
/// deposited with weights W(|r - centre|, h) of the nearest particle's h, which would all be 0,
/// and the energy silently lost. h is the initial estimate hfact (m / rho)^(1/d).
fn check_blast_reaches_gas(scene: &Scene, blast: &super::Blast, init: &Initial) -> Result<()> {
    let dim = scene.dim;
    let dist = |x: &[f64; 3]| x[..dim].iter().zip(&blast.center).map(|(a, c)| (a - c) * (a - c)).sum::<f64>().sqrt();
    let nearest = (0..init.len()).min_by(|&a, &b| dist(&init.pos[a]).total_cmp(&dist(&init.pos[b])));
    let Some(i) = nearest else { return Ok(()) };
    let h = crate::smoothing::target(scene.hfact(), init.mass[i], init.density[i], dim);
    let reach = super::kernel_support(scene.physics.kernel).0 * h;
    let d = dist(&init.pos[i]);
    if d < reach {
        return Ok(());
    }
    Err(Error::input(format!(
        "scene '{}': blast.center {:?} has no gas within the kernel support: the nearest particle is {d:.4e} away, the support 2h only {reach:.4e}; the blast energy would be lost",
        scene.name, blast.center
    )))
}

/// (position, mass, density) of the particles of one region.
fn region_points(scene: &Scene, k: usize, region: &Region) -> Result<Vec<([f64; 3], f64, f64)>> {
    let dim = scene.dim;
    let shape = &region.shape;
    let (lo, hi) = shape.bounds();
    let mut pts: Vec<[f64; 3]> = Vec::new();
    let cell_volume;
    match region.layout {
        Layout::Lattice { spacing } => {
            let center = shape.center();
            // per axis: a lattice symmetric about the centre, or for a box one that tiles it exactly
            let mut axes: Vec<Vec<f64>> = Vec::with_capacity(dim);
            let mut vol = 1.0;
            for a in 0..dim {
                let len = hi[a] - lo[a];
                let n = ((len / spacing).round() as usize).max(1);
                let s = if matches!(shape, Shape::Box { .. }) { len / n as f64 } else { spacing };
                vol *= s;
                let start = center[a] - 0.5 * (n as f64 - 1.0) * s;
                axes.push((0..n).map(|i| start + i as f64 * s).collect());
            }
            cell_volume = vol;
            let counts: Vec<usize> = axes.iter().map(Vec::len).collect();
            let total: usize = counts.iter().product();
            for flat in 0..total {
                let mut x = [0.0; 3];
                let mut rem = flat;
                for a in 0..dim {
                    x[a] = axes[a][rem % counts[a]];
                    rem /= counts[a];
                }
                if shape.contains(&x[..dim]) {
                    pts.push(x);
                }
            }
        }
        Layout::Random { count } => {
            let mut rng = Pcg64::seed_from_u64(scene.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(k as u64));
            let mut tries: u64 = 0;
            while (pts.len() as u64) < count {
                tries += 1;
                if tries > count.saturating_mul(1000) {
                    return Err(Error::input(format!(
                        "scene '{}': region[{k}] could not place {count} random particles",
                        scene.name
                    )));
                }
                let mut x = [0.0; 3];
                for a in 0..dim {
                    x[a] = rng.random_range(lo[a]..hi[a]);
                }
                if shape.contains(&x[..dim]) {
                    pts.push(x);
                }
            }
            cell_volume = shape.volume(dim) / count as f64;
        }
        Layout::Glass { spacing } => {
            let (glass, _) = super::glass::positions(scene, k, region, spacing)?;
            // the shape's volume over its particles: the region's mass is exactly density x volume
            cell_volume = shape.volume(dim) / glass.len().max(1) as f64;
            pts = glass;
        }
    }
    if pts.is_empty() {
        return Ok(Vec::new());
    }
    match (&region.profile, shape) {
        (Some(RadialProfile::Polytrope { index }), Shape::Ball { center, radius }) => {
            Ok(stretch_polytrope(dim, &pts, center, *radius, *index, region.density, cell_volume))
        }
        (Some(RadialProfile::Polytrope { index }), Shape::Ellipsoid { center, semi_axes }) => {
            Ok(ellipsoid::stretch_polytrope_ellipsoid(
                matches!(region.layout, Layout::Lattice { .. }),
                dim,
                &pts,
                center,
                semi_axes,
                *index,
                region.density,
                cell_volume,
            ))
        }
        _ => {
            let m = region.density * cell_volume;
            Ok(pts.into_iter().map(|x| (x, m, region.density)).collect())
        }
    }
}

/// Maps a uniform lattice in a ball onto rho = rho_c (1 - r^2/R^2)^n by matching enclosed mass
/// fractions; all particles get the same mass M / N.
fn stretch_polytrope(
    dim: usize,
    pts: &[[f64; 3]],
    center: &[f64],
    radius: f64,
    n: f64,
    rho_c: f64,
    cell_volume: f64,
) -> Vec<([f64; 3], f64, f64)> {
    let table = EnclosedMass::polytrope(dim, n);
    let total_mass = rho_c * radius.powi(dim as i32) * unit_sphere_surface(dim) * table.integral;
    let m = total_mass / pts.len() as f64;
    // radius of the ball the lattice actually fills, so that fractions run over (0, 1)
    let r_eff = (pts.len() as f64 * cell_volume / crate::space::unit_ball_volume(dim)).powf(1.0 / dim as f64);
    pts.iter()
        .map(|x| {
            let mut d = [0.0; 3];
            let mut r2 = 0.0;
            for a in 0..dim {
                d[a] = x[a] - center[a];
                r2 += d[a] * d[a];
            }
            let r = r2.sqrt();
            let frac = (r / r_eff).powi(dim as i32).min(1.0);
            let r_new = radius * table.inverse(frac);
            let scale = if r > 0.0 { r_new / r } else { 0.0 };
            let mut y = [0.0; 3];
            for a in 0..dim {
                y[a] = center[a] + d[a] * scale;
            }
            let rho = rho_c * (1.0 - (r_new / radius).powi(2)).max(0.0).powf(n);
            (y, m, rho.max(1e-3 * rho_c))
        })
        .collect()
}

/// Enclosed-mass fraction F(x) of a radial profile on 0 <= x <= 1, tabulated.
struct EnclosedMass {
    x: Vec<f64>,
    f: Vec<f64>,
    /// integral_0^1 profile(x) x^(d-1) dx.
    integral: f64,
}

impl EnclosedMass {
    const POINTS: usize = 4001;

    fn polytrope(dim: usize, n: f64) -> Self {
        let g = |x: f64| (1.0 - x * x).max(0.0).powf(n) * x.powi(dim as i32 - 1);
        let m = Self::POINTS - 1;
        let dx = 1.0 / m as f64;
        let x: Vec<f64> = (0..=m).map(|i| i as f64 * dx).collect();
        let mut cum = vec![0.0; m + 1];
        for i in 0..m {
            // Simpson on each interval with its midpoint
            let (a, b) = (x[i], x[i + 1]);
            cum[i + 1] = cum[i] + dx / 6.0 * (g(a) + 4.0 * g(0.5 * (a + b)) + g(b));
        }
        let integral = cum[m];
        let f = cum.iter().map(|c| c / integral).collect();
        EnclosedMass { x, f, integral }
    }

    /// x with F(x) = frac, by linear interpolation of the table.
    fn inverse(&self, frac: f64) -> f64 {
        let k = self.f.partition_point(|&v| v < frac);
        if k == 0 {
            return 0.0;
        }
        if k >= self.f.len() {
            return 1.0;
        }
        let (f0, f1) = (self.f[k - 1], self.f[k]);
        let t = if f1 > f0 { (frac - f0) / (f1 - f0) } else { 0.0 };
        self.x[k - 1] + t * (self.x[k] - self.x[k - 1])
    }
}
