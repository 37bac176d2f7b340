//! Built-in scenes. Their names and the parameters of those with exact solutions are a contract
//! (DESIGN 4 and 6): checks outside the project rely on them.

use super::{Blast, ExactSpec, Layout, MeasuredRadii, RadialProfile, Region, Scene, Shape, Units};
use crate::kernel::KernelKind;
use crate::physics::schemes::{modern, original};
use crate::physics::{Eos, Integrator, Physics, SchemeSpec, Stepping, Switch, Viscosity};

/// Every preset: (name, one-line description).
pub const PRESETS: &[(&str, &str)] = &[
    ("square-2d", "random square cloud of 300 particles released from rest (the original study)"),
    ("square-2d-dense", "the square cloud at 4x the density: same mass in a square of half the side"),
    ("square-2d-massive", "the square cloud with 4x the mass: same particles, each 4x heavier"),
    ("asymmetric-2d", "an elongated cloud with a dense off-centre knot: it explodes lopsided"),
    ("cloud-3d", "a uniform ball of gas released into vacuum in 3D"),
    ("gas-ball-1d", "polytropic slab expanding homologously into vacuum; exact solution known"),
    ("gas-ball-2d", "polytropic disc expanding homologously into vacuum; exact solution known"),
    ("gas-ball-3d", "polytropic ball expanding homologously into vacuum; exact R(1) = 2"),
    ("vacuum-1d", "planar release of uniform gas into vacuum: a rarefaction fan with an exact solution"),
    ("sod-1d", "Sod's shock tube (ideal gas): shock, contact and rarefaction against the exact Riemann solution"),
    ("sedov-2d", "Sedov–Taylor blast in 2D: energy 1 at the centre of a uniform gas; exact self-similar solution"),
    ("sedov-3d", "Sedov–Taylor blast in 3D on a 32^3 lattice in a periodic box; exact shock radius 0.4585 at t = 0.1"),
    (
        "gas-ellipse-2d",
        "Dyson's exact asymmetric explosion: a polytropic ellipse (1 x 0.5) that ends elongated the other way",
    ),
    (
        "gas-ellipsoid-3d",
        "Dyson's exact asymmetric explosion in 3D: a polytropic ellipsoid with semi-axes 1, 0.75, 0.5",
    ),
    (
        "sedov-3d-glass",
        "Sedov–Taylor blast in 3D on a relaxed 32^3 glass in a free unit box (the peers' Sedov initial conditions)",
    ),
    ("trinity-3d", "the 1945 Trinity test in SI units: 20 kt in air, against Taylor's measured fireball radii"),
];

/// The preset run when none is named.
pub const DEFAULT_PRESET: &str = "asymmetric-2d";

/// Polytrope of the contract scenes: gamma = 5/3, K = 0.6, so c0 = 1 at rho = 1.
const GAMMA: f64 = 5.0 / 3.0;
const K: f64 = 0.6;

/// The physics of the seed presets: a polytrope, M4, the original method's evolved h and
/// Monaghan–Gingold viscosity with the grad-h force (`original-grad-h`), the original leapfrog.
fn seed_physics() -> Physics {
    Physics {
        eos: Eos::Barotropic { k: K, gamma: GAMMA },
        kernel: KernelKind::M4,
        hfact: Some(1.2),
        integrator: Integrator::Leapfrog,
        cfl: 0.3,
        force_factor: 0.25,
        energy_factor: 0.3,
        scheme: SchemeSpec::OriginalGradH(original::Params {
            viscosity: Viscosity::MonaghanGingold { alpha: 1.0, beta: 2.0 },
            relaxation: 0.05,
            reset_every: 0,
        }),
        stepping: Stepping::Global,
    }
}

