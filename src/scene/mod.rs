//! Scene descriptions: what a run simulates (dimension, particle regions, physics, end time).
//! A scene is a TOML file or a built-in preset; unknown keys are errors, and
//! [`Scene::validate`] refuses bad values with a message naming the field.

pub mod generate;
pub mod glass;
pub mod growth;
pub mod measured;
pub mod overrides;
pub mod presets;
pub mod sweep;
pub mod units;

use serde::{Deserialize, Serialize};

use crate::error::{Checked, Error, Invalid, Result, check, positive};
use crate::physics::{Eos, Physics};
use crate::space::unit_ball_volume;
pub use growth::Growth;
pub use measured::MeasuredRadii;
pub use units::Units;

/// A complete scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name; the recording puts the scene under `/<name>/`.
    pub name: String,
    /// One line saying what the scene shows.
    #[serde(default)]
    pub description: String,
    /// Spatial dimension (1, 2 or 3).
    pub dim: usize,
    /// End time (simulation units).
    pub t_end: f64,
    /// Seed of the random layouts.
    #[serde(default)]
    pub seed: u64,
    /// Physics of the scene.
    pub physics: Physics,
    /// Particle regions; where regions overlap, the later one wins.
    #[serde(rename = "region")]
    pub regions: Vec<Region>,
    /// Energy deposited at a point (a Sedov blast), ideal gas only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blast: Option<Blast>,
    /// The exact solution this scene is compared with, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact: Option<ExactSpec>,
    /// The physical units of its numbers (`[units]`, SI when declared without keys); `None`:
    /// dimensionless simulation units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<Units>,
    /// What lies beyond the particles (`[boundary]`): free space (the default, not written) or
    /// a periodic box.
    #[serde(default, skip_serializing_if = "Boundary::is_free")]
    pub boundary: Boundary,
    /// A periodic box that doubles with the blast (`[growth]`, [`growth`]); `None`: fixed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub growth: Option<Growth>,
}

/// The boundary of a scene (`[boundary] kind = "free" | "periodic"`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Boundary {
    /// Vacuum all round (every scene without a `[boundary]`).
    #[default]
    Free,
    /// A periodic box [lo, hi) in every axis: a particle leaving through one face comes back
    /// through the opposite one, and neighbours are found across the faces.
    Periodic {
        /// Lower corner (dim components); with `hi` left out, the regions' bounding box.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        lo: Vec<f64>,
        /// Upper corner (dim components).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        hi: Vec<f64>,
    },
}

impl Boundary {
    /// Whether this is free space.
    pub fn is_free(&self) -> bool {
        matches!(self, Boundary::Free)
    }
}

pub use crate::domain::PERIODIC_MIN_SUPPORTS;

/// A fixed periodic box with a blast in it must be at least this many initial kernel supports
/// wide: the blast empties its core, and the core's smoothing lengths grow until a search would
/// reach half the box. Measured on the Sedov presets to t = 0.1 (hfact 1.2, so 18 spacings are
/// 7.5 supports and 17 are 7.08): in 3D 12^3 to 15^3 and 17^3 stop (t = 0.028 to 0.081: an odd
/// lattice has a particle at the centre, which takes the largest share of the deposit), 16^3,
/// 18^3 to 21^3, 23^3, 24^3, 25^3, 27^3, 32^3 and 33^3 run; in 2D 16^2 and 17^2 stop, 18^2,
/// 19^2, 20^2 and 25^2 run. A box that grows with its blast (`[growth]`) keeps the blast small
/// against the box and needs only [`PERIODIC_MIN_SUPPORTS`].
pub const PERIODIC_BLAST_MIN_SUPPORTS: f64 = 7.25;

