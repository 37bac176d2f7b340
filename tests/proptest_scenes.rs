//! Random scenes within the valid ranges never panic: every run ends finite, or with a specific
//! error (bad input refused before running, or a numerical failure naming step, particle and
//! quantity). Dimension, EOS, kernel, scheme (with its h method, viscosity and switches),
//! integrator, hfact, Courant factor, region sizes, densities, counts and velocities are all
//! drawn at random.

use blastwave::error::Error;
use blastwave::kernel::KernelKind;
use blastwave::physics::schemes::{modern, original};
use blastwave::physics::{Eos, Integrator, SchemeSpec, Switch, Viscosity};
use blastwave::scene::presets::preset;
use blastwave::scene::{Layout, Region, Scene, Shape};
use blastwave::solver::{RunOptions, build};
use proptest::prelude::*;

/// Steps per random run.
const STEPS: u64 = 40;

fn eos() -> impl Strategy<Value = Eos> {
    prop_oneof![
        (1e-3..10.0f64, 1.01..3.0f64).prop_map(|(k, gamma)| Eos::Barotropic { k, gamma }),
        (1.01..3.0f64).prop_map(|gamma| Eos::IdealGas { gamma }),
        (1e-2..10.0f64).prop_map(|sound_speed| Eos::Isothermal { sound_speed }),
    ]
}

fn mg_viscosity() -> impl Strategy<Value = Viscosity> + Clone {
    prop_oneof![
        Just(Viscosity::None),
        (0.0..2.0f64, 0.0..4.0f64).prop_map(|(alpha, beta)| Viscosity::MonaghanGingold { alpha, beta }),
    ]
}

fn sv_viscosity() -> impl Strategy<Value = Viscosity> + Clone {
    prop_oneof![
        Just(Viscosity::None),
        (0.0..2.0f64, 0.0..4.0f64, any::<bool>(), 0u8..3).prop_map(|(alpha, beta, balsara, sw)| {
            let switch = match sw {
                0 => Switch::None,
                1 => Switch::MorrisMonaghan1997 { alpha_min: 0.05, alpha_max: 1.0, decay: 0.1 },
                _ => Switch::CullenDehnen2010 { alpha_min: 0.05, alpha_max: 1.0, decay: 0.05 },
            };
            Viscosity::SignalVelocity { alpha, beta, switch, balsara }
        }),
    ]
}

/// The original method or its grad-h mixture (evolved h).
fn evolved_h() -> impl Strategy<Value = SchemeSpec> + Clone {
    (any::<bool>(), mg_viscosity(), 0.0..1.0f64, 0u64..20).prop_map(|(grad_h, viscosity, relaxation, reset_every)| {
        let p = original::Params { viscosity, relaxation, reset_every };
        if grad_h { SchemeSpec::OriginalGradH(p) } else { SchemeSpec::Original(p) }
    })
}

/// The modern scheme or pressure–energy SPH (Newton–Raphson h); the conductivity is zeroed later
/// for gas without an energy equation, and pressure–energy falls back to modern there.
fn newton_raphson_h() -> impl Strategy<Value = SchemeSpec> + Clone {
    (any::<bool>(), sv_viscosity(), 1e-6..1e-2f64, 0.0..1.5f64).prop_map(|(pe, viscosity, tolerance, conductivity)| {
        let p = modern::Params { viscosity, tolerance, conductivity };
        if pe { SchemeSpec::PressureEnergy(p) } else { SchemeSpec::Modern(p) }
    })
}

/// A region: a box or a ball, lattice or random, at some scale and density, moving or not.
fn region(dim: usize) -> impl Strategy<Value = Region> {
    (
        any::<bool>(),
        any::<bool>(),
        -3.0..3.0f64,
        -3.0..3.0f64,
        1u64..80,
        prop::collection::vec(-2.0..2.0f64, dim),
        0.0..2.0f64,
    )
        .prop_map(move |(is_box, lattice, log_size, log_density, count, velocity, pressure)| {
            let size = 10f64.powf(log_size);
            let shape = if is_box {
                Shape::Box { min: vec![-size; dim], max: vec![size; dim] }
            } else {
                Shape::Ball { center: vec![0.1 * size; dim], radius: size }
            };
            let volume = shape.volume(dim);
            let layout = if lattice {
                Layout::Lattice { spacing: (volume / count as f64).powf(1.0 / dim as f64) }
            } else {
                Layout::Random { count }
            };
            Region {
                shape,
                layout,
                density: 10f64.powf(log_density),
                profile: None,
                velocity: velocity.iter().map(|v| v * size).collect(),
                pressure: Some(pressure),
            }
        })
}

