//! `blastwave bench --scaling`: CPU time per step and peak memory of `cloud-3d` against the
//! particle count, each run in a child process of its own.
//!
//! Every point is two child runs of the current binary, `blastwave run cloud-3d --particles N
//! --max-steps K --headless --threads T`, one with K1 steps and one with K2: the CPU time of a
//! step is (CPU of K2 steps - CPU of K1 steps) / (K2 - K1), so building the particles and the
//! initial h iteration cancel out. Both figures are measured from outside the child:
//! - CPU: user + system time of the child, all its threads, as the kernel adds it to this
//!   process's `cutime` + `cstime` (fields 16 and 17 of /proc/self/stat) when the child is reaped;
//!   resolution 10 ms (USER_HZ). Nothing else is reaped meanwhile: the runs are sequential.
//! - peak RSS: the child's `VmHWM` (the high-water mark of its resident set) from
//!   `/proc/<pid>/status`, read every [`POLL`] while it runs; the last reading before it exits is
//!   kept (a zombie has no memory map and no VmHWM line). The mark only grows, so a reading
//!   misses at most what the child allocated in its last [`POLL`], which is after its last step.
//!
//! No `unsafe` and no new dependency: only std's `Command` and /proc (Linux).
//!
//! The particle count and the steps are parsed from the child's summary line
//! (`cloud-3d: 49904 particles, 30 steps to t = ...`), since lattices round N to whole rows.
//!
//! Beside the sweep, the figure of issue 10 is measured as it defines it: `cloud-3d` at about
//! 50,000 particles, (CPU of 30 steps - CPU of 10 steps) / 20 / N, in µs per particle-step.

use std::fmt::Write as _;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use plotters::prelude::*;
use serde::Serialize;

use crate::cputime::USER_HZ;
use crate::error::{Error, Result};

/// The scene of the sweep.
pub const SCENE: &str = "cloud-3d";

/// How often the child's VmHWM is read.
pub const POLL: Duration = Duration::from_millis(5);

/// Particle counts of the sweep (`quick`: up to 1e5).
pub fn counts(quick: bool) -> Vec<u64> {
    let all = [1_000u64, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000];
    all.into_iter().filter(|&n| !quick || n <= 100_000).collect()
}

/// Steps (K1, K2) of the two runs of the sweep, the same at every N (the cloud expands, so the
/// cost of a step changes along a run: one window of steps keeps the points comparable). At
/// N = 1e3 the ten steps between them take about 0.2 CPU s, twenty ticks of the 10 ms clock.
pub const SWEEP_STEPS: (u64, u64) = (2, 12);

/// The issue-10 measurement: about this many particles ...
pub const ISSUE_PARTICLES: u64 = 50_000;
/// ... and these steps.
pub const ISSUE_STEPS: (u64, u64) = (10, 30);

/// What one child run reported and used.
#[derive(Clone, Debug, PartialEq)]
pub struct ChildRun {
    /// Particles (from its summary line).
    pub particles: usize,
    /// Steps taken (from its summary line).
    pub steps: u64,
    /// CPU seconds, user + system, all threads.
    pub cpu_s: f64,
    /// Wall-clock seconds from spawn to exit.
    pub wall_s: f64,
    /// Peak resident set (VmHWM), bytes.
    pub peak_rss_bytes: u64,
}

/// One point of the sweep: two child runs at the same N.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingRow {
    /// `sweep`, or `issue10` for the issue's 50k figure.
    pub series: String,
    /// Particles asked for (`--particles`).
    pub requested: u64,
    /// Particles the scene has.
    pub particles: usize,
    /// Steps of the short run.
    pub steps_short: u64,
    /// Steps of the long run.
    pub steps_long: u64,
    /// CPU seconds of the short run.
    pub cpu_short_s: f64,
    /// CPU seconds of the long run.
    pub cpu_long_s: f64,
    /// Wall seconds of the short run.
    pub wall_short_s: f64,
    /// Wall seconds of the long run.
    pub wall_long_s: f64,
    /// (CPU long - CPU short) / (steps long - steps short).
    pub cpu_s_per_step: f64,
    /// 1e6 cpu_s_per_step / particles.
    pub us_per_particle_step: f64,
    /// Peak RSS of the long run, MB (1e6 bytes).
    pub peak_rss_mb: f64,
    /// Peak RSS of the long run per particle, KB (1e3 bytes).
    pub kb_per_particle: f64,
    /// Worker threads of the children.
    pub threads: usize,
    /// Why the point could not be measured (the other fields are then 0).
    pub error: Option<String>,
}