/// A point blast: `energy` added as internal energy to the particles around `center`, weighted
/// by the kernel W(|r - center|, width h_c) with h_c the h of the particle nearest the centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blast {
    /// Energy deposited.
    pub energy: f64,
    /// Where (dim components).
    pub center: Vec<f64>,
    /// The deposit kernel's smoothing length in units of h_c, the h of the particle nearest the
    /// centre (dimensionless; default 1: the central particle's own kernel). Phantom's Sedov
    /// set-up spreads the energy over twice its h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Measured shock radii to show the run against (`"taylor-1950"`: Trinity; SI units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured: Option<MeasuredRadii>,
}

/// A region of gas.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Where the gas is.
    pub shape: Shape,
    /// How particles are laid out.
    pub layout: Layout,
    /// Density (with a profile: the central density).
    pub density: f64,
    /// Optional radial density profile (ball and ellipsoid shapes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<RadialProfile>,
    /// Uniform velocity (dim components; default at rest).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocity: Vec<f64>,
    /// Pressure, for an ideal gas (sets u = P / ((gamma - 1) rho)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<f64>,
}

/// Region shapes (coordinates have `dim` components).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Shape {
    /// Axis-aligned box.
    Box {
        /// Lower corner.
        min: Vec<f64>,
        /// Upper corner.
        max: Vec<f64>,
    },
    /// Ball (1D: segment, 2D: disc).
    Ball {
        /// Centre.
        center: Vec<f64>,
        /// Radius.
        radius: f64,
    },
    /// Axis-aligned ellipsoid.
    Ellipsoid {
        /// Centre.
        center: Vec<f64>,
        /// Semi-axes.
        semi_axes: Vec<f64>,
    },
}

/// Particle layouts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Layout {
    /// Square/cubic lattice of the given spacing (with a profile: the spacing of the uniform
    /// lattice that is stretched radially).
    Lattice {
        /// Lattice spacing.
        spacing: f64,
    },
    /// Uniformly random positions (seeded by the scene's seed).
    Random {
        /// Number of particles.
        count: u64,
    },
    /// A glass of the given mean spacing: random positions relaxed by a damped SPH pressure to
    /// a settled, isotropic arrangement (seeded by the scene's seed; cached on disk, see
    /// [`glass`]).
    Glass {
        /// Mean particle spacing (length): one particle per spacing^d of volume.
        spacing: f64,
    },
}

/// Radial density profiles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RadialProfile {
    /// rho = density (1 - r^2 / R^2)^index: the homologously expanding polytrope
    /// (index = 1 / (gamma - 1)).
    Polytrope {
        /// Exponent n (dimensionless, > 0).
        index: f64,
    },
}

/// Exact solutions a scene can be compared with (DESIGN 6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ExactSpec {
    /// Homologous expansion of a polytropic ball (K and gamma from the EOS).
    GasBall {
        /// Initial central density.
        rho_c0: f64,
        /// Initial radius.
        r0: f64,
    },
    /// Planar release of uniform gas at x < x0 into vacuum (K and gamma from the EOS).
    PlanarRelease {
        /// Gas density.
        rho0: f64,
        /// Initial interface position.
        x0: f64,
    },
    /// Riemann problem (ideal gas, gamma from the EOS): (rho, v, P) left and right of x0.
    Riemann {
        /// Left state (density, velocity, pressure).
        left: [f64; 3],
        /// Right state (density, velocity, pressure).
        right: [f64; 3],
        /// Initial discontinuity.
        x0: f64,
    },
    /// Sedov–Taylor point blast of `energy` in gas of density `rho0` (gamma from the EOS).
    Sedov {
        /// Blast energy.
        energy: f64,
        /// Ambient density.
        rho0: f64,
    },
    /// Dyson's ellipsoidal polytrope released from rest about the origin (K and gamma from the
    /// EOS): initial central density and semi-axes along x, y, z.
    Dyson {
        /// Initial central density.
        rho_c0: f64,
        /// Initial semi-axes (dim of them).
        semi_axes: Vec<f64>,
    },
}

