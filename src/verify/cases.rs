//! The verification cases (DESIGN 6): which preset, where the norms are taken, the bounds at
//! the preset resolution and how they scale to other resolutions.

use crate::error::{Error, Result};
use crate::scene::overrides::{self, Override};
use crate::scene::{Scene, presets};

use super::runner::{CONVERGENCE_SPACING_RATIO, convergence_counts};

/// How a case measures its front (shock) radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Front {
    /// From the mass-weighted second moment about the centre of mass (the gas balls).
    SecondMoment,
    /// The semi-axes from the mass-weighted second moments per axis, a_k^2 = (d + 2n + 2)
    /// <x_k^2> (Dyson's ellipsoids): the error of the worst axis.
    SemiAxes,
    /// The radius of the density peak (the Sedov blasts: the shock).
    DensityPeak,
    /// The density-peak radius of every step: its error against the Sedov law at time `at`, and
    /// the blast energy fitted to it over the strong-shock window (trinity-3d,
    /// [`crate::analysis::blast_fit`]).
    SedovLaw {
        /// When the radius is compared (time).
        at: f64,
    },
    /// No front metric.
    None,
}

/// Where the L1 norms are taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    /// The region the exact solution states ([`crate::reference::Exact::l1_region`]): r < 0.8 R(t) for the
    /// gas balls, right of the far-end signal for the planar release.
    Reference,
    /// |coordinate| < this (length): |x| < 0.4 for Sod, r < 0.5 for Sedov.
    Within(f64),
}

/// Acceptance bounds of a case at its preset resolution (`None`: the metric does not apply).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Largest L1 density error (dimensionless, a fraction of the maximum exact density).
    pub l1_density: Option<f64>,
    /// Largest L1 velocity error (dimensionless, a fraction of the maximum exact speed).
    pub l1_velocity: Option<f64>,
    /// Largest |front radius relative error| (dimensionless).
    pub front_radius_rel_err: Option<f64>,
    /// Largest |energy relative error| (dimensionless).
    pub energy_rel_err: Option<f64>,
    /// Largest |fitted blast energy / deposited - 1| (dimensionless; [`Front::SedovLaw`] cases).
    pub energy_fit_rel_err: Option<f64>,
}

/// One verification case.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Case name, equal to its preset's name.
    pub name: &'static str,
    /// Dimension.
    pub dim: usize,
    /// How the front radius is measured.
    pub front: Front,
    /// Where the L1 norms are taken.
    pub region: Region,
    /// Bounds at the preset resolution.
    pub bounds: Bounds,
    /// Orders p with which the bounds scale to a coarser resolution, (dx / dx_ref)^p.
    pub orders: Orders,
}

/// Orders p of the bounds' scaling with the particle spacing, per metric (dimensionless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orders {
    /// For the L1 density bound.
    pub l1_density: f64,
    /// For the L1 velocity bound.
    pub l1_velocity: f64,
    /// For the front radius bound.
    pub front_radius_rel_err: f64,
    /// For the energy bound.
    pub energy_rel_err: f64,
}

const fn bounds(l1_density: f64, l1_velocity: f64, front: Option<f64>, energy: f64) -> Bounds {
    Bounds {
        l1_density: Some(l1_density),
        l1_velocity: Some(l1_velocity),
        front_radius_rel_err: front,
        energy_rel_err: Some(energy),
        energy_fit_rel_err: None,
    }
}

const fn orders(l1_density: f64, l1_velocity: f64, front_radius_rel_err: f64, energy_rel_err: f64) -> Orders {
    Orders { l1_density, l1_velocity, front_radius_rel_err, energy_rel_err }
}

