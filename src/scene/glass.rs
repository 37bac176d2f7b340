//! The `glass` layout: random positions relaxed by a damped SPH pressure into a settled,
//! isotropic arrangement (the "glass" of cosmological and SPH initial conditions: White 1996;
//! Springel 2005, GADGET-2's glass files), cut to the region's shape and cached on disk.
//!
//! Recipe. In units of the spacing, the region's bounding box is divided into `n_k` cells per
//! axis (`n_k = round(extent_k / spacing)`), and `prod_k n_k` particles are placed uniformly at
//! random in it (seeded by the scene's seed and the region's index). Around the box, a wall of
//! [`WALL_LAYERS`] frozen lattice layers (wider than the kernel's 2.4-spacing support at hfact
//! 1.2) stands in for the gas outside, so that the box neither expands into vacuum nor feels a
//! free surface. An isothermal gas (c = 1, rho = 1) with the modern scheme's Newton–Raphson h
//! and no viscosity is stepped through the public solver API ([`Simulation`]); after every step
//! the wall is put back and the velocities of the free particles are multiplied by
//! `1 - `[`DAMPING`], so that the pressure pushes the particles from dense to thin places and
//! the kinetic energy it gives them drains away. After [`RELAX_STEPS`] steps the free
//! particles are mapped back to the box (a stretch of at most half a spacing per axis) and
//! those inside the shape kept; their masses follow from the shape's volume and count
//! (`generate.rs`).
//!
//! The relaxed positions are a function of (dimension, `n_k`, seed, recipe) only, so they are
//! cached under that content hash in `$XDG_CACHE_HOME/blastwave/glass` (or
//! `~/.cache/blastwave/glass`), written to a temporary file and renamed (atomic), checked by a
//! header and checksum when read: a second run starts at once. Without a cache directory the
//! glass is made every time.
//!
//! What it costs and gives (release, 2 cores) is measured in `tests/glass.rs` and the README.

use std::path::{Path, PathBuf};

use super::{Layout, Region, Scene, Shape};
use crate::error::{Error, Result};
use crate::kernel::KernelKind;
use crate::neighbours::Point;
use crate::physics::schemes::modern;
use crate::physics::{Eos, Integrator, Physics, SchemeSpec, Stepping, Viscosity};
use crate::solver::{RunOptions, Sim, Simulation};
use crate::space::{DVec2, DVec3, V1};

/// Frozen lattice layers around the relaxed box (spacings): wider than the M4 support at hfact
/// 1.2 (2.4 spacings), so the innermost layer has a full neighbourhood.
pub const WALL_LAYERS: usize = 3;

/// Fraction of the free particles' velocity removed after each step (dimensionless).
pub const DAMPING: f64 = 0.2;

/// Relaxation steps (each about 0.36 sound-crossing times of a spacing).
pub const RELAX_STEPS: u64 = 200;

/// Version of the recipe, part of the cache key: bump it when the recipe changes.
const RECIPE_VERSION: u32 = 1;

/// First bytes of a cache file.
const MAGIC: &[u8; 8] = b"BWGLASS1";

/// What the relaxation did (for tests and the measurements of the README).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Relaxed {
    /// Free particles relaxed.
    pub particles: usize,
    /// Relative scatter std(rho)/mean(rho) of the SPH density of the free particles away from
    /// the wall, before and after.
    pub density_scatter: (f64, f64),
    /// Whether the positions came from the cache.
    pub cached: bool,
}

/// Cells per axis of the box that `shape` is laid in at `spacing` (at least one).
fn cells(shape: &Shape, dim: usize, spacing: f64) -> [usize; 3] {
    let (lo, hi) = shape.bounds();
    let mut n = [1usize; 3];
    for k in 0..dim {
        n[k] = (((hi[k] - lo[k]) / spacing).round() as usize).max(1);
    }
    n
}

/// The glass positions of region `k` of `scene` (layout `glass`) inside its shape, and the
/// volume per particle in the bounding box (the layout's spacing, adjusted to whole cells).
pub fn positions(scene: &Scene, k: usize, region: &Region, spacing: f64) -> Result<(Vec<[f64; 3]>, f64)> {
    let dim = scene.dim;
    let shape = &region.shape;
    let n = cells(shape, dim, spacing);
    let seed = scene.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(k as u64);
    let (unit, _) = unit_glass(dim, n, seed, cache_dir().as_deref())?;
    let (lo, hi) = shape.bounds();
    let mut scale = [0.0; 3];
    let mut cell_volume = 1.0;
    for a in 0..dim {
        scale[a] = (hi[a] - lo[a]) / n[a] as f64;
        cell_volume *= scale[a];
    }
    let pts = unit
        .iter()
        .map(|u| {
            let mut x = [0.0; 3];
            for a in 0..dim {
                x[a] = lo[a] + u[a] * scale[a];
            }
            x
        })
        .filter(|x| shape.contains(&x[..dim]))
        .collect();
    Ok((pts, cell_volume))
}