impl Shape {
    /// Whether `x` (dim components) lies inside.
    pub fn contains(&self, x: &[f64]) -> bool {
        match self {
            Shape::Box { min, max } => x.iter().zip(min).zip(max).all(|((v, a), b)| v >= a && v < b),
            Shape::Ball { center, radius } => {
                x.iter().zip(center).map(|(v, c)| (v - c) * (v - c)).sum::<f64>() < radius * radius
            }
            Shape::Ellipsoid { center, semi_axes } => {
                x.iter().zip(center).zip(semi_axes).map(|((v, c), a)| ((v - c) / a).powi(2)).sum::<f64>() < 1.0
            }
        }
    }
    /// Volume (length, area or volume by dimension).
    pub fn volume(&self, dim: usize) -> f64 {
        match self {
            Shape::Box { min, max } => min.iter().zip(max).map(|(a, b)| b - a).product(),
            Shape::Ball { radius, .. } => unit_ball_volume(dim) * radius.powi(dim as i32),
            Shape::Ellipsoid { semi_axes, .. } => unit_ball_volume(dim) * semi_axes.iter().product::<f64>(),
        }
    }
    /// Axis-aligned bounding box (lower, upper).
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        match self {
            Shape::Box { min, max } => (min.clone(), max.clone()),
            Shape::Ball { center, radius } => {
                (center.iter().map(|c| c - radius).collect(), center.iter().map(|c| c + radius).collect())
            }
            Shape::Ellipsoid { center, semi_axes } => (
                center.iter().zip(semi_axes).map(|(c, a)| c - a).collect(),
                center.iter().zip(semi_axes).map(|(c, a)| c + a).collect(),
            ),
        }
    }
    /// The shape's centre.
    pub fn center(&self) -> Vec<f64> {
        match self {
            Shape::Box { min, max } => min.iter().zip(max).map(|(a, b)| 0.5 * (a + b)).collect(),
            Shape::Ball { center, .. } | Shape::Ellipsoid { center, .. } => center.clone(),
        }
    }
}

/// Bytes of memory one particle needs, neighbour lists included (measured order of magnitude
/// in 3D with about 58 neighbours; used to refuse runs that cannot fit).
pub const BYTES_PER_PARTICLE: u64 = 1500;

/// Memory the machine can give us, from /proc/meminfo (8 GiB if unknown).
pub fn available_memory_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse::<u64>().ok()))
        })
        .map(|kib| kib * 1024)
        .unwrap_or(8 << 30)
}

impl Scene {
    /// Parses a scene from TOML text; errors carry line and column.
    pub fn from_toml(text: &str, origin: &str) -> Result<Scene> {
        let scene: Scene =
            toml::from_str(text).map_err(|e| Error::input(format!("{origin}: {}", one_line(&e.to_string()))))?;
        scene.validate()?;
        Ok(scene)
    }