/// The modern scheme (Phantom-like): ideal gas with the energy equation, Newton–Raphson h with
/// grad-h terms, signal-velocity viscosity with the Cullen–Dehnen switch, artificial
/// conductivity `conductivity`, kick–drift–kick.
pub fn modern_physics(gamma: f64, conductivity: f64) -> Physics {
    Physics {
        eos: Eos::IdealGas { gamma },
        kernel: KernelKind::M4,
        hfact: Some(1.2),
        integrator: Integrator::Kdk,
        cfl: 0.3,
        force_factor: 0.25,
        energy_factor: 0.3,
        scheme: SchemeSpec::Modern(modern::Params {
            viscosity: Viscosity::SignalVelocity {
                alpha: 1.0,
                beta: 2.0,
                switch: Switch::CullenDehnen2010 { alpha_min: 0.05, alpha_max: 1.0, decay: 0.05 },
                balsara: false,
            },
            tolerance: 1e-4,
            conductivity,
        }),
        stepping: Stepping::Global,
    }
}

/// Ambient pressure of the Sedov scenes: negligible against the blast (P_shock ~ 1 at t = 0.1).
const SEDOV_AMBIENT_PRESSURE: f64 = 1e-6;

fn sedov(dim: usize, spacing: f64, conductivity: f64) -> Scene {
    let gamma = 5.0 / 3.0;
    let mut r = region(Shape::Box { min: vec![-0.5; dim], max: vec![0.5; dim] }, Layout::Lattice { spacing }, 1.0);
    r.pressure = Some(SEDOV_AMBIENT_PRESSURE);
    let mut s = scene(&format!("sedov-{dim}d"), dim, 0.1, vec![r], Some(ExactSpec::Sedov { energy: 1.0, rho0: 1.0 }));
    // `conductivity` about half the shock tube's: the blast's hot core diffuses less into the
    // shell. Measured on sedov-3d (free box, 32^3, t = 0.05): sL1 0.0732 at alpha_u = 1, 0.0660
    // at 0.5 (SWIFT: 0.071), density peak -0.7% and -3.6% from R_s; sedov-2d and
    // sedov-3d-glass take 0.5, sedov-3d 0.45 ([`sedov_3d`])
    s.physics = modern_physics(gamma, conductivity);
    // a blast is a thin hot shell in cold gas at rest: individual steps. Measured on sedov-3d
    // (32^3, t = 0.05, 2 threads, stop 19, before the kinetic-work booking): 330,608 particle
    // updates against 2,228,224 with one global dt, CPU 9.8 s (wall 5.5) against 28.0 s (wall
    // 14.7), sL1 0.0652 against 0.0645. With the booking (stop 20, a slower day: the stop-19
    // binary 11.0 s CPU / 6.3 wall in the same session): 330,776 updates, 11.3 s CPU / 6.4 wall,
    // sL1 0.0646, total-energy change 2e-13 (booked to u +1.06e-3) against -1.6e-3 global
    s.physics.stepping = Stepping::Individual { dt_max: None };
    s.blast = Some(Blast { energy: 1.0, center: vec![0.0; dim], width: None, measured: None });
    s
}

/// sedov-3d: the blast of [`sedov`] in a periodic unit box (as SWIFT's and Phantom's Sedov tests),
/// with a little less conductivity and a narrower deposit. Measured with `examples/shock_errors`
/// at t = 0.05 (sL1 = mean |rho - rho_exact| / 4 over r < 0.5, shock radius from the density
/// peak): the free box of [`sedov`] gives 32^3 0.0646 / -2.05%, 56^3 0.0626 / -0.99%; in the
/// free box the faces lie inside r < 0.5 and their particles lack neighbours, so the periodic
/// box alone gives 0.0635 / -2.05%, 0.0623 / -0.99%; conductivity trades sL1 for the shock
/// (56^3, width 1.1: alpha_u 0.4 0.0587 / -1.31%, 0.5 0.0620 / -1.03%, 0.7 0.0667 / -0.66%)
/// and a narrower deposit moves the shock out, so together, alpha_u 0.45 and width 0.8:
/// 32^3 0.0640 / -1.98%, 56^3 0.0612 / -0.94% (issue 9's bounds: 0.065 / 2%, 0.062 / 1%).
/// The box must be at least [`super::PERIODIC_BLAST_MIN_SUPPORTS`] supports wide (18^3 particles).
fn sedov_3d() -> Scene {
    let mut s = sedov(3, 1.0 / 32.0, 0.45);
    s.blast.as_mut().expect("sedov has a blast").width = Some(0.8);
    s.boundary = super::Boundary::Periodic { lo: Vec::new(), hi: Vec::new() };
    s
}