/// The verification cases (DESIGN 6). Bounds: the error measured at the preset resolution
/// (release build, the presets' physics) with a margin of about 1.5 to 2, rounded; orders: the
/// order observed by `--convergence` over four resolutions (spacing ratio sqrt 2), rounded down
/// to a quarter and capped at 2, 0 where the error does not converge over that range. Each
/// bound then holds with about the same margin at every resolution of the study.
pub const CASES: &[Case] = &[
    // 400 particles. Measured: L1 rho 1.14e-3, L1 v 2.92e-4, front +5.7e-4, dE/E -2.6e-6.
    // Orders: +0.25, +0.86, +0.19, (-0.44). The density error is dominated by the few particles
    // near 0.8 R where the profile is steep, which converges slowly.
    Case {
        name: "gas-ball-1d",
        dim: 1,
        front: Front::SecondMoment,
        region: Region::Reference,
        bounds: bounds(2e-3, 5e-4, Some(1e-3), 1e-5),
        orders: orders(0.25, 0.75, 0.0, 0.0),
    },
    // 5024 particles. Measured: L1 rho 6.15e-3, L1 v 4.76e-3, front +6.5e-4, dE/E +3.9e-5.
    // Orders: +0.28, +0.55, +0.05, +2.19.
    Case {
        name: "gas-ball-2d",
        dim: 2,
        front: Front::SecondMoment,
        region: Region::Reference,
        bounds: bounds(1e-2, 7.5e-3, Some(1.5e-3), 1e-4),
        orders: orders(0.25, 0.5, 0.0, 2.0),
    },
    // 19381 particles. Measured: L1 rho 7.22e-3, L1 v 6.67e-3, front -1.9e-4, dE/E +3.8e-4.
    // Orders: +1.49, +1.17, +3.53, +2.08.
    Case {
        name: "gas-ball-3d",
        dim: 3,
        front: Front::SecondMoment,
        region: Region::Reference,
        bounds: bounds(1.2e-2, 1e-2, Some(1.5e-3), 1e-3),
        orders: orders(1.25, 1.0, 2.0, 1.5),
    },
    // 400 particles. Measured: L1 rho 3.24e-3, L1 v 1.01e-3, dE/E +4.6e-5. Orders: +0.65, +1.11,
    // +1.36.
    Case {
        name: "vacuum-1d",
        dim: 1,
        front: Front::None,
        region: Region::Reference,
        bounds: bounds(5e-3, 2e-3, None, 1e-4),
        orders: orders(0.5, 1.0, 0.0, 1.25),
    },
    // 720 particles (hfact 1.1). Measured: L1 rho 4.62e-3, L1 v 7.44e-3, dE/E -5.9e-6. Orders:
    // +0.84, +1.08, +1.07.
    Case {
        name: "sod-1d",
        dim: 1,
        front: Front::None,
        region: Region::Within(0.4),
        bounds: bounds(8e-3, 1.3e-2, None, 1.5e-5),
        orders: orders(0.75, 1.0, 0.0, 1.0),
    },
    // 16384 particles (128^2). Measured: L1 rho 5.27e-2, L1 v 9.06e-2, shock radius -1.4%,
    // dE/E -7.3e-4. Orders (45^2 to 128^2): +0.44, +0.50, +0.08, +0.24: the shock radius error
    // (-1.1% to -2.1%) and the energy error do not converge yet at these resolutions.
    Case {
        name: "sedov-2d",
        dim: 2,
        front: Front::DensityPeak,
        region: Region::Within(0.5),
        bounds: bounds(8e-2, 0.14, Some(3.5e-2), 1.5e-3),
        orders: orders(0.25, 0.5, 0.0, 0.0),
    },
    // 32768 particles (32^3). Measured: L1 rho 0.147, L1 v 0.275, shock radius -2.0%, dE/E
    // -1.6e-3 (the free box, global steps). Orders: +0.10, -0.07, +0.42, -0.24: from 11^3 to
    // 32^3 the L1 errors do not converge. In the periodic box with individual steps (stop 41,
    // 138 steps): 0.146, 0.275, -1.91%, +1.3e-13; `--convergence` (18^3 to 51^3, its ladder
    // moved finer): orders +0.15, +0.11, +0.80, and the energy at round-off. The post-shock
    // shell (90% of the swept mass within about 0.1 R_s of the shock) is about 1.2 h thick at
    // 32^3, so every resolution here smears it over the kernel and the peak density reaches
    // about 1.9 of the exact 4: the errors are those of an unresolved shell, and their bounds
    // do not scale.
    Case {
        name: "sedov-3d",
        dim: 3,
        front: Front::DensityPeak,
        region: Region::Within(0.5),
        bounds: bounds(0.22, 0.38, Some(5e-2), 3e-3),
        orders: orders(0.0, 0.0, 0.0, 0.0),
    },
    // 5008 particles (hfact 1.7, exact-moment lattice), 90 steps, 7.5 s. Measured: L1 rho
    // 3.70e-3, L1 v 2.99e-3, semi-axes +5.9e-4 (worst axis; +2.3e-4 and +5.9e-4), dE/E
    // +7.1e-5; at t = 0 the semi-axes are exact to 2e-14. Orders (628 to 5008): +1.08, +0.74,
    // +2.16 (front -4.1e-3, -1.3e-3, +2.4e-4, +5.9e-4: it changes sign), +2.37. Issue 12 asks
    // 3e-3 for the semi-axes: met (with hfact 1.2: +5.8e-3, converging at order 0.25).
    Case {
        name: "gas-ellipse-2d",
        dim: 2,
        front: Front::SemiAxes,
        region: Region::Reference,
        bounds: bounds(5.5e-3, 4.5e-3, Some(1e-3), 1.2e-4),
        orders: orders(1.0, 0.5, 2.0, 2.0),
    },
    // 19434 particles (hfact 1.5, exact-moment lattice), 38 steps, 34 s CPU. Measured: L1 rho
    // 8.17e-3, L1 v 4.43e-3, semi-axes -3.25e-3 (worst axis), dE/E +3.3e-4. Orders (864 to
    // 19434): +1.52, +1.69, +2.25, +2.65. Issue 12 asks 5e-3 for the semi-axes: met, and the
    // bound is that target (with hfact 1.2: -7.5e-3). At 1021 particles (tests/verify.rs)
    // semi-axes -3.11e-2 and dE/E +4.5e-3 against the scaled 3.6e-2 and 7.1e-3.
    Case {
        name: "gas-ellipsoid-3d",
        dim: 3,
        front: Front::SemiAxes,
        region: Region::Reference,
        bounds: bounds(1.2e-2, 7e-3, Some(5e-3), 1e-3),
        orders: orders(1.5, 1.5, 2.0, 2.0),
    },
    // 32768 particles (32^3 glass), 103 steps, 412 s with the glass made (cached afterwards).
    // Measured: L1 rho 0.145, L1 v 0.266, shock radius -2.2%, dE/E -1.5e-3: the lattice's errors
    // (0.147, 0.275, -2.0%, -1.6e-3) within a few per cent; the bounds are sedov-3d's.
    Case {
        name: "sedov-3d-glass",
        dim: 3,
        front: Front::DensityPeak,
        region: Region::Within(0.5),
        bounds: bounds(0.22, 0.38, Some(5e-2), 3e-3),
        orders: orders(0.0, 0.0, 0.0, 0.0),
    },
    // 262144 particles (64^3, individual steps, a box that doubles at 1.17, 6.6 and 37.6 ms:
    // spacing 1.5 m to 12 m), 761 steps, 943 s CPU / 528 s wall on 2 threads, peak RSS 361 MB.
    // Measured: L1 rho 0.126, L1 v 0.266, shock radius at 1 ms -0.85%, dE/E (less the ambient
    // gas the doublings add) -3.2e-13; fitted yield 20.80 kt (+3.6%). Issue 12's targets, 1% at
    // 1 ms and 5% for the yield, are met, with little room: the density-peak radius swings by
    // +-0.6% as the shock crosses lattice planes (from -1.2% to +0.1% around 1 ms), and the
    // yield is +8.9% fitted over 0.01-0.1 ms alone (the shock within 10 spacings of the
    // deposit), -1.8% over 0.1-1 ms, -3.8% over 1-10 ms and -1.8% over 10-62 ms. At 32^3 the
    // same run gives +8.7% and +0.28% (35 s wall).
    Case {
        name: "trinity-3d",
        dim: 3,
        front: Front::SedovLaw { at: TRINITY_COMPARE_AT_S },
        region: Region::Within(TRINITY_L1_RADIUS_M),
        bounds: Bounds { energy_fit_rel_err: Some(0.05), ..bounds(0.2, 0.45, Some(0.01), 5e-4) },
        orders: orders(0.0, 0.0, 0.0, 0.0),
    },
];