    /// The scene as a TOML document that parses back to the identical scene.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).unwrap_or_else(|e| format!("# could not serialise scene: {e}\n"));
        let mut out = String::new();
        if !self.description.is_empty() {
            out.push_str(&format!("# {}\n", self.description));
        }
        out.push_str("# blastwave scene file: edit and run with `blastwave run FILE.toml`.\n");
        out.push_str(&body);
        out
    }

    /// hfact, defaulting to the kernel's.
    pub fn hfact(&self) -> f64 {
        self.physics.hfact()
    }

    /// Estimated particle count (exact for random layouts, to a few percent for lattices),
    /// computed without generating anything.
    pub fn estimated_particles(&self) -> f64 {
        self.regions
            .iter()
            .map(|r| match r.layout {
                Layout::Lattice { spacing } | Layout::Glass { spacing } => {
                    r.shape.volume(self.dim) / spacing.powi(self.dim as i32)
                }
                Layout::Random { count } => count as f64,
            })
            .sum()
    }

    /// The scene rescaled to about `n` particles (lattices round to whole rows).
    pub fn with_particles(&self, n: u64) -> Result<Scene> {
        if n == 0 {
            return Err(Error::input("--particles: must be at least 1"));
        }
        let ratio = n as f64 / self.estimated_particles().max(1.0);
        let mut s = self.clone();
        for r in &mut s.regions {
            r.layout = match r.layout {
                Layout::Lattice { spacing } => {
                    Layout::Lattice { spacing: spacing * ratio.powf(-1.0 / self.dim as f64) }
                }
                Layout::Glass { spacing } => Layout::Glass { spacing: spacing * ratio.powf(-1.0 / self.dim as f64) },
                Layout::Random { count } => Layout::Random { count: ((count as f64 * ratio).round() as u64).max(1) },
            };
        }
        if s.growth.is_some() {
            growth::round_lattice(&mut s);
        }
        s.validate()?;
        Ok(s)
    }

    /// Checks every field; the error names the first bad one (its TOML path).
    pub fn validate(&self) -> Result<()> {
        self.check().map_err(|e| Error::input(format!("scene '{}': {e}", self.name)))?;
        let n = self.estimated_particles();
        let limit = available_memory_bytes() / BYTES_PER_PARTICLE;
        if !n.is_finite() || n > limit as f64 {
            return Err(Error::input(format!(
                "scene '{}': about {n:.3e} particles would need {:.1} GiB, more than the {:.1} GiB available",
                self.name,
                n * BYTES_PER_PARTICLE as f64 / (1u64 << 30) as f64,
                (limit * BYTES_PER_PARTICLE) as f64 / (1u64 << 30) as f64
            )));
        }
        Ok(())
    }

    /// The checks of [`Scene::validate`], each type checking itself.
    fn check(&self) -> Checked {
        check(!self.name.trim().is_empty() && !self.name.contains('/'), "name", || {
            "must be non-empty and contain no '/'".to_string()
        })?;
        check((1..=3).contains(&self.dim), "dim", || format!("must be 1, 2 or 3 (got {})", self.dim))?;
        check(positive(self.t_end), "t_end", || format!("must be positive and finite (got {})", self.t_end))?;
        self.physics.validate().map_err(|e| e.within("physics"))?;
        self.physics.stepping.validate(self.t_end).map_err(|e| e.within("physics.stepping"))?;
        check_neighbour_number(&self.physics, self.dim).map_err(|e| e.within("physics"))?;
        let eos = &self.physics.eos;
        if let Some(b) = &self.blast {
            b.validate(self.dim, eos).map_err(|e| e.within("blast"))?;
        }
        check(!self.regions.is_empty(), "region", || {
            "list is empty: a scene needs at least one [[region]]".to_string()
        })?;
        for (k, r) in self.regions.iter().enumerate() {
            r.validate(self.dim, eos).map_err(|e| e.within(&format!("region[{k}]")))?;
        }
        if let Some(x) = &self.exact {
            x.validate(self.dim, eos).map_err(|e| e.within("exact"))?;
        }
        if let Some(u) = &self.units {
            u.validate().map_err(|e| e.within("units"))?;
        }
        if let Some(m) = self.blast.as_ref().and_then(|b| b.measured) {
            let (length, time) = m.units();
            check(self.units.as_ref().is_some_and(|u| u.length == length && u.time == time), "blast.measured", || {
                format!(
                    "is in {length} and {time}: the scene needs [units] with length = \"{length}\" and time = \"{time}\""
                )
            })?;
        }
        check(self.estimated_particles() >= 0.5, "region", || {
            "layouts give no particles (spacing larger than the shapes?)".to_string()
        })?;
        self.check_boundary().map_err(|e| e.within("boundary"))?;
        if let Some(g) = &self.growth {
            g.validate(self).map_err(|e| e.within("growth"))?;
        }
        Ok(())
    }

    /// The periodic box (lower and upper corners, dim components each), if the boundary is
    /// periodic: the one given, or the regions' bounding box.
    pub fn periodic_box(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let Boundary::Periodic { lo, hi } = &self.boundary else { return None };
        if !lo.is_empty() || !hi.is_empty() {
            return Some((lo.clone(), hi.clone()));
        }
        let mut b = (vec![f64::INFINITY; self.dim], vec![f64::NEG_INFINITY; self.dim]);
        for r in &self.regions {
            let (a, z) = r.shape.bounds();
            for k in 0..self.dim.min(a.len()).min(z.len()) {
                b.0[k] = b.0[k].min(a[k]);
                b.1[k] = b.1[k].max(z[k]);
            }
        }
        Some(b)
    }

    /// The domain of the run in dimension `V::DIM`: free space, or the periodic box.
    pub fn domain<V: crate::space::Vector>(&self) -> crate::domain::Domain<V> {
        match self.periodic_box() {
            None => crate::domain::Domain::Free,
            Some((lo, hi)) => {
                crate::domain::Domain::Periodic(crate::domain::PeriodicBox::new(V::from_slice(&lo), V::from_slice(&hi)))
            }
        }
    }

    /// The checks of a periodic box: finite, hi > lo, every region (so every particle) and the
    /// blast inside it, and at least [`PERIODIC_MIN_SUPPORTS`] initial supports wide
    /// ([`PERIODIC_BLAST_MIN_SUPPORTS`] with a blast in a box that does not grow).
    fn check_boundary(&self) -> Checked {
        let Some((lo, hi)) = self.periodic_box() else { return Ok(()) };
        let Boundary::Periodic { lo: given_lo, hi: given_hi } = &self.boundary else { return Ok(()) };
        check(given_lo.is_empty() == given_hi.is_empty(), "", || {
            "needs both lo and hi (or neither: the regions' bounding box)".to_string()
        })?;
        check_vector("lo", &lo, self.dim)?;
        check_vector("hi", &hi, self.dim)?;
        check(lo.iter().zip(&hi).all(|(a, b)| b > a), "", || {
            format!("must have hi > lo in every component (lo {lo:?}, hi {hi:?})")
        })?;
        for (k, r) in self.regions.iter().enumerate() {
            let (a, z) = r.shape.bounds();
            check(a.iter().zip(&lo).all(|(a, l)| a >= l) && z.iter().zip(&hi).all(|(z, h)| z <= h), "", || {
                format!(
                    "region[{k}] (bounds {a:?} to {z:?}) is not inside the periodic box {lo:?} to {hi:?}: every particle must start in it"
                )
            })?;
        }
        if let Some(b) = &self.blast {
            check(b.center.iter().zip(&lo).zip(&hi).all(|((c, l), h)| c >= l && c < h), "", || {
                format!("blast.center {:?} is not inside the periodic box {lo:?} to {hi:?}", b.center)
            })?;
        }
        // the initial support: SUPPORT hfact (m / rho)^(1/d), m / rho the volume of a particle
        let (support, _) = kernel_support(self.physics.kernel);
        let widest = self
            .regions
            .iter()
            .map(|r| {
                let cell = match r.layout {
                    Layout::Lattice { spacing } | Layout::Glass { spacing } => spacing,
                    Layout::Random { count } => (r.shape.volume(self.dim) / count as f64).powf(1.0 / self.dim as f64),
                };
                support * self.hfact() * cell
            })
            .fold(0.0, f64::max);
        let shortest = lo.iter().zip(&hi).map(|(a, b)| b - a).fold(f64::INFINITY, f64::min);
        check(shortest >= PERIODIC_MIN_SUPPORTS * widest, "", || {
            format!(
                "is too small for its particles: its shortest edge {shortest:.4e} is less than {PERIODIC_MIN_SUPPORTS} kernel supports ({widest:.4e} each at the start): a group's search would meet two copies of one neighbour"
            )
        })?;
        if let Some(side) = self.blast_box_side() {
            check(shortest >= PERIODIC_BLAST_MIN_SUPPORTS * widest, "", || {
                let d = self.dim as i32;
                format!(
                    "is too small for a blast in it: its shortest edge {shortest:.4e} is less than {PERIODIC_BLAST_MIN_SUPPORTS} kernel supports ({widest:.4e} each at the start), and a blast empties its core, whose smoothing lengths grow until a search would reach half the box (at least {side} lattice spacings a side: {side}^{d} = {} particles for a lattice filling the box); use more particles, or a free box (--set boundary.kind=free)",
                    side.pow(d as u32)
                )
            })?;
        }
        Ok(())
    }

    /// Lattice spacings a side that a fixed periodic box with a blast in it needs:
    /// [`PERIODIC_BLAST_MIN_SUPPORTS`] initial supports at this scene's kernel and hfact (18 at
    /// M4 and hfact 1.2); `None` for any other scene (free space, no blast, a growing box).
    pub fn blast_box_side(&self) -> Option<u64> {
        let fixed_box = self.periodic_box().is_some() && self.growth.is_none();
        let (support, _) = kernel_support(self.physics.kernel);
        (fixed_box && self.blast.is_some())
            .then(|| (PERIODIC_BLAST_MIN_SUPPORTS * support * self.hfact()).ceil() as u64)
    }
}