fn sod(spacing_left: f64) -> Scene {
    let (left, right) = ([1.0, 0.0, 1.0], [0.125, 0.0, 0.1]);
    let mk = |min: f64, max: f64, st: [f64; 3], spacing: f64| {
        let mut r = region(Shape::Box { min: vec![min], max: vec![max] }, Layout::Lattice { spacing }, st[0]);
        r.pressure = Some(st[2]);
        r
    };
    // equal particle masses: the right spacing is 8x the left (density ratio 8)
    let regions = vec![mk(-1.0, 0.0, left, spacing_left), mk(0.0, 1.0, right, 8.0 * spacing_left)];
    let mut s = scene("sod-1d", 1, 0.2, regions, Some(ExactSpec::Riemann { left, right, x0: 0.0 }));
    s.physics = modern_physics(1.4, 1.0);
    // A narrower kernel resolves the contact and the shock better in 1D. Measured at PySPH's
    // resolution (1440 particles, t = 0.15), mean |error| over |x| < 0.4 for density, velocity,
    // pressure: hfact 1.2: 0.00325, 0.00439, 0.00336; hfact 1.1: 0.00253, 0.00376, 0.00265
    // (PySPH on this machine: 0.0035, 0.0050, 0.0028).
    s.physics.hfact = Some(1.1);
    // individual steps, as the blasts: here they buy nothing (the whole tube between the fans
    // moves; 1440 particles to t = 0.15: 1,228,370 particle updates in 1028 steps against
    // 1,058,400 in 735 with one global dt, whose dt is not rounded down to a power of two) and
    // cost a little accuracy (0.00266, 0.00407, 0.00279 against the figures above, still below
    // PySPH's); total-energy change at 720 particles 5e-15 against -5.9e-6 with one global dt
    s.physics.stepping = Stepping::Individual { dt_max: None };
    s
}

fn region(shape: Shape, layout: Layout, density: f64) -> Region {
    Region { shape, layout, density, profile: None, velocity: Vec::new(), pressure: None }
}

fn scene(name: &str, dim: usize, t_end: f64, regions: Vec<Region>, exact: Option<ExactSpec>) -> Scene {
    let description = PRESETS.iter().find(|p| p.0 == name).map(|p| p.1.to_string()).unwrap_or_default();
    Scene {
        name: name.to_string(),
        description,
        dim,
        t_end,
        seed: 1,
        physics: seed_physics(),
        regions,
        blast: None,
        exact,
        units: None,
        boundary: super::Boundary::Free,
        growth: None,
    }
}

fn square(half: f64, density: f64) -> Region {
    region(Shape::Box { min: vec![-half; 2], max: vec![half; 2] }, Layout::Random { count: 300 }, density)
}

fn gas_ball(dim: usize, spacing: f64) -> Scene {
    let mut r = region(Shape::Ball { center: vec![0.0; dim], radius: 1.0 }, Layout::Lattice { spacing }, 1.0);
    r.profile = Some(RadialProfile::Polytrope { index: 1.0 / (GAMMA - 1.0) });
    scene(&format!("gas-ball-{dim}d"), dim, 1.0, vec![r], Some(ExactSpec::GasBall { rho_c0: 1.0, r0: 1.0 }))
}

/// Lattice spacings of the Dyson presets: the particle counts of the gas balls they are compared
/// with (gas-ball-2d 5024 at 0.025, gas-ball-3d 19381 at 0.06), spread over their smaller areas
/// and volumes (0.5 and 0.375 of the unit ball's).
const ELLIPSE_2D_SPACING: f64 = 0.0177;
const ELLIPSOID_3D_SPACING: f64 = 0.0433;

