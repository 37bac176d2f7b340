//! Scene descriptions: what a run simulates (dimension, particle regions, physics, end time).
//! A scene is a TOML file or a built-in preset; unknown keys are errors, and
//! [`Scene::validate`] refuses bad values with a message naming the field.

pub mod generate;
pub mod presets;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::kernel::KernelKind;
use crate::physics::{Eos, ForceForm, HMethod, Physics, Switch, Viscosity};
use crate::space::unit_ball_volume;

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
    pub physics: PhysicsSpec,
    /// Particle regions; where regions overlap, the later one wins.
    #[serde(rename = "region")]
    pub regions: Vec<Region>,
    /// Energy deposited at a point (a Sedov blast), ideal gas only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blast: Option<Blast>,
    /// The exact solution this scene is compared with, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact: Option<ExactSpec>,
}

/// A point blast: `energy` added as internal energy to the particles around `center`, weighted
/// by the kernel W(|r - center|, h) with the h of the particle nearest the centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blast {
    /// Energy deposited.
    pub energy: f64,
    /// Where (dim components).
    pub center: Vec<f64>,
}

/// The physics block of a scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    /// Equation of state.
    pub eos: Eos,
    /// Smoothing kernel.
    #[serde(default)]
    pub kernel: KernelKind,
    /// h = hfact (m/rho)^(1/d); default from the kernel (1.2 for M4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hfact: Option<f64>,
    /// Artificial viscosity.
    #[serde(default = "default_viscosity")]
    pub viscosity: Viscosity,
    /// How h is found.
    #[serde(default)]
    pub h_method: HMethod,
    /// Form of the pressure force (`grad-h` or the original `symmetric`).
    #[serde(default)]
    pub force: ForceForm,
    /// Time integrator.
    #[serde(default)]
    pub integrator: Integrator,
    /// Courant factor C_cfl in dt = C_cfl h / v_sig (dimensionless).
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Force factor C_force in dt = C_force sqrt(h / |a|) (dimensionless).
    #[serde(default = "default_force_factor")]
    pub force_factor: f64,
    /// Energy factor C_u in dt = C_u u / |du/dt| for cooling particles (ideal gas; dimensionless).
    #[serde(default = "default_energy_factor")]
    pub energy_factor: f64,
    /// Artificial conductivity alpha_u (Price 2008; ideal gas only, 0 = off; dimensionless).
    #[serde(default)]
    pub conductivity: f64,
}