/// A region's extent in each axis must be at least this fraction of its coordinates: its
/// particles are then at least about 1e-9 of their positions apart, far above the 1.1e-16 of
/// double precision (so the forces between them stay resolved).
pub const MIN_RELATIVE_EXTENT: f64 = 1e-6;

/// Fewest neighbours a particle may have inside its kernel support: with fewer, the density sum
/// is little more than the self term and h cannot settle (hfact = 1e-6 in 2D crawls at dt ~ 1e-12).
/// 3 allows 1D down to hfact 0.75 (the default 1.2 gives 4.8).
pub const MIN_NEIGHBOURS: f64 = 3.0;

/// Most neighbours a particle may have: every pair loop costs this many interactions a particle,
/// and beyond about a thousand the run gains nothing for its cost (the presets use 5 to 110).
pub const MAX_NEIGHBOURS: f64 = 1000.0;

/// Support radius of `kernel` in units of h, and its name.
pub fn kernel_support(kernel: crate::kernel::KernelKind) -> (f64, &'static str) {
    use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2, WendlandC4};
    match kernel {
        KernelKind::M4 => (CubicSpline::SUPPORT, CubicSpline::NAME),
        KernelKind::WendlandC2 => (WendlandC2::SUPPORT, WendlandC2::NAME),
        KernelKind::WendlandC4 => (WendlandC4::SUPPORT, WendlandC4::NAME),
    }
}