/// hfact of the Dyson presets (the seed physics otherwise). The lattice stretches unequally: by
/// t = 1 its spacings along the axes are (1.95, 4.17) times the initial one in 2D and (1.87,
/// 2.46, 3.96) in 3D, 1.46 and 1.51 times their geometric mean along the most stretched axis,
/// so at the seed's hfact 1.2 h is only 0.82 and 0.79 of the spacing there and the kernel sums
/// (density, pressure force) sample the particles unequally along the axes: the semi-axes come
/// out +5.8e-3 (2D) and -7.5e-3 (3D) off and do not converge with resolution at a fixed
/// hfact (2D: +7.1e-3, +5.6e-3, +5.8e-3, +4.6e-3 at 1252, 2504, 5008, 10016 particles). These
/// values keep h at about one spacing or more along the worst axis to t = 1 (1.16 and 0.99).
/// Measured at the preset resolutions (semi-axes, worst axis): 2D hfact 1.4 +1.5e-3, 1.5
/// +2.7e-3, 1.6 +2.2e-3, 1.7 +9.0e-4, 1.8 +9.1e-4, 2.0 +1.2e-3; 3D hfact 1.3 -6.6e-3, 1.4
/// -4.6e-3, 1.5 -2.8e-3 (before the exact-moment lattice of `generate/ellipsoid.rs`). With it
/// and these values: +5.9e-4 (2D, 7.5 s against 7.2 s at hfact 1.2) and -3.3e-3 (3D, 34 s CPU
/// against 25 s), converging at about second order (`verify --convergence`).
const ELLIPSE_2D_HFACT: f64 = 1.7;
const ELLIPSOID_3D_HFACT: f64 = 1.5;

fn dyson(name: &str, semi_axes: &[f64], spacing: f64, hfact: f64) -> Scene {
    let dim = semi_axes.len();
    let shape = Shape::Ellipsoid { center: vec![0.0; dim], semi_axes: semi_axes.to_vec() };
    let mut r = region(shape, Layout::Lattice { spacing }, 1.0);
    r.profile = Some(RadialProfile::Polytrope { index: 1.0 / (GAMMA - 1.0) });
    let mut s = scene(name, dim, 1.0, vec![r], Some(ExactSpec::Dyson { rho_c0: 1.0, semi_axes: semi_axes.to_vec() }));
    s.physics.hfact = Some(hfact);
    s
}

/// Trinity (DESIGN 6), SI units: 20 kt of TNT (8.4e13 J) in air of 1.2 kg/m^3 at 101,325 Pa.
pub const TRINITY_ENERGY_J: f64 = 8.4e13;
/// Air density at the site (kg/m^3).
pub const TRINITY_AIR_DENSITY: f64 = 1.2;
/// Ambient air pressure (Pa).
pub const TRINITY_AIR_PRESSURE: f64 = 101_325.0;
/// Adiabatic index of air (dimensionless).
pub const TRINITY_GAMMA: f64 = 1.4;
/// End time (s): Taylor's last photograph.
pub const TRINITY_T_END: f64 = 0.062;
/// Half-side of the cube at the start (m): the 1 ms Sedov radius, 38.3 m, is 0.80 of it, before
/// the first doubling (at 0.85, 1.17 ms). The box then doubles at 6.6 and 37.6 ms (`[growth]`),
/// to a half-side of 384 m at t_end, where the Sedov radius is 200 m.
pub const TRINITY_HALF_SIDE: f64 = 48.0;
/// Particles along a side of the cube (a multiple of 4, as growth asks), at every stage: the
/// spacing is 1.5 m at the start (25 spacings across the 1 ms radius) and doubles with the box.
pub const TRINITY_PER_SIDE: f64 = 64.0;
/// The box doubles when the Sedov radius reaches this fraction of its half-side.
pub const TRINITY_GROWTH_AT: f64 = 0.85;

fn trinity() -> Scene {
    let h = TRINITY_HALF_SIDE;
    let mut r = region(
        Shape::Box { min: vec![-h; 3], max: vec![h; 3] },
        Layout::Lattice { spacing: 2.0 * h / TRINITY_PER_SIDE },
        TRINITY_AIR_DENSITY,
    );
    r.pressure = Some(TRINITY_AIR_PRESSURE);
    let exact = ExactSpec::Sedov { energy: TRINITY_ENERGY_J, rho0: TRINITY_AIR_DENSITY };
    let mut s = scene("trinity-3d", 3, TRINITY_T_END, vec![r], Some(exact));
    // the modern scheme of sedov-3d (with its conductivity) and, like it, individual steps: the
    // gas the shock has not reached takes one step (32^3: 26.5 s CPU against 112 s with one
    // global dt, the same yield within 2%: 23.6 kt against 23.2 kt)
    s.physics = modern_physics(TRINITY_GAMMA, 0.5);
    s.physics.stepping = Stepping::Individual { dt_max: None };
    s.blast = Some(Blast {
        energy: TRINITY_ENERGY_J,
        center: vec![0.0; 3],
        width: None,
        measured: Some(MeasuredRadii::Taylor1950),
    });
    s.units = Some(Units::default());
    s.boundary = super::Boundary::Periodic { lo: Vec::new(), hi: Vec::new() };
    s.growth = Some(super::Growth { at: TRINITY_GROWTH_AT });
    s
}