fn default_viscosity() -> Viscosity {
    Viscosity::MonaghanGingold { alpha: 1.0, beta: 2.0 }
}
fn default_cfl() -> f64 {
    0.3
}
fn default_force_factor() -> f64 {
    0.25
}
fn default_energy_factor() -> f64 {
    0.3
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

    /// The physics the solver runs, with defaults resolved.
    pub fn physics(&self) -> Physics {
        Physics {
            eos: self.physics.eos,
            hfact: self.hfact(),
            viscosity: self.physics.viscosity,
            h_method: self.physics.h_method,
            force: self.physics.force,
            conductivity: if self.physics.eos.has_energy() { self.physics.conductivity } else { 0.0 },
        }
    }

    /// hfact, defaulting to the kernel's.
    pub fn hfact(&self) -> f64 {
        self.physics.hfact.unwrap_or_else(|| self.physics.kernel.default_hfact())
    }

    /// Estimated particle count (exact for random layouts, to a few percent for lattices),
    /// computed without generating anything.
    pub fn estimated_particles(&self) -> f64 {
        self.regions
            .iter()
            .map(|r| match r.layout {
                Layout::Lattice { spacing } => r.shape.volume(self.dim) / spacing.powi(self.dim as i32),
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
                Layout::Random { count } => Layout::Random { count: ((count as f64 * ratio).round() as u64).max(1) },
            };
        }
        s.validate()?;
        Ok(s)
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, why: &str| Err(Error::input(format!("scene '{}': {field} {why}", self.name)));
        let pos_finite = |x: f64| x.is_finite() && x > 0.0;
        if self.name.trim().is_empty() || self.name.contains('/') {
            return bad("name", "must be non-empty and contain no '/'");
        }
        if !(1..=3).contains(&self.dim) {
            return bad("dim", &format!("must be 1, 2 or 3 (got {})", self.dim));
        }
        if !pos_finite(self.t_end) {
            return bad("t_end", &format!("must be positive and finite (got {})", self.t_end));
        }
        let ph = &self.physics;
        match ph.eos {
            Eos::Barotropic { k, gamma } => {
                if !pos_finite(k) {
                    return bad("physics.eos.k", &format!("must be positive and finite (got {k})"));
                }
                if !(gamma.is_finite() && gamma > 1.0) {
                    return bad("physics.eos.gamma", &format!("must be > 1 for a polytrope (got {gamma})"));
                }
            }
            Eos::IdealGas { gamma } => {
                if !(gamma.is_finite() && gamma > 1.0) {
                    return bad("physics.eos.gamma", &format!("must be > 1 (got {gamma})"));
                }
            }
            Eos::Isothermal { sound_speed } => {
                if !pos_finite(sound_speed) {
                    return bad("physics.eos.sound_speed", &format!("must be positive and finite (got {sound_speed})"));
                }
            }
        }
        if let Some(hf) = ph.hfact
            && !(pos_finite(hf) && hf < 10.0)
        {
            return bad("physics.hfact", &format!("must be in (0, 10) (got {hf})"));
        }
        if !(pos_finite(ph.cfl) && ph.cfl <= 1.0) {
            return bad("physics.cfl", &format!("must be in (0, 1] (got {})", ph.cfl));
        }
        if !pos_finite(ph.force_factor) {
            return bad("physics.force_factor", &format!("must be positive and finite (got {})", ph.force_factor));
        }
        if let Viscosity::MonaghanGingold { alpha, beta } = ph.viscosity
            && !(alpha.is_finite() && alpha >= 0.0 && beta.is_finite() && beta >= 0.0)
        {
            return bad("physics.viscosity", &format!("alpha and beta must be finite and >= 0 (got {alpha}, {beta})"));
        }
        match ph.h_method {
            HMethod::Evolve { relaxation, .. } => {
                if !(relaxation.is_finite() && (0.0..=1.0).contains(&relaxation)) {
                    return bad("physics.h_method.relaxation", &format!("must be in [0, 1] (got {relaxation})"));
                }
            }
            HMethod::NewtonRaphson { tolerance } => {
                if !(tolerance.is_finite() && tolerance > 0.0 && tolerance <= 0.1) {
                    return bad("physics.h_method.tolerance", &format!("must be in (0, 0.1] (got {tolerance})"));
                }
            }
        }
        if let Viscosity::SignalVelocity { alpha, beta, switch, .. } = ph.viscosity {
            if !(alpha.is_finite() && alpha >= 0.0 && beta.is_finite() && beta >= 0.0) {
                return bad(
                    "physics.viscosity",
                    &format!("alpha and beta must be finite and >= 0 (got {alpha}, {beta})"),
                );
            }
            if let Switch::MorrisMonaghan1997 { alpha_min, alpha_max, decay }
            | Switch::CullenDehnen2010 { alpha_min, alpha_max, decay } = switch
                && !(alpha_min >= 0.0 && alpha_max >= alpha_min && alpha_max.is_finite() && pos_finite(decay))
            {
                return bad("physics.viscosity.switch", "needs 0 <= alpha_min <= alpha_max and decay > 0");
            }
        }
        if !(ph.conductivity.is_finite() && ph.conductivity >= 0.0) {
            return bad("physics.conductivity", &format!("must be finite and >= 0 (got {})", ph.conductivity));
        }
        if !pos_finite(ph.energy_factor) {
            return bad("physics.energy_factor", &format!("must be positive and finite (got {})", ph.energy_factor));
        }
        if let Some(b) = &self.blast {
            if !ph.eos.has_energy() {
                return bad("blast", "needs an ideal-gas EOS (it deposits internal energy)");
            }
            if !pos_finite(b.energy) {
                return bad("blast.energy", &format!("must be positive and finite (got {})", b.energy));
            }
            if b.center.len() != self.dim || b.center.iter().any(|c| !c.is_finite()) {
                return bad("blast.center", &format!("must have {} finite components", self.dim));
            }
        }
        if self.regions.is_empty() {
            return bad("region", "list is empty: a scene needs at least one [[region]]");
        }
        for (k, r) in self.regions.iter().enumerate() {
            let f = |name: &str| format!("region[{k}].{name}");
            let check_vec = |name: &str, v: &[f64]| -> Result<()> {
                if v.len() != self.dim {
                    return Err(Error::input(format!(
                        "scene '{}': {} must have {} components (got {})",
                        self.name,
                        f(name),
                        self.dim,
                        v.len()
                    )));
                }
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(Error::input(format!("scene '{}': {} must be finite", self.name, f(name))));
                }
                Ok(())
            };
            match &r.shape {
                Shape::Box { min, max } => {
                    check_vec("shape.min", min)?;
                    check_vec("shape.max", max)?;
                    if min.iter().zip(max).any(|(a, b)| b <= a) {
                        return bad(&f("shape"), "must have max > min in every component");
                    }
                }
                Shape::Ball { center, radius } => {
                    check_vec("shape.center", center)?;
                    if !pos_finite(*radius) {
                        return bad(&f("shape.radius"), &format!("must be positive and finite (got {radius})"));
                    }
                }
                Shape::Ellipsoid { center, semi_axes } => {
                    check_vec("shape.center", center)?;
                    check_vec("shape.semi_axes", semi_axes)?;
                    if semi_axes.iter().any(|a| *a <= 0.0) {
                        return bad(&f("shape.semi_axes"), "must be positive");
                    }
                }
            }
            match r.layout {
                Layout::Lattice { spacing } => {
                    if !pos_finite(spacing) {
                        return bad(&f("layout.spacing"), &format!("must be positive and finite (got {spacing})"));
                    }
                }
                Layout::Random { count } => {
                    if count == 0 {
                        return bad(&f("layout.count"), "must be at least 1");
                    }
                }
            }
            if !pos_finite(r.density) {
                return bad(&f("density"), &format!("must be positive and finite (got {})", r.density));
            }
            if !r.velocity.is_empty() {
                check_vec("velocity", &r.velocity)?;
            }
            if let Some(RadialProfile::Polytrope { index }) = r.profile {
                if !matches!(r.shape, Shape::Ball { .. } | Shape::Ellipsoid { .. }) {
                    return bad(&f("profile"), "needs a ball or ellipsoid shape");
                }
                if !pos_finite(index) {
                    return bad(&f("profile.index"), &format!("must be positive and finite (got {index})"));
                }
            }
            match (ph.eos.has_energy(), r.pressure) {
                (true, None) => return bad(&f("pressure"), "is required for an ideal gas"),
                (true, Some(p)) if !(p.is_finite() && p >= 0.0) => {
                    return bad(&f("pressure"), &format!("must be finite and >= 0 (got {p})"));
                }
                (false, Some(_)) => {
                    return bad(&f("pressure"), "only applies to an ideal gas (P follows from the EOS)");
                }
                _ => {}
            }
        }
        match &self.exact {
            Some(ExactSpec::GasBall { rho_c0, r0 }) if !(pos_finite(*rho_c0) && pos_finite(*r0)) => {
                return bad("exact", "gas-ball needs positive rho_c0 and r0");
            }
            Some(ExactSpec::GasBall { .. } | ExactSpec::PlanarRelease { .. })
                if !matches!(ph.eos, Eos::Barotropic { .. }) =>
            {
                return bad("exact", "this exact solution needs a barotropic EOS");
            }
            Some(ExactSpec::PlanarRelease { rho0, x0 }) if !(pos_finite(*rho0) && x0.is_finite()) => {
                return bad("exact", "planar-release needs positive rho0 and finite x0");
            }
            Some(ExactSpec::Riemann { .. } | ExactSpec::Sedov { .. }) if !ph.eos.has_energy() => {
                return bad("exact", "this exact solution needs an ideal-gas EOS");
            }
            Some(ExactSpec::Riemann { .. }) if self.dim != 1 => {
                return bad("exact", "a Riemann problem needs dim = 1");
            }
            Some(ExactSpec::Sedov { energy, rho0 }) if !(pos_finite(*energy) && pos_finite(*rho0)) => {
                return bad("exact", "sedov needs positive energy and rho0");
            }
            _ => {}
        }
        let n = self.estimated_particles();
        if n < 0.5 {
            return bad("region", "layouts give no particles (spacing larger than the shapes?)");
        }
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
