//! Physical units of a scene (`[units]`): the names of its length, mass, time and energy units,
//! which the recording writes next to its series and axes. They are labels: the solver never
//! converts anything, and every tolerance and floor in it is relative (scale-free), so a scene
//! rescaled to other units gives the same dimensionless result (tested on Sedov in
//! `tests/units.rs`). A scene without `[units]` is in dimensionless simulation units.
//!
//! Declared without keys, `[units]` means SI: metre, kilogram, second, joule. The energy unit must
//! be mass x length^2 / time^2 of the others (the joule for SI); in d < 3 dimensions masses and
//! energies are per unit length^(3-d) of the missing directions, so the density is labelled
//! mass / length^d and the pressure energy / length^d (the pascal for SI in 3D).

use serde::{Deserialize, Serialize};

use crate::error::{Checked, check};

/// The units of a scene's numbers (labels only; see the module docs).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// Length unit (default "m").
    #[serde(default = "metre")]
    pub length: String,
    /// Mass unit (default "kg").
    #[serde(default = "kilogram")]
    pub mass: String,
    /// Time unit (default "s").
    #[serde(default = "second")]
    pub time: String,
    /// Energy unit, mass x length^2 / time^2 (default "J").
    #[serde(default = "joule")]
    pub energy: String,
}

fn metre() -> String {
    "m".into()
}
fn kilogram() -> String {
    "kg".into()
}
fn second() -> String {
    "s".into()
}
fn joule() -> String {
    "J".into()
}

impl Default for Units {
    /// SI: metre, kilogram, second, joule.
    fn default() -> Self {
        Units { length: metre(), mass: kilogram(), time: second(), energy: joule() }
    }
}

/// A physical quantity the recording labels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// A length (positions, h, radii, semi-axes).
    Length,
    /// A time (dt).
    Time,
    /// A mass.
    Mass,
    /// An energy (kinetic, internal, total).
    Energy,
    /// A speed.
    Speed,
    /// Mass density, mass / length^d.
    Density,
    /// Pressure, energy / length^d.
    Pressure,
    /// Linear momentum, mass x length / time.
    Momentum,
    /// Angular momentum, mass x length^2 / time.
    AngularMomentum,
    /// Internal energy per unit mass, energy / mass.
    SpecificEnergy,
    /// A pure number (neighbour counts, errors).
    Dimensionless,
}

impl Units {
    /// Whether these are the SI units (metre, kilogram, second, joule).
    pub fn is_si(&self) -> bool {
        *self == Units::default()
    }

    /// Checks that every unit has a name (one line of text).
    pub fn validate(&self) -> Checked {
        for (field, name) in
            [("length", &self.length), ("mass", &self.mass), ("time", &self.time), ("energy", &self.energy)]
        {
            check(!name.trim().is_empty() && !name.contains('\n'), field, || {
                "must be a non-empty unit name on one line".to_string()
            })?;
        }
        Ok(())
    }

    /// The unit of `q` in `dim` dimensions, e.g. "kg/m^3" for a density in 3D; empty for a pure
    /// number.
    pub fn label(&self, q: Quantity, dim: usize) -> String {
        let (l, m, t, e) = (&self.length, &self.mass, &self.time, &self.energy);
        let l_d = power(l, dim);
        match q {
            Quantity::Length => l.clone(),
            Quantity::Time => t.clone(),
            Quantity::Mass => m.clone(),
            Quantity::Energy => e.clone(),
            Quantity::Speed => format!("{l}/{t}"),
            Quantity::Density => format!("{m}/{l_d}"),
            Quantity::Pressure if self.is_si() && dim == 3 => "Pa".into(),
            Quantity::Pressure => format!("{e}/{l_d}"),
            Quantity::Momentum => format!("{m} {l}/{t}"),
            Quantity::AngularMomentum => format!("{m} {}/{t}", power(l, 2)),
            Quantity::SpecificEnergy => format!("{e}/{m}"),
            Quantity::Dimensionless => String::new(),
        }
    }

    /// `name [unit]`, or `name` alone for a pure number.
    pub fn labelled(&self, name: &str, q: Quantity, dim: usize) -> String {
        match self.label(q, dim) {
            u if u.is_empty() => name.to_string(),
            u => format!("{name} [{u}]"),
        }
    }
}

/// `u^p` ("m", "m^2", "m^3").
fn power(u: &str, p: usize) -> String {
    if p == 1 { u.to_string() } else { format!("{u}^{p}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declared_without_keys_is_si() -> Result<(), String> {
        let u: Units = toml::from_str("").map_err(|e| e.to_string())?;
        assert!(u.is_si());
        assert_eq!(u.label(Quantity::Density, 3), "kg/m^3");
        assert_eq!(u.label(Quantity::Density, 2), "kg/m^2");
        assert_eq!(u.label(Quantity::Pressure, 3), "Pa");
        assert_eq!(u.label(Quantity::Pressure, 2), "J/m^2");
        assert_eq!(u.label(Quantity::Speed, 3), "m/s");
        assert_eq!(u.label(Quantity::AngularMomentum, 3), "kg m^2/s");
        assert_eq!(u.labelled("dt", Quantity::Time, 3), "dt [s]");
        assert_eq!(u.labelled("neighbours/mean", Quantity::Dimensionless, 3), "neighbours/mean");
        Ok(())
    }

    #[test]
    fn other_units_and_refusals() -> Result<(), String> {
        let u: Units = toml::from_str("length = \"km\"\ntime = \"ms\"").map_err(|e| e.to_string())?;
        assert!(!u.is_si());
        assert_eq!(u.label(Quantity::Speed, 1), "km/ms");
        assert_eq!(u.label(Quantity::Pressure, 3), "J/km^3");
        assert!(toml::from_str::<Units>("furlong = \"f\"").is_err());
        let blank = Units { mass: " ".into(), ..Units::default() };
        let msg = blank.validate().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(msg.contains("mass"), "{msg}");
        Ok(())
    }
}