/// Columns of `scaling.csv`.
pub const CSV_COLUMNS: &[&str] = &[
    "series",
    "requested",
    "particles",
    "steps_short",
    "steps_long",
    "cpu_short_s",
    "cpu_long_s",
    "wall_short_s",
    "wall_long_s",
    "cpu_s_per_step",
    "us_per_particle_step",
    "peak_rss_mb",
    "kb_per_particle",
    "threads",
    "error",
];

impl ScalingRow {
    /// The point from its two runs.
    pub fn from_runs(series: &str, requested: u64, short: &ChildRun, long: &ChildRun, threads: usize) -> ScalingRow {
        let dsteps = long.steps.saturating_sub(short.steps);
        let per_step = if dsteps > 0 { (long.cpu_s - short.cpu_s) / dsteps as f64 } else { f64::NAN };
        let n = long.particles.max(1) as f64;
        let rss_mb = long.peak_rss_bytes as f64 / 1e6;
        let error = (dsteps == 0).then(|| format!("both runs took {} steps (the scene ended early)", long.steps));
        ScalingRow {
            series: series.into(),
            requested,
            particles: long.particles,
            steps_short: short.steps,
            steps_long: long.steps,
            cpu_short_s: short.cpu_s,
            cpu_long_s: long.cpu_s,
            wall_short_s: short.wall_s,
            wall_long_s: long.wall_s,
            cpu_s_per_step: per_step,
            us_per_particle_step: per_step * 1e6 / n,
            peak_rss_mb: rss_mb,
            kb_per_particle: rss_mb * 1e3 / n,
            threads,
            error,
        }
    }

    /// A point that failed.
    pub fn failed(series: &str, requested: u64, threads: usize, why: String) -> ScalingRow {
        ScalingRow {
            series: series.into(),
            requested,
            particles: 0,
            steps_short: 0,
            steps_long: 0,
            cpu_short_s: 0.0,
            cpu_long_s: 0.0,
            wall_short_s: 0.0,
            wall_long_s: 0.0,
            cpu_s_per_step: 0.0,
            us_per_particle_step: 0.0,
            peak_rss_mb: 0.0,
            kb_per_particle: 0.0,
            threads,
            error: Some(why),
        }
    }

    /// Measured (no error).
    pub fn ok(&self) -> bool {
        self.error.is_none()
    }

    /// The row as CSV fields, in [`CSV_COLUMNS`] order.
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{:.2},{:.2},{:.3},{:.3},{:.5},{:.4},{:.1},{:.4},{},\"{}\"",
            self.series,
            self.requested,
            self.particles,
            self.steps_short,
            self.steps_long,
            self.cpu_short_s,
            self.cpu_long_s,
            self.wall_short_s,
            self.wall_long_s,
            self.cpu_s_per_step,
            self.us_per_particle_step,
            self.peak_rss_mb,
            self.kb_per_particle,
            self.threads,
            self.error.as_deref().unwrap_or("").replace('"', "'")
        )
    }
}

/// The 1-, 5- and 15-minute load averages (/proc/loadavg), for the record: CPU time per step
/// grows when other processes share the cores; "unknown" where /proc is not available.
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// `cutime` + `cstime` of a /proc `stat` text (fields 16 and 17), in seconds: the CPU time of
/// the children that have been reaped.
pub fn children_cpu_seconds_of(stat: &str) -> Option<f64> {
    // the command name (field 2) is in parentheses and may contain spaces: split after it
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // the fields after the name start at field 3 (the state)
    let tick = |k: usize| fields.get(k - 3).and_then(|v| v.parse::<f64>().ok());
    Some((tick(16)? + tick(17)?) / USER_HZ)
}

