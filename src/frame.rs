//! What an observer (the Rerun recorder, the snapshot writer, verify, a test, an example) sees of
//! one step: a self-contained, dimension-free copy of the particle state and the step's
//! diagnostics.
//!
//! The per-particle fields come from one table, [`FIELDS`] (as SWIFT's `hydro_io.h` lists a
//! scheme's outputs): it names each field once, and feeds the frame's columns, the snapshot
//! columns (DESIGN 9), `--color-by` and the fields shown on hover. A new field is one entry here
//! and one line in the scheme that fills it.
//!
//! The solver builds a [`Frame`] only on the steps that are observed, so a headless run pays
//! nothing.

/// A per-particle field an observer can see.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldDef {
    /// Name: the snapshot column, the `--color-by` value, the hover label.
    pub name: &'static str,
    /// What it is, with its units (simulation units unless the scene declares physical ones).
    pub description: &'static str,
    /// Whether it is a snapshot column (DESIGN 9 fixes which: density, pressure, h and u).
    pub in_snapshot: bool,
}

/// Mass density rho (mass / length^d).
pub const DENSITY: FieldDef =
    FieldDef { name: "density", description: "mass density rho (mass / length^d)", in_snapshot: true };
/// Pressure P (mass / (length^(d-2) time^2); density x velocity^2).
pub const PRESSURE: FieldDef =
    FieldDef { name: "pressure", description: "pressure P (density x velocity^2)", in_snapshot: true };
/// Smoothing length h (length).
pub const H: FieldDef = FieldDef { name: "h", description: "smoothing length h (length)", in_snapshot: true };
/// Speed |v| (length / time).
pub const SPEED: FieldDef = FieldDef { name: "speed", description: "speed |v| (length / time)", in_snapshot: false };
/// Internal energy per unit mass u (velocity^2), where the scene integrates it.
pub const U: FieldDef =
    FieldDef { name: "u", description: "internal energy per unit mass u (velocity^2)", in_snapshot: true };
/// Artificial-viscosity coefficient alpha (dimensionless), where a switch evolves it.
pub const ALPHA: FieldDef =
    FieldDef { name: "alpha", description: "artificial-viscosity alpha (dimensionless)", in_snapshot: false };

/// Every field a scene can have, in the order of the snapshot columns and the hover list.
pub const FIELDS: &[FieldDef] = &[DENSITY, PRESSURE, H, SPEED, U, ALPHA];

/// The field called `name`.
pub fn field(name: &str) -> Option<FieldDef> {
    FIELDS.iter().copied().find(|f| f.name == name)
}

/// The names of every field, `a|b|c` (for messages).
pub fn field_names() -> String {
    FIELDS.iter().map(|f| f.name).collect::<Vec<_>>().join("|")
}

/// Conservation and extent diagnostics of one step (simulation units throughout).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Diagnostics {
    /// Step number (0 = initial state).
    pub step: u64,
    /// Simulation time.
    pub time: f64,
    /// The timestep that led to this state (0 at step 0).
    pub dt: f64,
    /// Kinetic energy, sum m v^2 / 2.
    pub kinetic: f64,
    /// Internal (thermal or elastic) energy: sum m u, or for a barotropic gas sum m K rho^(gamma-1)/(gamma-1).
    pub internal: f64,
    /// kinetic + internal.
    pub total: f64,
    /// |sum m v|.
    pub momentum: f64,
    /// |sum m r x v| about the origin (in 2D the z component; 0 in 1D).
    pub angular_momentum: f64,
    /// Minimum particle density.
    pub density_min: f64,
    /// Maximum particle density.
    pub density_max: f64,
    /// Minimum smoothing length.
    pub h_min: f64,
    /// Maximum smoothing length.
    pub h_max: f64,
    /// Mean number of neighbours inside the particle's own kernel support (self included).
    pub neighbours_mean: f64,
    /// Radius about the centre of mass that encloses 99% of the mass.
    pub front_radius: f64,
    /// Fraction of the particles that took a step to reach this state (1 under global
    /// stepping and at step 0).
    #[serde(skip)]
    pub active_fraction: f64,
    /// Particle updates so far: the sum over steps of the particles active in each.
    #[serde(skip)]
    pub updates: u64,
    /// Energy booked to u so far by individual stepping (sum m of the kicks' kinetic work less
    /// their change of |v|^2/2; see `solver::individual`): what the kick–drift–kick kicks would
    /// otherwise have lost or gained, the integrator's own energy error. 0 under global stepping.
    #[serde(skip)]
    pub booked: f64,
    /// Energy of the ambient gas a growing box has added so far (`[growth]`; 0 otherwise): the
    /// change of the total energy that is not the run's error.
    #[serde(skip)]
    pub added: f64,
}

/// The values of one field, one a particle, in particle order.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Which field.
    pub field: FieldDef,
    /// Its values.
    pub values: Vec<f64>,
}

/// One observed step of one scene.
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// Dimension of the scene (1, 2 or 3).
    pub dim: usize,
    /// Particle identities (index at creation), in particle order.
    pub ids: Vec<u32>,
    /// Particle positions; components past `dim` are zero.
    pub positions: Vec<[f64; 3]>,
    /// Particle velocities; components past `dim` are zero.
    pub velocities: Vec<[f64; 3]>,
    /// Particle masses.
    pub masses: Vec<f64>,
    /// The fields the scene has, in [`FIELDS`] order.
    pub columns: Vec<Column>,
    /// Diagnostics of the step.
    pub diagnostics: Diagnostics,
    /// Individual stepping: entry k counts the particles whose step is dt_max / 2^k (k = 0:
    /// dt_max), up to the shortest step in use; empty under global stepping.
    pub timebins: Vec<u64>,
}

impl Frame {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// The values of the field called `name`, if the scene has it.
    pub fn values(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().find(|c| c.field.name == name).map(|c| c.values.as_slice())
    }
    /// Densities (every scene has them; empty for a frame without columns).
    pub fn density(&self) -> &[f64] {
        self.values(DENSITY.name).unwrap_or(&[])
    }
    /// Smoothing lengths (every scene has them; empty for a frame without columns).
    pub fn h(&self) -> &[f64] {
        self.values(H.name).unwrap_or(&[])
    }
    /// Simulation time.
    pub fn time(&self) -> f64 {
        self.diagnostics.time
    }
    /// Step number.
    pub fn step(&self) -> u64 {
        self.diagnostics.step
    }
    /// The coordinate exact solutions depend on: signed x in 1D, |r| about the origin otherwise.
    pub fn coordinate(&self, i: usize) -> f64 {
        let p = self.positions[i];
        if self.dim == 1 { p[0] } else { (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_names_are_unique_and_the_snapshot_ones_are_the_contract() {
        let mut names: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), FIELDS.len());
        let snap: Vec<&str> = FIELDS.iter().filter(|f| f.in_snapshot).map(|f| f.name).collect();
        assert_eq!(snap, ["density", "pressure", "h", "u"]);
    }
}
