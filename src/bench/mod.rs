//! Work–precision benchmark (DESIGN 10): every verification case at several resolutions and in
//! several variants of the method, timed and measured against its exact solution.
//!
//! Output, under `--out DIR`:
//! - `work-precision.csv`: one row a run, columns [`CSV_COLUMNS`] (`case, variant, particles,
//!   steps, wall_s, cpu_s, us_per_particle_step, l1_density, ...`); an empty field is a metric that
//!   does not apply or a run that failed (then `error` says why).
//! - `work-precision.svg` and `work-precision.png`: run time against L1 density error, log–log,
//!   one panel a case and one line a variant. The labels are drawn with DejaVu Sans embedded in
//!   the binary (the `dejavu` crate), registered with plotters' `ab_glyph` text renderer, so the
//!   PNG has its text on a machine with no fonts installed; the SVG carries its text as `<text>`.
//!
//! What the timings mean: `wall_s` is the wall-clock time of the run (building the particles,
//! the initial h iteration and every step; not the comparison with the exact solution).
//! `cpu_s` is the CPU time the whole process used meanwhile, user + system, summed over all
//! threads ([`crate::cputime::process_cpu_seconds`]): about `threads x wall_s` when the pair loops keep every
//! worker busy, less where the serial parts (tree build, integrator, diagnostics) dominate.
//! `us_per_particle_step` = 1e6 wall_s / particle_updates (particles x steps under global
//! stepping; under individual stepping only the particles that took each step count).
//!
//! Files: [`variants`] (the variants of the method), [`runner`] (the runs and their rows, the CSV),
//! [`plot`] (the work–precision plot), [`search_table`] (the original study's neighbour-search
//! table), [`scaling`] (`bench --scaling`: CPU per step and peak RSS against N, in child
//! processes).
//!
//! The original study's neighbour-search table (time per step at N = 1000, 2000, 5000 in 2D,
//! brute force against the cell list) is rerun on `square-2d` ([`neighbour_table`]).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::scene::overrides::{self, Override};
use crate::verify::{self, CASES, Case};

pub mod plot;
pub mod runner;
pub mod scaling;
pub mod search_table;
pub mod variants;

pub use plot::write_plots;
pub use runner::{CSV_COLUMNS, Row, resolutions, run_all, write_csv};
pub use search_table::{neighbour_table, neighbour_table_text};
pub use variants::{VARIANTS, Variant};

/// The machine, for the record: CPU model, cores, worker threads.
pub fn machine_description() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    format!("{cpu}, {cores} cores, {} worker threads", rayon::current_num_threads())
}

/// Summary of the rows: per case and variant, the observed order of the L1 density error and the
/// error and time at the finest resolution.
pub fn summary_text(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<12} {:<20} {:>7} {:>10} {:>10} {:>8} {:>8}  {:>10}",
        "case", "variant", "N max", "L1 rho", "L1 v", "wall s", "us/p/s", "order rho"
    );
    for case in CASES {
        for v in VARIANTS {
            let mut mine: Vec<&Row> = rows.iter().filter(|r| r.case == case.name && r.variant == v.name).collect();
            if mine.is_empty() {
                continue;
            }
            mine.sort_by_key(|r| r.particles);
            let Some(top) = mine.last() else { continue };
            let pts: Vec<(usize, f64)> = mine.iter().filter_map(|r| r.l1_density.map(|e| (r.particles, e))).collect();
            let order = verify::observed_order(case.dim, &pts);
            let f = |x: Option<f64>| x.map(|v| format!("{v:.2e}")).unwrap_or_else(|| "-".into());
            let note =
                if top.finished() { String::new() } else { format!("  ({})", top.error.as_deref().unwrap_or("")) };
            let _ = writeln!(
                s,
                "{:<12} {:<20} {:>7} {:>10} {:>10} {:>8.2} {:>8} {:>10}{}",
                case.name,
                v.name,
                top.particles,
                f(top.l1_density),
                f(top.l1_velocity),
                top.wall_s,
                top.us_per_particle_step.map(|x| format!("{x:.2}")).unwrap_or_else(|| "-".into()),
                order.map(|p| format!("{p:+.2}")).unwrap_or_else(|| "-".into()),
                note
            );
        }
    }
    s
}