fn children_cpu_seconds() -> Result<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").map_err(|e| Error::Io {
        context: "reading /proc/self/stat (bench --scaling needs Linux)".into(),
        source: e,
    })?;
    children_cpu_seconds_of(&stat).ok_or_else(|| Error::input("/proc/self/stat: no cutime/cstime fields"))
}

/// `VmHWM` of a /proc `status` text, in bytes (the kernel gives kB = 1024 bytes).
pub fn vm_hwm_bytes_of(status: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let mut words = line["VmHWM:".len()..].split_whitespace();
    let kb: u64 = words.next()?.parse().ok()?;
    match words.next() {
        Some("kB") | None => Some(kb * 1024),
        Some(_) => None,
    }
}

/// `(particles, steps)` from a run's summary line (`cloud-3d: 49904 particles, 30 steps to t =
/// ...`), the last such line of `stderr`.
pub fn parse_summary(stderr: &str) -> Option<(usize, u64)> {
    stderr.lines().rev().find_map(|line| {
        let (_, rest) = line.split_once(": ")?;
        let (n, rest) = rest.split_once(" particles, ")?;
        let (steps, _) = rest.split_once(" steps to t = ")?;
        Some((n.trim().parse().ok()?, steps.trim().parse().ok()?))
    })
}

/// The command line of one child run.
pub fn child_args(n: u64, steps: u64, threads: usize, sets: &[String]) -> Vec<String> {
    let mut args: Vec<String> = [
        "run",
        SCENE,
        "--particles",
        &n.to_string(),
        "--max-steps",
        &steps.to_string(),
        "--headless",
        "--threads",
        &threads.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for s in sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    args
}

/// Runs `exe` with `args`, its standard output discarded, and measures it from outside: CPU
/// (user + system of all its threads), wall time and peak RSS. A child that fails (non-zero exit
/// or no summary line) is an error carrying its last line of standard error.
pub fn measure_child(exe: &Path, args: &[String]) -> Result<ChildRun> {
    let io = |what: &str, e: std::io::Error| Error::Io { context: format!("{what} {}", exe.display()), source: e };
    let cpu0 = children_cpu_seconds()?;
    let started = Instant::now();
    let mut child = Command::new(exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| io("starting", e))?;
    // read standard error on its own thread so that the child never blocks on a full pipe
    let mut pipe = child.stderr.take();
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        if let Some(p) = pipe.as_mut() {
            let _ = p.read_to_string(&mut text);
        }
        text
    });
    let status_path = PathBuf::from(format!("/proc/{}/status", child.id()));
    let mut peak = 0u64;
    let status = loop {
        if let Some(hwm) = std::fs::read_to_string(&status_path).ok().as_deref().and_then(vm_hwm_bytes_of) {
            peak = peak.max(hwm);
        }
        match child.try_wait().map_err(|e| io("waiting for", e))? {
            Some(s) => break s,
            None => std::thread::sleep(POLL),
        }
    };
    let wall_s = started.elapsed().as_secs_f64();
    let cpu_s = children_cpu_seconds()? - cpu0;
    let stderr = reader.join().unwrap_or_default();
    let last = || stderr.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("no output").to_string();
    if !status.success() {
        return Err(Error::Io {
            context: format!("blastwave {} ({status})", args.join(" ")),
            source: std::io::Error::other(last()),
        });
    }
    let (particles, steps) = parse_summary(&stderr).ok_or_else(|| Error::Io {
        context: format!("blastwave {}: no summary line", args.join(" ")),
        source: std::io::Error::other(last()),
    })?;
    Ok(ChildRun { particles, steps, cpu_s, wall_s, peak_rss_bytes: peak })
}

/// Measures one point: two children at about `n` particles with `steps.0` and `steps.1` steps.
pub fn measure_point(
    exe: &Path,
    series: &str,
    n: u64,
    steps: (u64, u64),
    threads: usize,
    sets: &[String],
) -> ScalingRow {
    let run = |k| measure_child(exe, &child_args(n, k, threads, sets));
    match run(steps.0).and_then(|short| run(steps.1).map(|long| (short, long))) {
        Ok((short, long)) => ScalingRow::from_runs(series, n, &short, &long, threads),
        Err(e) => ScalingRow::failed(series, n, threads, e.to_string()),
    }
}