/// Where glass files are cached: `$XDG_CACHE_HOME/blastwave/glass`, else
/// `$HOME/.cache/blastwave/glass`; `None` without either.
pub fn cache_dir() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").filter(|v| !v.is_empty()).map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("blastwave").join("glass"))
}

/// The relaxed glass of `n` cells per axis in units of the spacing (positions in `0..n_k`), read
/// from `cache` when it holds it, else made (and written there).
pub fn unit_glass(dim: usize, n: [usize; 3], seed: u64, cache: Option<&Path>) -> Result<(Vec<[f64; 3]>, Relaxed)> {
    let key = cache_key(dim, n, seed);
    let file = cache.map(|d| d.join(format!("glass-{dim}d-{key:016x}.bin")));
    if let Some(pts) = file.as_deref().and_then(|f| read_cache(f, dim, key)) {
        return Ok((pts, Relaxed { particles: 0, density_scatter: (0.0, 0.0), cached: true }));
    }
    let (pts, stats) = match dim {
        1 => relax::<V1>(dim, n, seed)?,
        2 => relax::<DVec2>(dim, n, seed)?,
        3 => relax::<DVec3>(dim, n, seed)?,
        d => return Err(Error::input(format!("glass: dim must be 1, 2 or 3 (got {d})"))),
    };
    if let Some(f) = &file {
        // a cache that cannot be written costs the next run the relaxation, nothing more
        let _ = write_cache(f, dim, key, &pts);
    }
    Ok((pts, stats))
}

/// The relaxation scene: a frozen lattice wall around a random box of `n` cells (spacing 1).
fn relaxation_scene(dim: usize, n: [usize; 3], seed: u64) -> Scene {
    let w = WALL_LAYERS as f64;
    let upper: Vec<f64> = (0..dim).map(|k| n[k] as f64).collect();
    let count: u64 = (0..dim).map(|k| n[k] as u64).product();
    let region =
        |shape, layout| Region { shape, layout, density: 1.0, profile: None, velocity: Vec::new(), pressure: None };
    let wall = region(
        Shape::Box { min: vec![-w; dim], max: upper.iter().map(|u| u + w).collect() },
        Layout::Lattice { spacing: 1.0 },
    );
    let free = region(Shape::Box { min: vec![0.0; dim], max: upper }, Layout::Random { count });
    let physics = Physics {
        eos: Eos::Isothermal { sound_speed: 1.0 },
        kernel: KernelKind::M4,
        hfact: Some(1.2),
        integrator: Integrator::Kdk,
        cfl: 0.3,
        force_factor: 0.25,
        energy_factor: 0.3,
        scheme: SchemeSpec::Modern(modern::Params { viscosity: Viscosity::None, tolerance: 1e-4, conductivity: 0.0 }),
        stepping: Stepping::Global,
    };
    Scene {
        name: "glass".into(),
        description: "glass relaxation".into(),
        dim,
        // never reached: the relaxation stops after RELAX_STEPS (the dt floor is 1e-12 of it)
        t_end: 1e9,
        seed,
        physics,
        regions: vec![wall, free],
        blast: None,
        exact: None,
        units: None,
        boundary: super::Boundary::Free,
        growth: None,
    }
}

/// Relaxes the box of `n` cells (see the module docs); returns the free particles in the order
/// they were drawn, and the statistics.
fn relax<V: Point>(dim: usize, n: [usize; 3], seed: u64) -> Result<(Vec<[f64; 3]>, Relaxed)> {
    let scene = relaxation_scene(dim, n, seed);
    let mut sim = Simulation::<V>::new(&scene, &RunOptions::default())?;
    let total: usize = (0..dim).map(|k| n[k] + 2 * WALL_LAYERS).product();
    let free: usize = (0..dim).map(|k| n[k]).product();
    let n_wall = total - free;
    if sim.particles.len() != total {
        return Err(Error::input(format!("glass: {} particles where {total} were laid", sim.particles.len())));
    }
    // ids are the creation order: the wall's lattice first, then the random particles
    let mut wall = vec![V::from_slice(&[0.0; 3]); n_wall];
    for p in &sim.particles {
        if (p.id as usize) < n_wall {
            wall[p.id as usize] = p.pos;
        }
    }
    let scatter_before = interior_scatter(&sim, dim, n, n_wall);
    let zero = V::from_slice(&[0.0; 3]);
    for _ in 0..RELAX_STEPS {
        sim.step()?;
        for p in &mut sim.particles {
            let id = p.id as usize;
            if id < n_wall {
                p.pos = wall[id];
                p.vel = zero;
            } else {
                p.vel = p.vel * (1.0 - DAMPING);
            }
        }
    }
    sim.refresh();
    let scatter_after = interior_scatter(&sim, dim, n, n_wall);
    let mut out = vec![[0.0; 3]; free];
    for p in &sim.particles {
        let id = p.id as usize;
        if id >= n_wall {
            let mut x = p.pos.to3();
            // a particle that crept into the wall is put back on the box's face
            for k in 0..dim {
                x[k] = x[k].clamp(0.0, n[k] as f64);
            }
            out[id - n_wall] = x;
        }
    }
    Ok((out, Relaxed { particles: free, density_scatter: (scatter_before, scatter_after), cached: false }))
}