/// The preset called `name`, if there is one.
pub fn preset(name: &str) -> Option<Scene> {
    Some(match name {
        "square-2d" => scene(name, 2, 1.0, vec![square(0.5, 1.0)], None),
        "square-2d-dense" => scene(name, 2, 1.0, vec![square(0.25, 4.0)], None),
        "square-2d-massive" => scene(name, 2, 1.0, vec![square(0.5, 4.0)], None),
        "asymmetric-2d" => scene(
            name,
            2,
            1.2,
            vec![
                region(
                    Shape::Ellipsoid { center: vec![0.0, 0.0], semi_axes: vec![1.0, 0.4] },
                    Layout::Lattice { spacing: 0.02 },
                    1.0,
                ),
                region(Shape::Ball { center: vec![0.45, 0.1], radius: 0.22 }, Layout::Lattice { spacing: 0.012 }, 6.0),
            ],
            None,
        ),
        "cloud-3d" => scene(
            name,
            3,
            1.0,
            vec![region(Shape::Ball { center: vec![0.0; 3], radius: 1.0 }, Layout::Lattice { spacing: 0.08 }, 1.0)],
            None,
        ),
        "gas-ball-1d" => gas_ball(1, 0.005),
        "gas-ball-2d" => gas_ball(2, 0.025),
        "gas-ball-3d" => gas_ball(3, 0.06),
        "sod-1d" => sod(1.0 / 640.0),
        "sedov-2d" => sedov(2, 1.0 / 128.0, 0.5),
        "sedov-3d" => sedov_3d(),
        "gas-ellipse-2d" => dyson(name, &[1.0, 0.5], ELLIPSE_2D_SPACING, ELLIPSE_2D_HFACT),
        "gas-ellipsoid-3d" => dyson(name, &[1.0, 0.75, 0.5], ELLIPSOID_3D_SPACING, ELLIPSOID_3D_HFACT),
        "sedov-3d-glass" => {
            let mut s = sedov(3, 1.0 / 32.0, 0.5);
            s.name = name.into();
            s.description = PRESETS.iter().find(|p| p.0 == name).map(|p| p.1.to_string()).unwrap_or_default();
            s.regions[0].layout = Layout::Glass { spacing: 1.0 / 32.0 };
            s
        }
        "trinity-3d" => trinity(),
        "vacuum-1d" => scene(
            name,
            1,
            0.3,
            vec![region(Shape::Box { min: vec![-2.0], max: vec![0.0] }, Layout::Lattice { spacing: 0.005 }, 1.0)],
            Some(ExactSpec::PlanarRelease { rho0: 1.0, x0: 0.0 }),
        ),
        _ => return None,
    })
}

/// Resolves a preset name or a path to a TOML file.
pub fn load(name_or_path: &str) -> crate::error::Result<Scene> {
    if let Some(s) = preset(name_or_path) {
        return Ok(s);
    }
    let path = std::path::Path::new(name_or_path);
    if name_or_path.ends_with(".toml") || path.exists() {
        let text = std::fs::read_to_string(path)
            .map_err(|e| crate::error::Error::input(format!("cannot read scene file '{name_or_path}': {e}")))?;
        return Scene::from_toml(&text, name_or_path);
    }
    let names: Vec<&str> = PRESETS.iter().map(|p| p.0).collect();
    Err(crate::error::Error::input(format!(
        "unknown scene '{name_or_path}': not a preset ({}) nor a .toml file",
        names.join(", ")
    )))
}