/// The neighbour number of `physics` in `dim` dimensions: the particles of a uniform gas inside
/// one kernel support, N = V_d (support hfact)^d (V_d the volume of the unit ball), since h =
/// hfact (m / rho)^(1/d) and each particle occupies m / rho. M4 at hfact 1.2: 4.8 in 1D, 18.1 in
/// 2D, 57.9 in 3D (Price 2012, section 2.4).
pub fn neighbour_number(physics: &Physics, dim: usize) -> f64 {
    unit_ball_volume(dim) * (kernel_support(physics.kernel).0 * physics.hfact()).powi(dim as i32)
}

/// Checks that hfact gives [`MIN_NEIGHBOURS`] to [`MAX_NEIGHBOURS`] neighbours for the kernel and
/// the dimension; the message gives the neighbour number and the range of hfact allowed.
fn check_neighbour_number(physics: &Physics, dim: usize) -> Checked {
    let n = neighbour_number(physics, dim);
    check((MIN_NEIGHBOURS..=MAX_NEIGHBOURS).contains(&n), "hfact", || {
        let (support, kernel) = kernel_support(physics.kernel);
        let hfact_for = |n: f64| (n / unit_ball_volume(dim)).powf(1.0 / dim as f64) / support;
        format!(
            "= {} gives {} neighbours for the {} kernel in {dim}D (N = {:.4} x ({support} hfact)^{dim}); it must give {MIN_NEIGHBOURS} to {MAX_NEIGHBOURS} (hfact {:.3} to {:.3})",
            physics.hfact(),
            readable(n),
            kernel,
            unit_ball_volume(dim),
            hfact_for(MIN_NEIGHBOURS),
            hfact_for(MAX_NEIGHBOURS),
        )
    })
}

