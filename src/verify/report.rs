//! The verification report: the human table, the contract's JSON lines (DESIGN 10) and the
//! `blastwave verify` command.

use serde::Serialize;

use super::cases::{JOULES_PER_KILOTON, check_overrides, select};
use super::metrics::{MOMENTUM_REL_BOUND, ObservedOrders};
use super::runner::{Outcome, convergence, observed_orders, run_case};
use crate::error::{Error, Result};
use crate::scene::overrides::{self, Override};
use crate::solver::RunOptions;

/// One line of `blastwave verify --json` (DESIGN 10: exactly these keys, and, extended
/// compatibly after them, `yield_kt` on the lines of the cases that fit a blast energy:
/// trinity-3d).
#[derive(Clone, Debug, Serialize)]
pub struct JsonLine<'a> {
    /// Case name.
    pub case: &'a str,
    /// Dimension.
    pub dim: usize,
    /// Particles.
    pub particles: usize,
    /// End time.
    pub t_end: f64,
    /// Steps.
    pub steps: u64,
    /// Wall-clock seconds.
    pub wall_s: f64,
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
    /// Whether every bound holds.
    pub pass: bool,
    /// The blast energy fitted to the shock radii, in kilotons of TNT (trinity-3d only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yield_kt: Option<f64>,
}

impl Outcome {
    /// The contract JSON line of this outcome.
    pub fn json(&self) -> JsonLine<'_> {
        let m = &self.metrics;
        let finite = |x: Option<f64>| x.filter(|v| v.is_finite());
        JsonLine {
            case: &self.case,
            dim: self.dim,
            particles: self.particles,
            t_end: self.t_end,
            steps: self.steps,
            wall_s: self.wall_s,
            l1_density: finite(m.l1_density),
            l1_velocity: finite(m.l1_velocity),
            front_radius_rel_err: finite(m.front_radius_rel_err),
            energy_rel_err: finite(m.energy_rel_err),
            momentum_abs_err: finite(m.momentum_abs_err),
            pass: self.pass,
            yield_kt: finite(m.fitted_energy).map(|e| e / JOULES_PER_KILOTON),
        }
    }
}

fn fmt_opt(x: Option<f64>, signed: bool) -> String {
    match x {
        Some(v) if signed => format!("{v:+.2e}"),
        Some(v) => format!("{v:.2e}"),
        None => "-".into(),
    }
}

/// The header of the human table.
pub fn table_header() -> String {
    format!(
        "{:<12} {:>3} {:>7} {:>6} {:>8}  {:>19} {:>19} {:>19} {:>19} {:>9}  {}",
        "case",
        "dim",
        "N",
        "steps",
        "wall s",
        "L1 rho (bound)",
        "L1 v (bound)",
        "front err (bound)",
        "dE/E (bound)",
        "|dP|",
        "result"
    )
}

/// One row of the human table.
pub fn table_row(o: &Outcome) -> String {
    let m = &o.metrics;
    let b = &o.bounds;
    let pair = |v: Option<f64>, bound: Option<f64>, signed: bool| match (v, bound) {
        (None, None) => "-".to_string(),
        (v, Some(bd)) => format!("{} ({:.1e})", fmt_opt(v, signed), bd),
        (v, None) => fmt_opt(v, signed),
    };
    let verdict = if o.pass { "pass".to_string() } else { format!("FAIL: {}", o.reason.as_deref().unwrap_or("?")) };
    format!(
        "{:<12} {:>3} {:>7} {:>6} {:>8.2}  {:>19} {:>19} {:>19} {:>19} {:>9}  {}",
        o.case,
        o.dim,
        o.particles,
        o.steps,
        o.wall_s,
        pair(m.l1_density, b.l1_density, false),
        pair(m.l1_velocity, b.l1_velocity, false),
        pair(m.front_radius_rel_err, b.front_radius_rel_err, true),
        pair(m.energy_rel_err, b.energy_rel_err, true),
        fmt_opt(m.momentum_abs_err, false),
        verdict
    )
}