/// `blastwave bench`: runs everything, writes `work-precision.csv`, the plot and
/// `neighbour-search.csv` into `dir`, and prints the summary and the original study's table (or
/// with `json` the rows as JSON lines); progress goes to `log`. `overrides` (`--set`) change every
/// case's preset before its variants (refused with exit 2 before anything runs if one does not
/// apply); the files keep their columns.
pub fn command(
    quick: bool,
    json: bool,
    dir: &Path,
    overrides: &[Override],
    out: &mut dyn std::io::Write,
    log: &mut dyn std::io::Write,
) -> Result<()> {
    let io = |e: std::io::Error| Error::Io { context: "writing the benchmark output".into(), source: e };
    let cases: Vec<&Case> = CASES.iter().collect();
    verify::check_overrides(&cases, overrides)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::input(format!("--out {}: cannot create the directory: {e}", dir.display())))?;
    let csv = dir.join("work-precision.csv");
    // refuse an unwritable directory before the long run
    std::fs::write(&csv, "").map_err(|e| Error::input(format!("--out {}: cannot write: {e}", dir.display())))?;
    plot::register_font()?;
    let machine = machine_description();
    writeln!(log, "bench ({}) on {machine}", if quick { "quick" } else { "full" }).map_err(io)?;
    if !overrides.is_empty() {
        writeln!(log, "with --set {} on every case's preset", overrides::list(overrides)).map_err(io)?;
    }
    let started = Instant::now();
    let rows = run_all(&cases, quick, overrides, |r| {
        let f = |x: Option<f64>| x.map(|v| format!("{v:.2e}")).unwrap_or_else(|| "-".into());
        let _ = writeln!(
            log,
            "  {:<12} {:<20} N {:>6} steps {:>5} {:>7.2} s  L1 rho {}{}",
            r.case,
            r.variant,
            r.particles,
            r.steps,
            r.wall_s,
            f(r.l1_density),
            if r.finished() { String::new() } else { format!("  ({})", r.error.as_deref().unwrap_or("")) }
        );
    });
    write_csv(&csv, &rows)?;
    let title = format!("blastwave work–precision: run time against L1 density error ({machine})");
    let (svg, png) = write_plots(dir, &rows, &title)?;
    let steps = if quick { 5 } else { 20 };
    let table = neighbour_table(steps)?;
    let mut search_csv = String::from("particles,method,steps,ms_per_step\n");
    for t in &table {
        let _ = writeln!(search_csv, "{},{},{},{:.4}", t.particles, t.method, t.steps, t.ms_per_step);
    }
    let search_path = dir.join("neighbour-search.csv");
    std::fs::write(&search_path, search_csv)
        .map_err(|e| Error::Io { context: format!("writing {}", search_path.display()), source: e })?;
    if json {
        write_json_lines(out, &rows)?;
    } else {
        writeln!(out, "{}", summary_text(&rows)).map_err(io)?;
        writeln!(out, "{}", neighbour_table_text(&table)).map_err(io)?;
    }
    writeln!(
        log,
        "wrote {}, {}, {} and {} in {:.0} s",
        csv.display(),
        svg.display(),
        png.display(),
        search_path.display(),
        started.elapsed().as_secs_f64()
    )
    .map_err(io)?;
    Ok(())
}

/// Writes each row as one JSON line (`--json`).
pub(crate) fn write_json_lines<T: serde::Serialize>(out: &mut dyn std::io::Write, rows: &[T]) -> Result<()> {
    for r in rows {
        let line = serde_json::to_string(r)
            .map_err(|e| Error::Io { context: "JSON".into(), source: std::io::Error::other(e.to_string()) })?;
        writeln!(out, "{line}").map_err(|e| Error::Io { context: "writing the benchmark output".into(), source: e })?;
    }
    Ok(())
}