/// When the trinity-3d shock radius is compared with the Sedov law (s): 1 ms (issue 12).
pub const TRINITY_COMPARE_AT_S: f64 = 1e-3;
/// Radius of the trinity-3d L1 region (m): 1.2 times the Sedov radius at t_end (200 m), inside
/// the grown box's half-side of 384 m.
pub const TRINITY_L1_RADIUS_M: f64 = 240.0;
/// Joules in a kiloton of TNT (the convention: 1 kt = 4.184e12 J).
pub const JOULES_PER_KILOTON: f64 = 4.184e12;

/// The case called `name`.
pub fn case(name: &str) -> Option<&'static Case> {
    CASES.iter().find(|c| c.name == name)
}

impl Case {
    /// The case's preset, rescaled to about `particles` if given. `Err` says why it cannot run
    /// (the preset does not exist yet, or the count is refused).
    pub fn scene(&self, particles: Option<u64>) -> std::result::Result<Scene, String> {
        self.scene_with(particles, &[])
    }

    /// The case's preset with `overrides` applied (`--set`), then rescaled to about `particles`
    /// if given (so `--resolution` wins over an override of the layout).
    pub fn scene_with(&self, particles: Option<u64>, overrides: &[Override]) -> std::result::Result<Scene, String> {
        let preset = presets::preset(self.name).ok_or_else(|| format!("preset `{}` not available yet", self.name))?;
        let scene = overrides::apply(&preset, overrides).map_err(|e| e.to_string())?;
        match particles {
            Some(n) => scene.with_particles(n).map_err(|e| e.to_string()),
            None => Ok(scene),
        }
    }

