//! The benchmark's runs: every case at several resolutions in every variant, one [`Row`] a run,
//! and `work-precision.csv`.

use std::path::Path;

use serde::Serialize;

use super::variants::VARIANTS;
use crate::error::{Error, Result};
use crate::scene::overrides::Override;
use crate::solver::RunOptions;
use crate::verify::{self, Case, Outcome};

/// Resolutions of a case: `levels` particle counts, the spacing shrinking by
/// [`verify::CONVERGENCE_SPACING_RATIO`] a level, the finest at `top_fraction` of the preset's
/// count (1D cases are cheap: their finest is the preset's own). Levels under the case's
/// [`Case::fewest_particles`] are left out (sedov-3d: 11,585 and 32,768 of the full bench's
/// four, 8192 of the quick one's three), so that the bench's cost stays what it was; `verify
/// --convergence`, which needs its four levels for the orders, moves its ladder finer instead.
pub fn resolutions(case: &Case, quick: bool) -> Vec<u64> {
    let Some(n_ref) = case.reference_particles() else { return Vec::new() };
    let (levels, fraction) = match (quick, case.dim) {
        (_, 1) => (4, 1.0),
        (true, _) => (3, 0.25),
        (false, _) => (4, 1.0),
    };
    let fewest = case.fewest_particles();
    verify::convergence_counts(case.dim, n_ref * fraction, levels).into_iter().filter(|&n| n >= fewest).collect()
}

/// Columns of `work-precision.csv` (the first eight are the contract's, DESIGN 10).
pub const CSV_COLUMNS: &[&str] = &[
    "case",
    "variant",
    "particles",
    "steps",
    "wall_s",
    "cpu_s",
    "us_per_particle_step",
    "l1_density",
    "l1_velocity",
    "front_radius_rel_err",
    "energy_rel_err",
    "momentum_abs_err",
    "particle_updates",
    "pass",
    "threads",
    "error",
];

/// One run of the benchmark.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Verification case.
    pub case: String,
    /// Variant name.
    pub variant: String,
    /// Particles.
    pub particles: usize,
    /// Steps to t_end.
    pub steps: u64,
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// CPU seconds, all threads.
    pub cpu_s: f64,
    /// Wall-clock microseconds per particle update (a particle's step: under global stepping
    /// every particle every step).
    pub us_per_particle_step: Option<f64>,
    /// L1 density error.
    pub l1_density: Option<f64>,
    /// L1 velocity error.
    pub l1_velocity: Option<f64>,
    /// Front radius relative error.
    pub front_radius_rel_err: Option<f64>,
    /// Energy relative error.
    pub energy_rel_err: Option<f64>,
    /// Momentum absolute error.
    pub momentum_abs_err: Option<f64>,
    /// Particle updates: the sum over steps of the particles that took a step.
    pub particle_updates: u64,
    /// Within the case's bounds at this resolution.
    pub pass: bool,
    /// Worker threads.
    pub threads: usize,
    /// Why the run did not finish or failed its bounds.
    pub error: Option<String>,
}

impl Row {
    fn from_outcome(o: &Outcome, variant: &str) -> Row {
        let m = &o.metrics;
        let work = o.updates as f64;
        Row {
            case: o.case.clone(),
            variant: variant.to_string(),
            particles: o.particles,
            steps: o.steps,
            wall_s: o.wall_s,
            cpu_s: o.cpu_s,
            us_per_particle_step: (work > 0.0).then(|| o.wall_s * 1e6 / work),
            l1_density: m.l1_density,
            l1_velocity: m.l1_velocity,
            front_radius_rel_err: m.front_radius_rel_err,
            energy_rel_err: m.energy_rel_err,
            momentum_abs_err: m.momentum_abs_err,
            particle_updates: o.updates,
            pass: o.pass,
            threads: rayon::current_num_threads(),
            error: o.reason.clone(),
        }
    }

    /// Whether the run reached t_end (its metrics exist).
    pub fn finished(&self) -> bool {
        self.l1_density.is_some() || self.l1_velocity.is_some()
    }

    /// The row as CSV fields, in [`CSV_COLUMNS`] order.
    pub fn csv(&self) -> String {
        let f = |x: Option<f64>| x.map(|v| format!("{v:e}")).unwrap_or_default();
        let err = self.error.as_deref().unwrap_or("").replace('"', "'");
        format!(
            "{},{},{},{},{:.4},{:.2},{},{},{},{},{},{},{},{},{},\"{}\"",
            self.case,
            self.variant,
            self.particles,
            self.steps,
            self.wall_s,
            self.cpu_s,
            self.us_per_particle_step.map(|v| format!("{v:.4}")).unwrap_or_default(),
            f(self.l1_density),
            f(self.l1_velocity),
            f(self.front_radius_rel_err),
            f(self.energy_rel_err),
            f(self.momentum_abs_err),
            self.particle_updates,
            self.pass,
            self.threads,
            err
        )
    }
}

/// Runs every case in every variant at every resolution of [`resolutions`], each case's preset
/// first changed by `overrides` (`--set`; the variant then changes it further); `progress` is
/// told about each row as it is done.
pub fn run_all(cases: &[&Case], quick: bool, overrides: &[Override], mut progress: impl FnMut(&Row)) -> Vec<Row> {
    let mut rows = Vec::new();
    for case in cases {
        let counts = resolutions(case, quick);
        if counts.is_empty() {
            // the preset is missing: one row that says so
            let row =
                Row::from_outcome(&verify::run_case(case, None, overrides, &RunOptions::default()), VARIANTS[0].name);
            progress(&row);
            rows.push(row);
            continue;
        }
        for n in counts {
            for v in VARIANTS {
                let mut opts = RunOptions::default();
                let mut scene = match case.scene_with(Some(n), overrides) {
                    Ok(s) => s,
                    Err(why) => {
                        let row = Row {
                            error: Some(why),
                            ..Row::from_outcome(&verify::run_case(case, Some(n), overrides, &opts), v.name)
                        };
                        progress(&row);
                        rows.push(row);
                        continue;
                    }
                };
                if (v.apply)(&mut scene, &mut opts).is_err() {
                    continue;
                }
                let o = verify::run_scene(case, &scene, &opts);
                let row = Row::from_outcome(&o, v.name);
                progress(&row);
                rows.push(row);
            }
        }
    }
    rows
}

/// Writes `work-precision.csv`.
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<()> {
    write_table(path, CSV_COLUMNS, rows.iter().map(Row::csv))
}

/// Writes a CSV file: the header `columns`, then one line a row.
pub(crate) fn write_table(path: &Path, columns: &[&str], lines: impl Iterator<Item = String>) -> Result<()> {
    let mut text = columns.join(",");
    text.push('\n');
    for line in lines {
        text.push_str(&line);
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| Error::Io { context: format!("writing {}", path.display()), source: e })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolutions_leave_out_the_counts_a_case_refuses() {
        let sedov = verify::case("sedov-3d").expect("case");
        assert_eq!(resolutions(sedov, false), [11585, 32768]);
        assert_eq!(resolutions(sedov, true), [8192]);
        for n in resolutions(sedov, false) {
            sedov.scene(Some(n)).expect("runs");
        }
        // a case without a floor keeps every level
        let ball = verify::case("gas-ball-3d").expect("case");
        assert_eq!(resolutions(ball, false).len(), 4);
        assert_eq!(resolutions(ball, true).len(), 3);
    }
}