/// Writes `scaling.csv`.
pub fn write_csv(path: &Path, rows: &[ScalingRow]) -> Result<()> {
    super::runner::write_table(path, CSV_COLUMNS, rows.iter().map(ScalingRow::csv))
}

/// Local slope d log y / d log x between consecutive measured sweep points.
fn slopes(pts: &[(f64, f64)]) -> Vec<f64> {
    pts.windows(2).map(|w| (w[1].1 / w[0].1).ln() / (w[1].0 / w[0].0).ln()).collect()
}

/// The table printed by `bench --scaling`.
pub fn table_text(rows: &[ScalingRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<8} {:>9} {:>7} {:>12} {:>9} {:>10} {:>9} {:>8} {:>8}",
        "series", "N", "steps", "CPU s/step", "slope", "us/p-step", "RSS MB", "KB/p", "wall s"
    );
    let sweep: Vec<&ScalingRow> = rows.iter().filter(|r| r.series == "sweep" && r.ok()).collect();
    let pts: Vec<(f64, f64)> = sweep.iter().map(|r| (r.particles as f64, r.cpu_s_per_step)).collect();
    let sl = slopes(&pts);
    for r in rows {
        if !r.ok() {
            let _ = writeln!(s, "{:<8} {:>9}  failed: {}", r.series, r.requested, r.error.as_deref().unwrap_or(""));
            continue;
        }
        let slope = sweep
            .iter()
            .position(|x| std::ptr::eq(*x, r))
            .and_then(|k| k.checked_sub(1))
            .and_then(|k| sl.get(k))
            .map(|v| format!("{v:.2}"))
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            s,
            "{:<8} {:>9} {:>7} {:>12.4} {:>9} {:>10.3} {:>9.1} {:>8.3} {:>8.1}",
            r.series,
            r.particles,
            format!("{}-{}", r.steps_short, r.steps_long),
            r.cpu_s_per_step,
            slope,
            r.us_per_particle_step,
            r.peak_rss_mb,
            r.kb_per_particle,
            r.wall_short_s + r.wall_long_s
        );
    }
    let _ = write!(s, "slope: d log(CPU per step) / d log N from the previous row (N log N: a little above 1)");
    s
}

fn plot_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::Io { context: "drawing the scaling plot".into(), source: std::io::Error::other(format!("{e:?}")) }
}

/// One log–log panel: the measured points joined, and a dashed reference through `anchor`.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    y_desc: &str,
    pts: &[(f64, f64)],
    reference: &dyn Fn(f64) -> f64,
    reference_label: &str,
    colour: RGBColor,
) -> Result<()> {
    let x0 = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) / 1.5;
    let x1 = pts.iter().map(|p| p.0).fold(0.0, f64::max) * 1.5;
    let ys = pts.iter().map(|p| p.1).chain([reference(x0), reference(x1)]);
    let (y0, y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    let (y0, y1) = (y0 / 2.0, y1 * 2.0);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("particles N")
        .y_desc(y_desc)
        .axis_desc_style(("sans-serif", 15))
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(plot_error)?;
    let grey = RGBColor(120, 120, 120);
    let ref_line: Vec<(f64, f64)> =
        (0..=40).map(|k| x0 * (x1 / x0).powf(k as f64 / 40.0)).map(|x| (x, reference(x))).collect();
    chart
        .draw_series(DashedLineSeries::new(ref_line, 8, 6, grey.stroke_width(2)))
        .map_err(plot_error)?
        .label(reference_label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], grey.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(pts.to_vec(), colour.stroke_width(3)))
        .map_err(plot_error)?
        .label("measured")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], colour.stroke_width(3)));
    chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, colour.filled()))).map_err(plot_error)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(plot_error)?;
    Ok(())
}

