//! A box that grows with its blast (`[growth]`): the scene's periodic box doubles about its
//! centre each time the blast's Sedov–Taylor radius reaches a fraction of the distance from the
//! blast to the nearest face, so that a shock is resolved by about as many particle spacings
//! when it is 30 m across as when it is 300 m across (trinity-3d). The doubling itself (each
//! 2 x 2 x 2 block of the lattice merged into one particle, the new outer part of the box
//! tiled with the ambient gas) is the solver's (`solver/growth.rs`); this file holds the
//! scene's side: the section, its checks and the schedule of the doublings.
//!
//! The schedule comes from the Sedov–Taylor law of the scene's own blast energy, ambient
//! density and gamma, so it follows a scene changed with `--set`; the counter-pressure only
//! slows the real shock, which then sits further inside the box at each doubling.

use serde::{Deserialize, Serialize};

use super::{Boundary, Layout, Scene, Shape};
use crate::error::{Checked, Invalid, check};
use crate::physics::Eos;

/// Particles a side of the lattice must be a multiple of: the 2 x 2 x 2 blocks merged, centred
/// in a box twice as wide with the same number a side.
pub const LATTICE_MULTIPLE: usize = 4;

/// Most doublings of a run (the box then 2^20 times its start: far beyond any blast's use).
pub const MAX_DOUBLINGS: usize = 20;

/// `[growth]`: when the box doubles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Growth {
    /// The box doubles when the blast's Sedov–Taylor radius reaches this fraction of the
    /// distance from the blast centre to the nearest face of the box (dimensionless, in (0, 1)).
    pub at: f64,
}

impl Growth {
    /// Checks the section against the rest of `scene`: a blast in an ideal gas, a periodic box
    /// that is the one region's box, a lattice of a multiple of [`LATTICE_MULTIPLE`] a side, at
    /// rest and uniform (the gas the grown box is tiled with).
    pub fn validate(&self, scene: &Scene) -> Checked {
        check(self.at.is_finite() && self.at > 0.0 && self.at < 1.0, "at", || {
            format!("must be in (0, 1): the fraction of the distance to the nearest face (got {})", self.at)
        })?;
        check(scene.blast.is_some(), "", || {
            "needs a [blast]: the box doubles as the blast's Sedov–Taylor radius reaches it".to_string()
        })?;
        check(matches!(scene.physics.eos, Eos::IdealGas { .. }), "", || {
            "needs an ideal-gas EOS (the Sedov–Taylor law)".to_string()
        })?;
        let one_box = "needs exactly one region, a box with a lattice layout, at rest and with no profile: the grown box is tiled with its gas";
        check(scene.regions.len() == 1, "", || format!("{one_box} (got {} regions)", scene.regions.len()))?;
        let r = &scene.regions[0];
        let Shape::Box { min, max } = &r.shape else { return Err(Invalid::new("", one_box.to_string())) };
        let Layout::Lattice { spacing } = r.layout else { return Err(Invalid::new("", one_box.to_string())) };
        check(r.profile.is_none() && r.velocity.iter().all(|v| *v == 0.0), "", || one_box.to_string())?;
        check(matches!(scene.boundary, Boundary::Periodic { .. }), "", || {
            "needs [boundary] kind = \"periodic\": the box it grows is the periodic box (a free surface would have expanded into the vacuum by the first doubling)".to_string()
        })?;
        if let Some((lo, hi)) = scene.periodic_box() {
            check(lo == *min && hi == *max, "", || {
                format!(
                    "needs the periodic box to be the region's box (box {lo:?} to {hi:?}, region {min:?} to {max:?})"
                )
            })?;
        }
        for (a, (lo, hi)) in min.iter().zip(max).enumerate() {
            let n = lattice_count(hi - lo, spacing);
            check(n >= LATTICE_MULTIPLE && n.is_multiple_of(LATTICE_MULTIPLE), "", || {
                format!(
                    "needs a lattice of a multiple of {LATTICE_MULTIPLE} particles a side (2 x 2 blocks merged, centred in the doubled box): axis {a} has {n}"
                )
            })?;
        }
        Ok(())
    }
}

/// Rounds the lattice of a growing scene (its one box region) to the nearest multiple of
/// [`LATTICE_MULTIPLE`] particles along the first axis, the spacing then that edge over the count
/// (a rescaled scene, `--particles`, stays one that can grow).
pub fn round_lattice(scene: &mut Scene) {
    let Some(r) = scene.regions.first_mut() else { return };
    let (Shape::Box { min, max }, Layout::Lattice { spacing }) = (&r.shape, &mut r.layout) else { return };
    let (Some(lo), Some(hi)) = (min.first(), max.first()) else { return };
    let len = hi - lo;
    let n = (len / *spacing / LATTICE_MULTIPLE as f64).round().max(1.0) * LATTICE_MULTIPLE as f64;
    *spacing = len / n;
}

