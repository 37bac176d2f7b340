//! The variants of the method that the benchmark runs every case in: the preset as it is, the
//! original method and the modern scheme as wholes, and one setting changed at a time.

use crate::kernel::KernelKind;
use crate::neighbours::NeighbourMethod;
use crate::physics::schemes::{modern, original};
use crate::physics::{Integrator, SchemeSpec, Stepping, Viscosity};
use crate::scene::{Scene, presets};
use crate::solver::RunOptions;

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
        what: "the original method: M4, evolved h, Monaghan–Gingold viscosity, symmetric force, original leapfrog",
        apply: original,
    },
    Variant {
        name: "modern",
        what: "the modern scheme: Newton–Raphson h, grad-h force, Cullen–Dehnen switch, conductivity, KDK",
        apply: modern,
    },
    Variant {
        name: "pressure-energy",
        what: "pressure-energy SPH (Hopkins 2013) with the modern scheme's viscosity and h (ideal-gas cases)",
        apply: pressure_energy,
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
            // individual steps are kick-drift-kick's
            s.physics.stepping = Stepping::Global;
            Ok(())
        },
    },
    Variant {
        name: "stepping=other",
        what: "the preset with the other stepping (individual block timesteps for a global one, global for an individual one; KDK schemes with Newton–Raphson h)",
        apply: other_stepping,
    },
];

/// Global stepping for an individual preset; individual (default dt_max) for a global one where
/// it applies (kick–drift–kick and Newton–Raphson h).
fn other_stepping(s: &mut Scene, _: &mut RunOptions) -> std::result::Result<(), String> {
    if !s.physics.stepping.is_global() {
        s.physics.stepping = Stepping::Global;
        return Ok(());
    }
    if s.physics.integrator != Integrator::Kdk {
        return Err("individual stepping needs the KDK integrator".into());
    }
    if !s.physics.scheme.newton_raphson_h() {
        return Err("individual stepping needs Newton–Raphson h".into());
    }
    s.physics.stepping = Stepping::Individual { dt_max: None };
    Ok(())
}

/// The original method's numerics (DESIGN 2: M4, hfact 1.2, evolved h, Monaghan–Gingold
/// viscosity, the symmetric force, the original leapfrog), keeping the scene's EOS (an ideal-gas
/// case keeps its energy equation).
fn original(s: &mut Scene, _: &mut RunOptions) -> std::result::Result<(), String> {
    let p = &mut s.physics;
    p.kernel = KernelKind::M4;
    p.hfact = Some(1.2);
    p.scheme = SchemeSpec::Original(original::Params {
        viscosity: Viscosity::MonaghanGingold { alpha: 1.0, beta: 2.0 },
        ..Default::default()
    });
    p.integrator = Integrator::Leapfrog;
    Ok(())
}

/// The modern scheme as the presets define it (the physics of `sedov-2d`), keeping the scene's
/// EOS (without an energy equation there is nothing to conduct: conductivity 0).
fn modern(s: &mut Scene, _: &mut RunOptions) -> std::result::Result<(), String> {
    let template = presets::preset("sedov-2d").ok_or("the modern scheme's preset (sedov-2d) is not available yet")?;
    let eos = s.physics.eos;
    s.physics = template.physics;
    s.physics.eos = eos;
    if let SchemeSpec::Modern(p) = &mut s.physics.scheme
        && !eos.has_energy()
    {
        p.conductivity = 0.0;
    }
    Ok(())
}

/// Pressure–energy SPH with the modern scheme's parameters (ideal-gas cases only).
fn pressure_energy(s: &mut Scene, o: &mut RunOptions) -> std::result::Result<(), String> {
    if !s.physics.eos.has_energy() {
        return Err("pressure-energy SPH needs an ideal gas".into());
    }
    if !matches!(s.physics.scheme, SchemeSpec::Modern(_)) {
        modern(s, o)?;
    }
    if let SchemeSpec::Modern(p) = s.physics.scheme {
        let p: modern::Params = p;
        s.physics.scheme = SchemeSpec::PressureEnergy(p);
    }
    Ok(())
}
