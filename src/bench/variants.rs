//! The variants of the method that the benchmark runs every case in: the preset as it is, the
//! original method and the modern scheme as wholes, and one setting changed at a time.

use crate::integrate::Integrator;
use crate::kernel::KernelKind;
use crate::neighbours::NeighbourMethod;
use crate::physics::{ForceForm, HMethod, Viscosity};
use crate::scene::{Scene, presets};
use crate::simulation::RunOptions;

/// A variant of the method: a change to a case's preset scene and run options.
#[derive(Clone, Copy, Debug)]
pub struct Variant {
    /// Name in the CSV and the plot legend.
    pub name: &'static str,
    /// What it is.
    pub what: &'static str,
    /// Applies the variant; `Err` says why it does not apply to this scene.
    pub apply: fn(&mut Scene, &mut RunOptions) -> std::result::Result<(), String>,
}

/// Brute force is run only up to this many particles (its search is O(N^2)).
pub const BRUTE_MAX_PARTICLES: f64 = 4000.0;

/// The variants: the preset as it is, the original method and the modern scheme as wholes, and
/// one setting changed at a time (kernel, neighbour search, integrator).
pub const VARIANTS: &[Variant] = &[
    Variant { name: "preset", what: "the case's preset as it is (kd-tree)", apply: |_, _| Ok(()) },
    Variant {
        name: "original",
        what: "the original method: M4, symmetric force, evolved h, Monaghan–Gingold viscosity, original leapfrog",
        apply: original,
    },
    Variant {
        name: "modern",
        what: "the modern scheme: Newton–Raphson h, grad-h force, Cullen–Dehnen switch, conductivity, KDK",
        apply: modern,
    },
    Variant {
        name: "kernel=wendland-c2",
        what: "the preset with the Wendland C2 kernel (hfact 1.3)",
        apply: |s, _| {
            s.physics.kernel = KernelKind::WendlandC2;
            s.physics.hfact = None;
            Ok(())
        },
    },
    Variant {
        name: "kernel=wendland-c4",
        what: "the preset with the Wendland C4 kernel (hfact 1.5)",
        apply: |s, _| {
            s.physics.kernel = KernelKind::WendlandC4;
            s.physics.hfact = None;
            Ok(())
        },
    },
    Variant {
        name: "neighbours=cells",
        what: "the preset with the cell list instead of the kd-tree",
        apply: |_, o| {
            o.neighbours = NeighbourMethod::Cells;
            Ok(())
        },
    },
    Variant {
        name: "neighbours=brute",
        what: "the preset with brute-force neighbour search (up to 4000 particles)",
        apply: |s, o| {
            if s.estimated_particles() > BRUTE_MAX_PARTICLES {
                return Err(format!("brute force only up to {BRUTE_MAX_PARTICLES} particles"));
            }
            o.neighbours = NeighbourMethod::Brute;
            Ok(())
        },
    },
    Variant {
        name: "integrator=other",
        what: "the preset with the other integrator (KDK for a leapfrog preset, the original leapfrog for a KDK one)",
        apply: |s, _| {
            s.physics.integrator = match s.physics.integrator {
                Integrator::Leapfrog => Integrator::Kdk,
                Integrator::Kdk => Integrator::Leapfrog,
            };
            Ok(())
        },
    },
];

/// The original method's numerics (DESIGN 2), keeping the scene's EOS (an ideal-gas case keeps
/// its energy equation, without conductivity).
fn original(s: &mut Scene, _: &mut RunOptions) -> std::result::Result<(), String> {
    let p = &mut s.physics;
    p.kernel = KernelKind::M4;
    p.hfact = Some(1.2);
    p.force = ForceForm::Symmetric;
    p.h_method = HMethod::default();
    p.viscosity = Viscosity::MonaghanGingold { alpha: 1.0, beta: 2.0 };
    p.integrator = Integrator::Leapfrog;
    p.conductivity = 0.0;
    Ok(())
}

/// The modern scheme as the presets define it (the physics of `sedov-2d`), keeping the scene's
/// EOS (conductivity only acts on an ideal gas).
fn modern(s: &mut Scene, _: &mut RunOptions) -> std::result::Result<(), String> {
    let template = presets::preset("sedov-2d").ok_or("the modern scheme's preset (sedov-2d) is not available yet")?;
    let eos = s.physics.eos;
    s.physics = template.physics;
    s.physics.eos = eos;
    Ok(())
}