/// Particles along an edge of `len` of a box lattice of `spacing` (as the generator lays it).
pub fn lattice_count(len: f64, spacing: f64) -> usize {
    ((len / spacing).round() as usize).max(1)
}

/// The box of stage `stage` (after that many doublings about the centre of `lo`..`hi`).
pub fn stage_box(lo: &[f64], hi: &[f64], stage: usize) -> (Vec<f64>, Vec<f64>) {
    let f = (1u64 << stage.min(62)) as f64;
    let c: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect();
    (c.iter().zip(lo).map(|(c, a)| c - f * (c - a)).collect(), c.iter().zip(hi).map(|(c, b)| c + f * (b - c)).collect())
}

/// The times at which the box of `scene` doubles, increasing, all before t_end (empty without
/// `[growth]`). `Err` if the Sedov–Taylor solution of the scene's gas cannot be built.
pub fn schedule(scene: &Scene) -> std::result::Result<Vec<f64>, String> {
    let (Some(g), Some(blast), Eos::IdealGas { gamma }) = (&scene.growth, &scene.blast, scene.physics.eos) else {
        return Ok(Vec::new());
    };
    let Some((lo, hi)) = scene.periodic_box() else { return Ok(Vec::new()) };
    let rho0 = scene.regions.first().map_or(1.0, |r| r.density);
    let sedov = crate::exact::Sedov::new(scene.dim, gamma, blast.energy, rho0)?;
    // R = xi0 (E t^2 / rho0)^(1/(d+2)): the time of a radius R is t1 (R / R(t1))^((d+2)/2)
    let exponent = 0.5 * (scene.dim as f64 + 2.0);
    let r1 = sedov.shock_radius(1.0);
    let mut times = Vec::new();
    for stage in 0..MAX_DOUBLINGS {
        let (a, z) = stage_box(&lo, &hi, stage);
        let reach = blast
            .center
            .iter()
            .zip(a.iter().zip(&z))
            .map(|(c, (a, z))| (c - a).min(z - c))
            .fold(f64::INFINITY, f64::min);
        let t = (g.at * reach / r1).powf(exponent);
        if !(t.is_finite() && t < scene.t_end) {
            break;
        }
        times.push(t);
    }
    Ok(times)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::presets::preset;

    #[test]
    fn the_box_doubles_when_the_sedov_radius_reaches_its_fraction() -> std::result::Result<(), String> {
        let scene = preset("trinity-3d").ok_or("preset")?;
        let g = scene.growth.ok_or("trinity grows")?;
        let times = schedule(&scene)?;
        assert!(!times.is_empty() && times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
        let sedov = crate::exact::Sedov::new(3, 1.4, 8.4e13, 1.2)?;
        let (lo, hi) = scene.periodic_box().ok_or("box")?;
        for (k, t) in times.iter().enumerate() {
            let (a, _) = stage_box(&lo, &hi, k);
            let r = sedov.shock_radius(*t);
            assert!((r / (g.at * -a[0]) - 1.0).abs() < 1e-12, "stage {k}: R = {r} at t = {t}");
        }
        assert!(*times.last().ok_or("none")? < scene.t_end);
        Ok(())
    }

    #[test]
    fn growth_is_refused_where_it_cannot_work() {
        let Some(base) = preset("trinity-3d") else { panic!("preset") };
        let refuse = |s: Scene, words: &str| {
            let e = s.validate().expect_err("refused").to_string();
            assert!(e.contains("growth") && e.contains(words), "{e}");
        };
        let mut s = base.clone();
        s.boundary = Boundary::Free;
        refuse(s, "periodic");
        let mut s = base.clone();
        s.blast = None;
        refuse(s, "[blast]");
        let mut s = base.clone();
        s.growth = Some(Growth { at: 1.0 });
        refuse(s, "(0, 1)");
        let mut s = base.clone();
        if let Layout::Lattice { spacing } = &mut s.regions[0].layout {
            *spacing *= 48.0 / 46.0;
        }
        refuse(s, "multiple of 4");
        let mut s = base;
        s.regions.push(s.regions[0].clone());
        refuse(s, "exactly one region");
    }

    #[test]
    fn rescaled_growing_scenes_keep_a_multiple_of_four_a_side() -> std::result::Result<(), String> {
        let base = preset("trinity-3d").ok_or("preset")?;
        for n in [1000u64, 5000, 30_000, 100_000] {
            let s = base.with_particles(n).map_err(|e| e.to_string())?;
            let Layout::Lattice { spacing } = s.regions[0].layout else { return Err("lattice".into()) };
            let Shape::Box { min, max } = &s.regions[0].shape else { return Err("box".into()) };
            let k = lattice_count(max[0] - min[0], spacing);
            assert!(k.is_multiple_of(LATTICE_MULTIPLE), "{n}: {k} a side");
        }
        Ok(())
    }
}