    /// Fewest particles the preset runs with (1: any count): a blast in a fixed periodic box
    /// needs [`Scene::blast_box_side`] lattice spacings a side (sedov-3d: 18^3; a unit test
    /// checks the preset against it). `verify --convergence` ([`Case::ladder`]) starts no
    /// coarser; `bench` leaves the coarser levels out.
    pub fn fewest_particles(&self) -> u64 {
        let preset = presets::preset(self.name);
        preset.and_then(|s| s.blast_box_side().map(|side| side.pow(s.dim as u32))).unwrap_or(1)
    }

    /// Particle counts of a study of `levels` resolutions whose finest is about `finest`
    /// ([`convergence_counts`], coarsest first), moved finer as a whole when its coarsest would
    /// be under [`Case::fewest_particles`], so that every level runs.
    pub fn ladder(&self, finest: f64, levels: usize) -> Vec<u64> {
        let span = CONVERGENCE_SPACING_RATIO.powi((levels.saturating_sub(1) * self.dim) as i32);
        convergence_counts(self.dim, finest.max(self.fewest_particles() as f64 * span), levels)
    }

    /// Estimated particle count of the preset at its own resolution.
    pub fn reference_particles(&self) -> Option<f64> {
        presets::preset(self.name).map(|s| s.estimated_particles())
    }

    /// The bounds for a run of `scene`: each preset-resolution bound times
    /// max(1, (N_ref / N)^(p/d)), i.e. (dx / dx_ref)^p for a coarser run, unchanged for a finer one.
    pub fn bounds_at(&self, scene: &Scene) -> Bounds {
        let n_ref = self.reference_particles().unwrap_or(1.0);
        let n = scene.estimated_particles().max(1.0);
        let f = |p: f64| (n_ref / n).powf(p / self.dim as f64).max(1.0);
        let (b, o) = (self.bounds, self.orders);
        Bounds {
            l1_density: b.l1_density.map(|x| x * f(o.l1_density)),
            l1_velocity: b.l1_velocity.map(|x| x * f(o.l1_velocity)),
            front_radius_rel_err: b.front_radius_rel_err.map(|x| x * f(o.front_radius_rel_err)),
            energy_rel_err: b.energy_rel_err.map(|x| x * f(o.energy_rel_err)),
            // the fitted energy goes as the radius to the power d + 2
            energy_fit_rel_err: b.energy_fit_rel_err.map(|x| x * f(o.front_radius_rel_err)),
        }
    }
}