fn scene(scheme: impl Strategy<Value = SchemeSpec> + Clone) -> impl Strategy<Value = Scene> {
    (1usize..=3)
        .prop_flat_map(move |dim| {
            (
                Just(dim),
                prop::collection::vec(region(dim), 1..3),
                eos(),
                scheme.clone(),
                prop_oneof![Just(KernelKind::M4), Just(KernelKind::WendlandC2), Just(KernelKind::WendlandC4)],
                prop_oneof![Just(Integrator::Leapfrog), Just(Integrator::Kdk)],
                (prop::option::of(1.0..2.0f64), 0.05..1.0f64, 0.05..1.0f64, any::<u64>()),
            )
        })
        .prop_map(|(dim, regions, eos, mut scheme, kernel, integrator, (hfact, cfl, ff, seed))| {
            let mut s = preset("square-2d").expect("preset");
            s.name = "random".into();
            s.dim = dim;
            s.seed = seed;
            s.t_end = 0.1;
            s.regions = regions;
            if !eos.has_energy() {
                for r in &mut s.regions {
                    r.pressure = None;
                }
            }
            if !eos.has_energy()
                && let SchemeSpec::Modern(p) | SchemeSpec::PressureEnergy(p) = scheme
            {
                scheme = SchemeSpec::Modern(modern::Params { conductivity: 0.0, ..p });
            }
            s.physics.eos = eos;
            s.physics.scheme = scheme;
            s.physics.kernel = kernel;
            s.physics.integrator = integrator;
            s.physics.hfact = hfact;
            s.physics.cfl = cfl;
            s.physics.force_factor = ff;
            s
        })
}

/// Runs `scene` for [`STEPS`] steps: it must be refused, end finite, or stop with a specific error.
fn check(scene: &Scene) -> Result<(), TestCaseError> {
    if scene.validate().is_err() {
        // refused before running: that is the specific error for bad input
        return Ok(());
    }
    let opts = RunOptions { max_steps: Some(STEPS), ..Default::default() };
    let outcome = build(scene, &opts).and_then(|mut sim| {
        blastwave::driver::run_to_end(sim.as_mut())?;
        Ok(sim.diagnostics())
    });
    match outcome {
        Ok(d) => {
            prop_assert!(d.total.is_finite() && d.h_min > 0.0 && d.h_max.is_finite(), "{d:?}");
            prop_assert!(d.density_min > 0.0 && d.density_max.is_finite(), "{d:?}");
        }
        Err(Error::Numerical { quantity, .. }) => prop_assert!(!quantity.is_empty()),
        Err(Error::Diagnostic { quantity, .. }) => prop_assert!(!quantity.is_empty()),
        Err(Error::Input(msg)) => prop_assert!(!msg.is_empty()),
        Err(e) => prop_assert!(false, "unexpected error kind: {e}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// The original method's evolved h.
    #[test]
    fn random_scenes_with_evolved_h_end_finite_or_with_a_specific_error(scene in scene(evolved_h())) {
        check(&scene)?;
    }

    /// Newton–Raphson h. This once found a panic, pinned here; minimal input: 1D, isothermal c_s = 5.5, M4, no viscosity,
    /// NR tolerance 1e-6, leapfrog, cfl 0.8, force_factor 0.96; a ball of radius 0.22 about 0.022
    /// with 6 random particles at density 621 and one of radius 0.0076 about 0.00076 with 1
    /// particle at density 1 (seed 0): the leapfrog's half-step h + dh/dt dt/2 went negative and
    /// `solve_h` panicked in f64::clamp (lo = h/2 > hi); a negative predicted h now restarts
    /// from the last density.
    #[test]
    fn random_scenes_with_newton_raphson_h_end_finite_or_with_a_specific_error(scene in scene(newton_raphson_h())) {
        check(&scene)?;
    }
}