/// Draws CPU per step and peak RSS against N.
fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    rows: &[ScalingRow],
    title: &str,
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_error)?;
    let (head, body) = root.split_vertically(40);
    head.draw_text(title, &("sans-serif", 18).into_font().color(&BLACK), (20, 12)).map_err(plot_error)?;
    let sweep: Vec<&ScalingRow> =
        rows.iter().filter(|r| r.series == "sweep" && r.ok() && r.cpu_s_per_step > 0.0).collect();
    if sweep.is_empty() {
        body.draw_text("no measured point", &("sans-serif", 18).into_font().color(&BLACK), (20, 30))
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
        return Ok(());
    }
    let cpu: Vec<(f64, f64)> = sweep.iter().map(|r| (r.particles as f64, r.cpu_s_per_step)).collect();
    let rss: Vec<(f64, f64)> = sweep.iter().map(|r| (r.particles as f64, r.peak_rss_mb)).collect();
    // the references go through the largest measured point (the small ones carry fixed costs)
    let (xa, ya) = cpu[cpu.len() - 1];
    let nlogn = move |x: f64| ya * (x * x.ln()) / (xa * xa.ln());
    let (xr, yr) = rss[rss.len() - 1];
    let linear = move |x: f64| yr * x / xr;
    let (left, right) = body.split_horizontally(body.dim_in_pixel().0 / 2);
    panel(
        &left,
        "CPU per step (user + system, all threads)",
        "CPU s per step",
        &cpu,
        &nlogn,
        "N log N through the largest N",
        RGBColor(0, 114, 178),
    )?;
    panel(
        &right,
        "peak resident memory (VmHWM)",
        "peak RSS, MB",
        &rss,
        &linear,
        "N through the largest N",
        RGBColor(213, 94, 0),
    )?;
    root.present().map_err(plot_error)?;
    Ok(())
}

/// Plot size in pixels.
const PLOT_SIZE: (u32, u32) = (1400, 620);

/// Writes `scaling.svg` in `dir`; returns its path.
pub fn write_plot(dir: &Path, rows: &[ScalingRow], title: &str) -> Result<PathBuf> {
    super::plot::register_font()?;
    let svg = dir.join("scaling.svg");
    draw(SVGBackend::new(&svg, PLOT_SIZE).into_drawing_area(), rows, title)?;
    Ok(svg)
}