/// std(rho)/mean(rho) of the free particles at least one kernel support from the wall.
fn interior_scatter<V: Point>(sim: &Simulation<V>, dim: usize, n: [usize; 3], n_wall: usize) -> f64 {
    const AWAY: f64 = 2.5;
    let rho: Vec<f64> = sim
        .particles
        .iter()
        .filter(|p| {
            p.id as usize >= n_wall && (0..dim).all(|k| p.pos.get(k) > AWAY && p.pos.get(k) < n[k] as f64 - AWAY)
        })
        .map(|p| p.rho)
        .collect();
    if rho.len() < 2 {
        return 0.0;
    }
    let mean = rho.iter().sum::<f64>() / rho.len() as f64;
    let var = rho.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / rho.len() as f64;
    var.sqrt() / mean
}

/// FNV-1a (64 bit) of `bytes`: a stable content hash (std's hasher may change between releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The content hash of a glass: everything its positions depend on.
fn cache_key(dim: usize, n: [usize; 3], seed: u64) -> u64 {
    let text = format!(
        "blastwave glass v{RECIPE_VERSION} dim {dim} cells {}x{}x{} seed {seed} wall {WALL_LAYERS} damping {DAMPING} steps {RELAX_STEPS}",
        n[0], n[1], n[2]
    );
    fnv1a(text.as_bytes())
}

/// The cached glass in `file`, if it is there, whole and of this key.
fn read_cache(file: &Path, dim: usize, key: u64) -> Option<Vec<[f64; 3]>> {
    let bytes = std::fs::read(file).ok()?;
    let header = MAGIC.len() + 8 + 8 + 8;
    if bytes.len() < header + 8 || &bytes[..MAGIC.len()] != MAGIC {
        return None;
    }
    let word = |at: usize| -> Option<u64> { Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?)) };
    let (k, d, count) = (word(8)?, word(16)?, word(24)? as usize);
    let payload_end = header + count.checked_mul(8 * dim)?;
    if k != key
        || d != dim as u64
        || bytes.len() != payload_end + 8
        || word(payload_end)? != fnv1a(&bytes[..payload_end])
    {
        return None;
    }
    let mut pts = vec![[0.0; 3]; count];
    for (i, p) in pts.iter_mut().enumerate() {
        for a in 0..dim {
            p[a] = f64::from_bits(word(header + 8 * (i * dim + a))?);
        }
    }
    Some(pts)
}

/// Writes the glass to `file` atomically (a temporary file in the same directory, renamed).
fn write_cache(file: &Path, dim: usize, key: u64, pts: &[[f64; 3]]) -> std::io::Result<()> {
    let dir = file.parent().ok_or_else(|| std::io::Error::other("cache file without a directory"))?;
    std::fs::create_dir_all(dir)?;
    let mut bytes = Vec::with_capacity(40 + pts.len() * dim * 8);
    bytes.extend_from_slice(MAGIC);
    for w in [key, dim as u64, pts.len() as u64] {
        bytes.extend_from_slice(&w.to_le_bytes());
    }
    for p in pts {
        for x in &p[..dim] {
            bytes.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }
    let sum = fnv1a(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{nanos}",
        file.file_name().and_then(|s| s.to_str()).unwrap_or("glass"),
        std::process::id()
    ));
    std::fs::write(&tmp, &bytes)?;
    std::fs::rename(&tmp, file).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        std::env::temp_dir().join(format!("bw-glass-{tag}-{}", std::process::id()))
    }

    #[test]
    fn cache_round_trips_and_refuses_damage() -> std::result::Result<(), String> {
        let dir = temp_dir("cache");
        let file = dir.join("g.bin");
        let pts = vec![[0.25, 1.5, 0.0], [3.0, -2.0, 0.0]];
        write_cache(&file, 2, 42, &pts).map_err(|e| e.to_string())?;
        assert_eq!(read_cache(&file, 2, 42), Some(pts));
        assert_eq!(read_cache(&file, 2, 43), None, "another key");
        assert_eq!(read_cache(&file, 3, 42), None, "another dimension");
        let mut bytes = std::fs::read(&file).map_err(|e| e.to_string())?;
        bytes[40] ^= 1;
        std::fs::write(&file, &bytes).map_err(|e| e.to_string())?;
        assert_eq!(read_cache(&file, 2, 42), None, "a flipped bit");
        // no temporary file is left behind
        let left: Vec<_> = std::fs::read_dir(&dir).map_err(|e| e.to_string())?.collect();
        assert_eq!(left.len(), 1);
        std::fs::remove_dir_all(&dir).ok();
        Ok(())
    }

    #[test]
    fn keys_differ_with_every_parameter() {
        let k = cache_key(2, [10, 10, 1], 1);
        assert_ne!(k, cache_key(3, [10, 10, 1], 1));
        assert_ne!(k, cache_key(2, [10, 11, 1], 1));
        assert_ne!(k, cache_key(2, [10, 10, 1], 2));
        assert_eq!(k, cache_key(2, [10, 10, 1], 1));
    }
}