/// `x` with one decimal where that is readable, else in scientific notation.
fn readable(x: f64) -> String {
    if (0.01..1e5).contains(&x.abs()) { format!("{x:.1}") } else { format!("{x:.2e}") }
}

/// Checks that `v` has `dim` finite components.
fn check_vector(field: &str, v: &[f64], dim: usize) -> Checked {
    check(v.len() == dim, field, || format!("must have {dim} components (got {})", v.len()))?;
    check(v.iter().all(|x| x.is_finite()), field, || "must be finite".to_string())
}

impl Blast {
    /// Checks the blast of a `dim`-dimensional scene of EOS `eos`.
    pub fn validate(&self, dim: usize, eos: &Eos) -> Checked {
        check(eos.has_energy(), "", || "needs an ideal-gas EOS (it deposits internal energy)".to_string())?;
        check(positive(self.energy), "energy", || format!("must be positive and finite (got {})", self.energy))?;
        check(self.center.len() == dim && self.center.iter().all(|c| c.is_finite()), "center", || {
            format!("must have {dim} finite components")
        })?;
        if let Some(w) = self.width {
            check(positive(w) && w <= MAX_BLAST_WIDTH, "width", || {
                format!("must be in (0, {MAX_BLAST_WIDTH}] central smoothing lengths (got {w})")
            })?;
        }
        Ok(())
    }

    /// The deposit kernel's h in units of the central particle's h.
    pub fn width(&self) -> f64 {
        self.width.unwrap_or(1.0)
    }
}

/// Widest blast deposit, in central smoothing lengths (wider is no longer a point blast).
pub const MAX_BLAST_WIDTH: f64 = 20.0;

impl Shape {
    /// Checks the shape's components and extents in `dim` dimensions.
    pub fn validate(&self, dim: usize) -> Checked {
        self.validate_components(dim)?;
        let (lo, hi) = self.bounds();
        check(lo.iter().chain(&hi).all(|x| x.is_finite()), "", || "must lie within finite coordinates".to_string())?;
        // 300 particles across an extent must be told apart in double precision (a region
        // centred at 1e300 has every particle at the same place and sampling panics)
        check(lo.iter().zip(&hi).all(|(a, b)| b - a >= MIN_RELATIVE_EXTENT * a.abs().max(b.abs())), "", || {
            format!(
                "is too small for its distance from the origin: its extent in some axis is below {MIN_RELATIVE_EXTENT:e} of its coordinates (bounds {lo:?} to {hi:?}), so its particles cannot be placed apart in double precision; move it nearer the origin"
            )
        })
    }

    fn validate_components(&self, dim: usize) -> Checked {
        match self {
            Shape::Box { min, max } => {
                check_vector("min", min, dim)?;
                check_vector("max", max, dim)?;
                check(min.iter().zip(max).all(|(a, b)| b > a), "", || {
                    "must have max > min in every component".to_string()
                })
            }
            Shape::Ball { center, radius } => {
                check_vector("center", center, dim)?;
                check(positive(*radius), "radius", || format!("must be positive and finite (got {radius})"))
            }
            Shape::Ellipsoid { center, semi_axes } => {
                check_vector("center", center, dim)?;
                check_vector("semi_axes", semi_axes, dim)?;
                check(semi_axes.iter().all(|a| *a > 0.0), "semi_axes", || "must be positive".to_string())
            }
        }
    }
}

impl Layout {
    /// Checks the layout's spacing or count.
    pub fn validate(&self) -> Checked {
        match *self {
            Layout::Lattice { spacing } => {
                check(positive(spacing), "spacing", || format!("must be positive and finite (got {spacing})"))
            }
            Layout::Random { count } => check(count > 0, "count", || "must be at least 1".to_string()),
            Layout::Glass { spacing } => {
                check(positive(spacing), "spacing", || format!("must be positive and finite (got {spacing})"))
            }
        }
    }
}