/// `blastwave bench --scaling`: the sweep of [`counts`] and the issue-10 point, each in child
/// processes of `exe` with `threads` workers (`sets`: `--set` passed on to every child); writes
/// `scaling.csv` and `scaling.svg` into `dir`, prints the table (or with `json` the rows as JSON
/// lines) to `out`; progress goes to `log`.
pub fn command(
    exe: &Path,
    quick: bool,
    json: bool,
    dir: &Path,
    threads: usize,
    sets: &[String],
    out: &mut dyn std::io::Write,
    log: &mut dyn std::io::Write,
) -> Result<()> {
    let io = |e: std::io::Error| Error::Io { context: "writing the benchmark output".into(), source: e };
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::input(format!("--out {}: cannot create the directory: {e}", dir.display())))?;
    let csv = dir.join("scaling.csv");
    // refuse an unwritable directory before the long run
    std::fs::write(&csv, "").map_err(|e| Error::input(format!("--out {}: cannot write: {e}", dir.display())))?;
    children_cpu_seconds()?;
    super::plot::register_font()?;
    let machine = super::machine_description();
    let load = load_average();
    writeln!(
        log,
        "bench --scaling ({}) of {SCENE} on {machine}; each run a child process with --threads {threads}; load average {load}",
        if quick { "quick" } else { "full" }
    )
    .map_err(io)?;
    let started = Instant::now();
    let mut rows = Vec::new();
    let mut todo: Vec<(&str, u64, (u64, u64))> = counts(quick).into_iter().map(|n| ("sweep", n, SWEEP_STEPS)).collect();
    todo.push(("issue10", ISSUE_PARTICLES, ISSUE_STEPS));
    for (series, n, steps) in todo {
        let row = measure_point(exe, series, n, steps, threads, sets);
        if row.ok() {
            writeln!(
                log,
                "  {series:<8} N {:>8} steps {:>3}/{:<3} CPU {:>8.2}/{:<8.2} s  {:.4} s a step  {:.3} us/particle-step  peak RSS {:.1} MB",
                row.particles,
                row.steps_short,
                row.steps_long,
                row.cpu_short_s,
                row.cpu_long_s,
                row.cpu_s_per_step,
                row.us_per_particle_step,
                row.peak_rss_mb
            )
            .map_err(io)?;
        } else {
            writeln!(log, "  {series:<8} N {n:>8} failed: {}", row.error.as_deref().unwrap_or("")).map_err(io)?;
        }
        rows.push(row);
        // written after every point: a sweep cut short keeps what it measured
        write_csv(&csv, &rows)?;
    }
    let title = format!("blastwave {SCENE}: CPU per step and peak RSS against N ({machine}, --threads {threads})");
    let svg = write_plot(dir, &rows, &title)?;
    if json {
        super::write_json_lines(out, &rows)?;
    } else {
        writeln!(
            out,
            "{SCENE} on {machine}, children with --threads {threads}; load average {load} at the start, {} at the end",
            load_average()
        )
        .map_err(io)?;
        writeln!(out, "{}", table_text(&rows)).map_err(io)?;
        if let Some(r) = rows.iter().find(|r| r.series == "issue10" && r.ok()) {
            writeln!(
                out,
                "issue 10: {SCENE} at {} particles: {:.3} µs per particle-step ((CPU of {} steps - CPU of {} steps) / {} / N, from outside the process)",
                r.particles,
                r.us_per_particle_step,
                r.steps_long,
                r.steps_short,
                r.steps_long - r.steps_short
            )
            .map_err(io)?;
        }
    }
    writeln!(log, "wrote {} and {} in {:.0} s", csv.display(), svg.display(), started.elapsed().as_secs_f64())
        .map_err(io)?;
    if rows.iter().any(|r| !r.ok()) {
        return Err(Error::Io {
            context: "bench --scaling".into(),
            source: std::io::Error::other("some points failed (see the table)"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_line_gives_particles_and_steps() {
        let err = "warning: something\ncloud-3d: 49904 particles, 30 steps to t = 0.0123 in 4.56 s; energy change +1.0e-6 (relative), front radius 1.0100\n";
        assert_eq!(parse_summary(err), Some((49904, 30)));
        assert_eq!(parse_summary("error: scene 'x': no particles\n"), None);
        assert_eq!(parse_summary(""), None);
    }

    #[test]
    fn proc_fields_are_read_past_the_command_name() {
        // fields 14..17: utime stime cutime cstime; a name with spaces and a parenthesis
        let stat = "123 (a) b c) S 1 2 3 4 5 6 7 8 9 10 11 12 250 75 0 0 20 0 1 0";
        assert_eq!(children_cpu_seconds_of("123 (x) S 1 2 3 4 5 6 7 8 9 10 11 12 0 0"), Some(0.0));
        assert_eq!(children_cpu_seconds_of(stat), Some(3.25));
        assert_eq!(children_cpu_seconds_of("garbage"), None);
        let status = "Name:\tblastwave\nVmPeak:\t  200 kB\nVmHWM:\t   12345 kB\nVmRSS:\t 100 kB\n";
        assert_eq!(vm_hwm_bytes_of(status), Some(12345 * 1024));
        assert_eq!(vm_hwm_bytes_of("Name:\tzombie\nState:\tZ (zombie)\n"), None);
    }

    #[test]
    fn a_point_is_the_difference_of_its_two_runs() {
        let short = ChildRun { particles: 1000, steps: 2, cpu_s: 1.0, wall_s: 0.6, peak_rss_bytes: 10_000_000 };
        let long = ChildRun { steps: 12, cpu_s: 3.0, wall_s: 1.6, peak_rss_bytes: 12_000_000, ..short.clone() };
        let r = ScalingRow::from_runs("sweep", 1000, &short, &long, 2);
        assert!(r.ok());
        assert!((r.cpu_s_per_step - 0.2).abs() < 1e-12);
        assert!((r.us_per_particle_step - 200.0).abs() < 1e-9);
        assert!((r.peak_rss_mb - 12.0).abs() < 1e-12);
        assert!((r.kb_per_particle - 12.0).abs() < 1e-12);
        assert_eq!(r.csv().split(',').count(), CSV_COLUMNS.len());
        let same = ScalingRow::from_runs("sweep", 1000, &long, &long, 2);
        assert!(!same.ok());
        assert_eq!(counts(true).last(), Some(&100_000));
        assert_eq!(counts(false).last(), Some(&1_000_000));
    }
}