/// The line under a row of a case that fits a blast energy: the yield against the deposited
/// energy (in kilotons of TNT: the case is in SI units); `None` for the other cases.
pub fn yield_row(o: &Outcome) -> Option<String> {
    let m = &o.metrics;
    let fitted = m.fitted_energy?;
    let err = m.energy_fit_rel_err.map(|e| format!(" ({:+.1}%", 100.0 * e)).unwrap_or_default();
    let bound = o
        .bounds
        .energy_fit_rel_err
        .map(|b| format!(", bound {:.0}%)", 100.0 * b))
        .unwrap_or_else(|| if err.is_empty() { String::new() } else { ")".into() });
    Some(format!(
        "{:<12} fitted yield {:.2} kt = {fitted:.3e} J{err}{bound}, from the shock radii by the Sedov law",
        o.case,
        fitted / JOULES_PER_KILOTON
    ))
}

/// One line of the convergence summary of a case.
pub fn orders_row(case: &str, o: &ObservedOrders) -> String {
    let f = |x: Option<f64>| x.map(|v| format!("{v:+.2}")).unwrap_or_else(|| "-".into());
    format!(
        "{case:<12} observed order: L1 rho {}, L1 v {}, front {}, energy {}",
        f(o.l1_density),
        f(o.l1_velocity),
        f(o.front_radius_rel_err),
        f(o.energy_rel_err)
    )
}

/// `blastwave verify`: runs the named cases (all if none) at `resolution` particles (default: the
/// presets'), or each at [`super::CONVERGENCE_LEVELS`] resolutions with `convergence`, and prints the
/// table, or with `json` the contract's JSON lines (DESIGN 10; the convergence orders then go to
/// `log`). `overrides` (`--set`) change every case's preset before it runs (refused with exit 2
/// before anything runs if one does not apply); the output is the same, a note on `log` says
/// what was changed. Returns whether every run passed.
pub fn command(
    names: &[String],
    resolution: Option<u64>,
    study: bool,
    json: bool,
    overrides: &[Override],
    out: &mut dyn std::io::Write,
    log: &mut dyn std::io::Write,
) -> Result<bool> {
    if resolution == Some(0) {
        return Err(Error::input("--resolution must be at least 1"));
    }
    let cases = select(names)?;
    check_overrides(&cases, overrides)?;
    let io = |e: std::io::Error| Error::Io { context: "writing the verification table".into(), source: e };
    if !overrides.is_empty() {
        writeln!(log, "verify with --set {} (bounds as for the presets)", overrides::list(overrides)).map_err(io)?;
    }
    if !json {
        writeln!(out, "{}", table_header()).map_err(io)?;
    }
    let opts = RunOptions::default();
    let mut all_pass = true;
    let mut summary = Vec::new();
    for case in cases {
        let runs = if study {
            convergence(case, resolution, overrides, &opts)
        } else {
            vec![run_case(case, resolution, overrides, &opts)]
        };
        for o in &runs {
            all_pass &= o.pass;
            if json {
                let line = serde_json::to_string(&o.json())
                    .map_err(|e| Error::Io { context: "JSON".into(), source: std::io::Error::other(e.to_string()) })?;
                writeln!(out, "{line}").map_err(io)?;
                if let Some(why) = &o.reason {
                    writeln!(log, "{}: {why}", o.case).map_err(io)?;
                }
            } else {
                writeln!(out, "{}", table_row(o)).map_err(io)?;
                if let Some(line) = yield_row(o) {
                    writeln!(out, "{line}").map_err(io)?;
                }
            }
            out.flush().map_err(io)?;
        }
        if study && runs.len() > 1 {
            summary.push(orders_row(case.name, &observed_orders(case.dim, &runs)));
        }
    }
    let notes: &mut dyn std::io::Write = if json { log } else { out };
    if !summary.is_empty() {
        writeln!(notes, "\nobserved orders of convergence (error ∝ dx^p, least squares over the resolutions):")
            .map_err(io)?;
        for line in &summary {
            writeln!(notes, "{line}").map_err(io)?;
        }
    }
    if !json {
        writeln!(
            out,
            "\nbounds: stated at the preset resolution, scaled by (dx/dx_ref)^p for a coarser run; momentum to {MOMENTUM_REL_BOUND:.0e} of sum m|v|"
        )
        .map_err(io)?;
        writeln!(out, "{}", if all_pass { "all cases pass" } else { "some cases FAIL" }).map_err(io)?;
    }
    Ok(all_pass)
}
