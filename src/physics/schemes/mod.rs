//! The list of hydro schemes. Each lives in its own folder and implements
//! [`Scheme`](super::scheme::Scheme); a scene names one in `[physics.scheme]`, with its
//! parameters. Adding a scheme is one folder, one variant of [`SchemeSpec`] and one arm of
//! [`visit`].

pub mod modern;
pub mod original;
pub mod pressure_energy;

use serde::{Deserialize, Serialize};

use crate::error::{Checked, Invalid};
use crate::kernel::Kernel;
use crate::physics::eos::Eos;
use crate::physics::scheme::SchemeVisitor;
use crate::physics::viscosity::Viscosity;
use crate::space::Vector;

/// The scheme of a scene and its parameters (`[physics.scheme]`, tagged by `kind`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SchemeSpec {
    /// The original study's method: evolved h, Monaghan–Gingold viscosity, the symmetric-kernel
    /// force (P_i/rho_i^2 + P_j/rho_j^2) grad Wbar.
    Original(original::Params),
    /// The original method with the grad-h force P_i/(Omega_i rho_i^2) grad W(h_i) + ...: what the
    /// seed presets run (it conserves energy 100x better than the symmetric form).
    OriginalGradH(original::Params),
    /// The modern scheme: Newton–Raphson h with grad-h terms, signal-velocity viscosity with a
    /// switch, artificial conductivity.
    Modern(modern::Params),
    /// Pressure–energy SPH (Saitoh & Makino 2013; Hopkins 2013): a smoothed pressure, no
    /// pressure blip at contacts. Ideal gas only.
    PressureEnergy(pressure_energy::Params),
}

impl SchemeSpec {
    /// The scheme's name, as in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            SchemeSpec::Original(_) => "original",
            SchemeSpec::OriginalGradH(_) => "original-grad-h",
            SchemeSpec::Modern(_) => "modern",
            SchemeSpec::PressureEnergy(_) => "pressure-energy",
        }
    }

    /// Whether h is found by Newton–Raphson iteration from the density (modern, pressure-energy)
    /// rather than evolved (the original method's).
    pub fn newton_raphson_h(&self) -> bool {
        matches!(self, SchemeSpec::Modern(_) | SchemeSpec::PressureEnergy(_))
    }

    /// The scheme's artificial viscosity.
    pub fn viscosity(&self) -> Viscosity {
        match self {
            SchemeSpec::Original(p) | SchemeSpec::OriginalGradH(p) => p.viscosity,
            SchemeSpec::Modern(p) | SchemeSpec::PressureEnergy(p) => p.viscosity,
        }
    }

    /// Checks the parameters for a gas with EOS `eos` (fields relative to the scheme).
    pub fn validate(&self, eos: &Eos) -> Checked {
        match self {
            SchemeSpec::Original(p) | SchemeSpec::OriginalGradH(p) => p.validate(),
            SchemeSpec::Modern(p) => p.validate(eos),
            SchemeSpec::PressureEnergy(p) => {
                if !eos.has_energy() {
                    return Err(Invalid::new(
                        "kind",
                        "pressure-energy needs an ideal-gas EOS (its pressure is a sum of m u)",
                    ));
                }
                p.validate(eos)
            }
        }
    }
}

/// Hands the scheme `spec` names, for kernel `K` and EOS `eos`, to `f` as its own type.
pub fn visit<V: Vector, K: Kernel, F: SchemeVisitor<V>>(spec: &SchemeSpec, eos: Eos, hfact: f64, f: F) -> F::Out {
    match spec {
        SchemeSpec::Original(p) => original::visit::<V, K, F>(p, false, eos, hfact, f),
        SchemeSpec::OriginalGradH(p) => original::visit::<V, K, F>(p, true, eos, hfact, f),
        SchemeSpec::Modern(p) => modern::visit::<V, K, F>(p, eos, hfact, f),
        SchemeSpec::PressureEnergy(p) => pressure_energy::visit::<V, K, F>(p, eos, hfact, f),
    }
}