impl Region {
    /// Checks the region of a `dim`-dimensional scene of EOS `eos`.
    pub fn validate(&self, dim: usize, eos: &Eos) -> Checked {
        self.shape.validate(dim).map_err(|e| e.within("shape"))?;
        self.layout.validate().map_err(|e| e.within("layout"))?;
        check(positive(self.density), "density", || format!("must be positive and finite (got {})", self.density))?;
        if !self.velocity.is_empty() {
            check_vector("velocity", &self.velocity, dim)?;
        }
        if let Some(RadialProfile::Polytrope { index }) = self.profile {
            check(matches!(self.shape, Shape::Ball { .. } | Shape::Ellipsoid { .. }), "profile", || {
                "needs a ball or ellipsoid shape".to_string()
            })?;
            check(positive(index), "profile.index", || format!("must be positive and finite (got {index})"))?;
        }
        match (eos.has_energy(), self.pressure) {
            (true, None) => Err(Invalid::new("pressure", "is required for an ideal gas")),
            (true, Some(p)) if !(p.is_finite() && p >= 0.0) => {
                Err(Invalid::new("pressure", format!("must be finite and >= 0 (got {p})")))
            }
            (false, Some(_)) => Err(Invalid::new("pressure", "only applies to an ideal gas (P follows from the EOS)")),
            _ => Ok(()),
        }
    }
}

impl ExactSpec {
    /// Checks that the solution applies to a `dim`-dimensional scene of EOS `eos`.
    pub fn validate(&self, dim: usize, eos: &Eos) -> Checked {
        let barotropic = matches!(eos, Eos::Barotropic { .. });
        match *self {
            ExactSpec::GasBall { rho_c0, r0 } => {
                check(positive(rho_c0) && positive(r0), "", || "gas-ball needs positive rho_c0 and r0".to_string())?;
                check(barotropic, "", || "this exact solution needs a barotropic EOS".to_string())
            }
            ExactSpec::PlanarRelease { rho0, x0 } => {
                check(barotropic, "", || "this exact solution needs a barotropic EOS".to_string())?;
                check(positive(rho0) && x0.is_finite(), "", || {
                    "planar-release needs positive rho0 and finite x0".to_string()
                })
            }
            ExactSpec::Riemann { .. } => {
                check(eos.has_energy(), "", || "this exact solution needs an ideal-gas EOS".to_string())?;
                check(dim == 1, "", || "a Riemann problem needs dim = 1".to_string())
            }
            ExactSpec::Sedov { energy, rho0 } => {
                check(eos.has_energy(), "", || "this exact solution needs an ideal-gas EOS".to_string())?;
                check(positive(energy) && positive(rho0), "", || "sedov needs positive energy and rho0".to_string())
            }
            ExactSpec::Dyson { rho_c0, ref semi_axes } => {
                check(barotropic, "", || "this exact solution needs a barotropic EOS".to_string())?;
                check(positive(rho_c0), "rho_c0", || format!("must be positive and finite (got {rho_c0})"))?;
                check_vector("semi_axes", semi_axes, dim)?;
                check(semi_axes.iter().all(|a| *a > 0.0), "semi_axes", || "must be positive".to_string())
            }
        }
    }
}

/// Collapses a multi-line parser message (toml prints a source excerpt) into one line:
/// "TOML parse error at line L, column C: <what>".
fn one_line(s: &str) -> String {
    let mut parts =
        s.lines().map(str::trim).filter(|l| !l.is_empty() && !l.contains('|') && !l.chars().all(|c| c == '^'));
    let first = parts.next().unwrap_or("").to_string();
    let rest: Vec<&str> = parts.collect();
    if rest.is_empty() { first } else { format!("{first}: {}", rest.join("; ")) }
}