/// Checks that `overrides` apply to the preset of every case in `cases`: an input error (exit 2)
/// naming the case otherwise, before anything runs.
pub fn check_overrides(cases: &[&Case], overrides: &[Override]) -> Result<()> {
    if overrides.is_empty() {
        return Ok(());
    }
    for c in cases {
        if let Some(preset) = presets::preset(c.name) {
            overrides::apply(&preset, overrides).map_err(|e| Error::input(format!("case {}: {e}", c.name)))?;
        }
    }
    Ok(())
}

/// Resolves case names (empty: every case); an unknown name is an input error.
pub fn select(names: &[String]) -> Result<Vec<&'static Case>> {
    if names.is_empty() {
        return Ok(CASES.iter().collect());
    }
    names
        .iter()
        .map(|n| {
            case(n).ok_or_else(|| {
                let all: Vec<&str> = CASES.iter().map(|c| c.name).collect();
                Error::input(format!("unknown verification case '{n}' (cases: {})", all.join(", ")))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fewest_particles_is_where_the_preset_starts_to_run() -> std::result::Result<(), String> {
        let floored: Vec<&Case> = CASES.iter().filter(|c| c.fewest_particles() > 1).collect();
        assert_eq!(floored.iter().map(|c| c.name).collect::<Vec<_>>(), ["sedov-3d"]);
        for c in floored {
            let n = c.fewest_particles();
            assert_eq!(n, 18 * 18 * 18, "{}", c.name);
            // (a rescaled scene is validated)
            let at = c.scene(Some(n))?;
            assert_eq!(at.estimated_particles().round() as u64, n, "{}", c.name);
            // half as many is refused, naming the blast
            let e = c.scene(Some(n / 2)).map(|_| ());
            assert!(e.as_ref().is_err_and(|e| e.contains("too small for a blast")), "{}: {e:?}", c.name);
        }
        // and sedov-3d's next lattice down, 17^3
        let e = case("sedov-3d").ok_or("case")?.scene(Some(17 * 17 * 17)).map(|_| ());
        assert!(e.as_ref().is_err_and(|e| e.contains("too small for a blast")), "{e:?}");
        // a box that grows with its blast needs only four supports: trinity-3d runs at 16^3
        case("trinity-3d").ok_or("case")?.scene(Some(16 * 16 * 16))?;
        Ok(())
    }

    #[test]
    fn a_ladder_moves_finer_to_keep_its_coarsest_at_the_floor() -> std::result::Result<(), String> {
        let c = case("sedov-3d").ok_or("case")?;
        // from 32^3 down four levels would reach 1448 particles: the ladder starts at 18^3
        let l = c.ladder(32768.0, 4);
        assert_eq!(l.len(), 4);
        assert_eq!(l[0], 5832, "{l:?}");
        assert!(l[3] > 32768, "{l:?}");
        for n in l {
            c.scene(Some(n))?;
        }
        // a case without a floor keeps its plain ladder
        let g = case("gas-ball-3d").ok_or("case")?;
        assert_eq!(g.ladder(4000.0, 3), convergence_counts(3, 4000.0, 3));
        Ok(())
    }

    #[test]
    fn bounds_loosen_only_for_coarser_runs() -> std::result::Result<(), String> {
        let c = case("gas-ball-2d").ok_or("case")?;
        let fine = c.scene(Some(20_000))?;
        assert_eq!(c.bounds_at(&fine), c.bounds);
        let coarse = c.scene(Some(1250))?;
        let b = c.bounds_at(&coarse);
        let ratio = b.l1_velocity.ok_or("bound")? / c.bounds.l1_velocity.ok_or("bound")?;
        let want = 4f64.powf(c.orders.l1_velocity / 2.0);
        assert!((ratio - want).abs() < 0.05 * want, "{ratio} vs {want}");
        Ok(())
    }

    #[test]
    fn every_case_is_listed_once() {
        let names: Vec<&str> = CASES.iter().map(|c| c.name).collect();
        assert_eq!(
            names,
            [
                "gas-ball-1d",
                "gas-ball-2d",
                "gas-ball-3d",
                "vacuum-1d",
                "sod-1d",
                "sedov-2d",
                "sedov-3d",
                "gas-ellipse-2d",
                "gas-ellipsoid-3d",
                "sedov-3d-glass",
                "trinity-3d"
            ]
        );
    }
}
