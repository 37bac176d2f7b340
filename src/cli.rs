//! Command-line parsing and the run loop shared by `run` and `compare`.

use std::fs::File;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use blastwave::driver::{self, Observer};
use blastwave::error::Error;
use blastwave::frame::Frame;
use blastwave::neighbours::NeighbourMethod;
use blastwave::scene::{Scene, presets};
use blastwave::snapshot;
use blastwave::solver::{RunOptions, Sim, build};

/// Default `--map-every` (the recorder's).
#[cfg(feature = "rerun")]
const DEFAULT_MAP_EVERY: u64 = record::DEFAULT_MAP_EVERY;
#[cfg(not(feature = "rerun"))]
const DEFAULT_MAP_EVERY: u64 = 10;
/// Default `--map-size` (the recorder's).
#[cfg(feature = "rerun")]
const DEFAULT_MAP_SIZE: usize = record::DEFAULT_MAP_SIZE;
#[cfg(not(feature = "rerun"))]
const DEFAULT_MAP_SIZE: usize = 256;

#[cfg(feature = "rerun")]
use blastwave::record::{self, ColorBy, RecordOptions, Recorder, Sink};

/// Set by the Ctrl-C handler; the run loops stop at the end of the current step.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

#[derive(Parser, Debug)]
#[command(
    name = "blastwave",
    version,
    about = "Explosions by smoothed particle hydrodynamics, live in the Rerun viewer"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one scene (a preset name or a .toml file).
    Run {
        /// Preset name (see `blastwave scenes`) or path to a scene file.
        scene: String,
        #[command(flatten)]
        common: Common,
    },
    /// Run several scenes side by side into one recording.
    Compare {
        /// Two or more presets or scene files.
        #[arg(required = true, num_args = 2..)]
        scenes: Vec<String>,
        #[command(flatten)]
        common: Common,
    },
    /// List the presets, or print one as an editable scene file.
    Scenes {
        /// Print this preset as TOML.
        #[arg(long)]
        show: Option<String>,
    },
    /// Compare each verification case with its exact solution; exit 0 only if all pass.
    Verify {
        /// Cases (default: all): gas-ball-1d|2d|3d, vacuum-1d, sod-1d, sedov-2d, sedov-3d, gas-ellipse-2d,
        /// gas-ellipsoid-3d, trinity-3d.
        cases: Vec<String>,
        /// About this many particles (default: the preset's resolution).
        #[arg(long, value_name = "N")]
        resolution: Option<u64>,
        /// Run four resolutions per case and report the observed order of each norm.
        #[arg(long)]
        convergence: bool,
        /// One JSON object a line per run (DESIGN 10).
        #[arg(long)]
        json: bool,
    },
    /// Work–precision benchmark: every case at several resolutions and in each variant.
    Bench {
        /// Fewer and smaller runs (about 5 minutes on 2 cores).
        #[arg(long)]
        quick: bool,
        /// Print the rows as JSON lines.
        #[arg(long)]
        json: bool,
        /// Directory for work-precision.csv, the plots and neighbour-search.csv.
        #[arg(long, default_value = "bench-out")]
        out: PathBuf,
    },
    /// Write the viewer layouts (blueprints) as .rbl files.
    #[cfg(feature = "rerun")]
    Blueprint {
        /// Output directory.
        #[arg(long, default_value = "blueprints")]
        out: PathBuf,
    },
}

/// Flags shared by `run` and `compare`.
#[derive(Args, Debug, Clone)]
struct Common {
    /// About this many particles (lattices round to whole rows).
    #[arg(long)]
    particles: Option<u64>,
    /// End time (overrides the scene's t_end).
    #[arg(long, allow_negative_numbers = true)]
    t_end: Option<f64>,
    /// Stop after this many steps.
    #[arg(long)]
    max_steps: Option<u64>,
    /// Seed of random layouts (overrides the scene's seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Start a Rerun viewer and stream to it.
    #[arg(long, group = "sink")]
    spawn: bool,
    /// Stream to a running viewer (default rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, group = "sink", num_args = 0..=1, value_name = "URL")]
    connect: Option<Option<String>>,
    /// Save the recording to an .rrd file.
    #[arg(long, group = "sink", value_name = "FILE.rrd")]
    save: Option<PathBuf>,
    /// Serve the web viewer on 127.0.0.1 (needs the `web_viewer` feature).
    #[arg(long, group = "sink")]
    serve: bool,
    /// Record nothing (for benchmarks).
    #[arg(long, group = "sink")]
    headless: bool,
    /// Log every K-th step.
    #[arg(long, default_value_t = 1, value_name = "K")]
    log_every: u64,
    /// Most points drawn per scene (larger clouds are decimated for display).
    #[arg(long, default_value_t = 2_000_000)]
    max_points: usize,
    /// Field that colours the particles: density, pressure, h, speed or u.
    #[arg(long, default_value = "density")]
    color_by: String,
    /// Draw the SPH density map (2D and 3D scenes) on every K-th logged step and the last; 0: never.
    #[arg(long, default_value_t = DEFAULT_MAP_EVERY, value_name = "K")]
    map_every: u64,
    /// Pixels along the longer side of the density map (1 to 4096).
    #[arg(long, default_value_t = DEFAULT_MAP_SIZE, value_name = "PIXELS")]
    map_size: usize,
    /// Write the final state as CSV.
    #[arg(long, value_name = "FILE.csv")]
    snapshot: Option<PathBuf>,
    /// Neighbour search.
    #[arg(long, value_enum, default_value = "kdtree")]
    neighbours: NeighbourMethod,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Parses the command line, runs it, and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    let result = match cli.command {
        None => run_scenes(&[presets::DEFAULT_PRESET.to_string()], &default_common(), false),
        Some(Command::Run { scene, common }) => run_scenes(&[scene], &common, false),
        Some(Command::Compare { scenes, common }) => run_scenes(&scenes, &common, true),
        Some(Command::Scenes { show }) => scenes(show.as_deref()),
        Some(Command::Verify { cases, resolution, convergence, json }) => {
            match blastwave::verify::command(
                &cases,
                resolution,
                convergence,
                json,
                &mut std::io::stdout(),
                &mut std::io::stderr(),
            ) {
                Ok(true) => Ok(()),
                // some case is outside its bounds: a plain failure (exit 1)
                Ok(false) => return 1,
                Err(e) => Err(e.into()),
            }
        }
        Some(Command::Bench { quick, json, out }) => {
            blastwave::bench::command(quick, json, &out, &mut std::io::stdout(), &mut std::io::stderr())
                .map_err(Into::into)
        }
        #[cfg(feature = "rerun")]
        Some(Command::Blueprint { out }) => write_blueprints(&out),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            let code = e.downcast_ref::<Error>().map(Error::exit_code).unwrap_or(1);
            eprintln!("error: {e:#}");
            code
        }
    }
}

/// The flags alone, to get their defaults from the same declarations the command line uses.
#[derive(Parser, Debug)]
struct DefaultFlags {
    #[command(flatten)]
    common: Common,
}

/// The defaults of every flag of `run` (what `blastwave` with no arguments uses).
fn default_common() -> Common {
    DefaultFlags::parse_from(["blastwave"]).common
}

fn scenes(show: Option<&str>) -> anyhow::Result<()> {
    match show {
        Some(name) => {
            let scene = presets::preset(name).ok_or_else(|| {
                let names: Vec<&str> = presets::PRESETS.iter().map(|p| p.0).collect();
                Error::input(format!("unknown preset '{name}' (presets: {})", names.join(", ")))
            })?;
            print!("{}", scene.to_toml());
        }
        None => {
            for (name, what) in presets::PRESETS {
                let marker = if *name == presets::DEFAULT_PRESET { " (default)" } else { "" };
                println!("{name:<18} {what}{marker}");
            }
            println!("\nprint one as an editable scene file: blastwave scenes --show NAME");
        }
    }
    Ok(())
}

/// Loads a scene and applies the command-line overrides; validation errors exit with 2.
fn resolve_scene(name: &str, c: &Common) -> anyhow::Result<Scene> {
    let mut scene = presets::load(name)?;
    if let Some(t) = c.t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::input(format!("--t-end must be positive and finite (got {t})")).into());
        }
        scene.t_end = t;
    }
    if let Some(s) = c.seed {
        scene.seed = s;
    }
    if let Some(n) = c.particles {
        scene = scene.with_particles(n)?;
    }
    scene.validate()?;
    Ok(scene)
}

/// Checks now that the snapshot can be written, so that an unwritable path is refused before
/// the run; nothing is created or truncated (the snapshot is written at the end, atomically).
fn check_snapshot_path(path: &Path) -> anyhow::Result<PathBuf> {
    let bad = |why: String| Error::input(format!("--snapshot {}: {why}", path.display()));
    if path.is_dir() {
        return Err(bad("is a directory".into()).into());
    }
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let probe = dir.join(format!(".blastwave-probe-{}", std::process::id()));
    File::create(&probe).map_err(|e| bad(format!("cannot write: {e}")))?;
    let _ = std::fs::remove_file(&probe);
    Ok(path.to_path_buf())
}

/// The snapshot path of scene `k` of `n` (in a comparison, the scene name is inserted).
fn snapshot_path(base: &Path, scene: &str, n: usize) -> PathBuf {
    if n == 1 {
        return base.to_path_buf();
    }
    let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = base.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    base.with_file_name(format!("{stem}-{scene}{ext}"))
}

fn run_scenes(names: &[String], c: &Common, compare: bool) -> anyhow::Result<()> {
    if c.log_every == 0 {
        return Err(Error::input("--log-every must be at least 1").into());
    }
    if c.threads == Some(0) {
        return Err(Error::input("--threads must be at least 1").into());
    }
    let max_pixels = blastwave::analysis::map::MAX_PIXELS;
    if !(1..=max_pixels).contains(&c.map_size) {
        return Err(Error::input(format!("--map-size must be 1 to {max_pixels} pixels (got {})", c.map_size)).into());
    }
    let mut scenes = Vec::new();
    for name in names {
        let mut s = resolve_scene(name, c)?;
        // the same scene twice in a comparison gets distinct entity paths
        let base = s.name.clone();
        let mut k = 2;
        while scenes.iter().any(|o: &Scene| o.name == s.name) {
            s.name = format!("{base}-{k}");
            k += 1;
        }
        scenes.push(s);
    }
    let snapshots: Vec<Option<PathBuf>> = scenes
        .iter()
        .map(|s| c.snapshot.as_ref().map(|b| check_snapshot_path(&snapshot_path(b, &s.name, scenes.len()))))
        .map(Option::transpose)
        .collect::<anyhow::Result<_>>()?;

    let opts = RunOptions { neighbours: c.neighbours, max_steps: c.max_steps, ..Default::default() };
    let output = Output::open(&scenes, c, compare)?;

    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = c.threads {
        pool = pool.num_threads(t);
    }
    let pool = pool.build().context("cannot start the worker threads")?;

    let show_progress = !c.quiet && std::io::stderr().is_terminal();
    let multi = MultiProgress::with_draw_target(if show_progress {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let started = Instant::now();
    // Each scene runs on its own OS thread, which hands its work to the pool with `install` and
    // waits outside it: no pool worker ever blocks, so `--threads N` means N computing workers
    // (wrapping the scope itself in `install` parked one worker in `join`, computing with N - 1
    // and hanging with one thread).
    let results: Vec<anyhow::Result<(SceneLogger, Summary)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = scenes
            .iter()
            .zip(snapshots)
            .enumerate()
            .map(|(k, (scene, snap))| {
                let bar = multi.add(progress_bar(scene, show_progress));
                let logger = output.scene_logger(k, scene, c, compare);
                let opts = opts.clone();
                let pool = &pool;
                scope.spawn(move || {
                    let mut logger = logger?;
                    let summary = pool.install(|| run_one(scene, &opts, &mut logger, snap, &bar))?;
                    Ok((logger, summary))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err(anyhow::anyhow!("a scene thread panicked"))))
            .collect()
    });
    let wall = started.elapsed().as_secs_f64();
    // Every scene has finished: the shared box and colour ranges are final, so the last frames
    // are drawn again where they moved (compare ends with every view at one scale).
    let results: Vec<anyhow::Result<Summary>> = results
        .into_iter()
        .map(|r| {
            r.and_then(|(mut logger, summary)| {
                logger.refresh(&summary.last)?;
                Ok(summary)
            })
        })
        .collect();
    output.finish();
    let mut first_err = None;
    for r in results {
        match r {
            Ok(s) => {
                if !c.quiet {
                    eprintln!("{}", s.line(wall));
                }
                if let Some(p) = s.snapshot
                    && !c.quiet
                {
                    eprintln!("snapshot written to {}", p.display());
                }
            }
            Err(e) => {
                if first_err.is_none() {
                    first_err = Some(e);
                }
            }
        }
    }
    output.report();
    match first_err {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

fn progress_bar(scene: &Scene, shown: bool) -> ProgressBar {
    if !shown {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(1000);
    let style = ProgressStyle::with_template("{prefix:>18} [{bar:30}] {msg} ({elapsed}, eta {eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(scene.name.clone());
    bar
}

/// What one scene's run ended with.
struct Summary {
    name: String,
    particles: usize,
    steps: u64,
    time: f64,
    energy_rel: f64,
    /// A barotropic gas has no energy equation: what viscosity dissipates is lost, not heat.
    barotropic: bool,
    /// For a blast: the measured shock radius and, where exact, the exact one; else `None`.
    shock: Option<(Option<f64>, Option<f64>)>,
    front_radius: f64,
    l1_density: Option<f64>,
    snapshot: Option<PathBuf>,
    /// The final state.
    last: Frame,
}

impl Summary {
    /// The line printed at the end of the run: the size of the run, the energy change (with a
    /// note for a barotropic gas), the shock radius of a blast or the front radius of a cloud,
    /// and the L1 density error where exact.
    fn line(&self, wall: f64) -> String {
        let note = if self.barotropic { "; barotropic: viscous heat is not kept" } else { "" };
        let radius = match self.shock {
            Some((measured, exact)) => {
                let m = measured.map_or("n/a".to_owned(), |r| format!("{r:.4}"));
                let e = exact.map(|r| format!(" (exact {r:.4})")).unwrap_or_default();
                format!("shock radius {m}{e}")
            }
            None => format!("front radius {:.4}", self.front_radius),
        };
        let l1 = self.l1_density.map(|e| format!(", L1 density error {e:.3e}")).unwrap_or_default();
        format!(
            "{}: {} particles, {} steps to t = {:.4} in {:.2} s; energy change {:+.3e} (relative{note}), {radius}{l1}",
            self.name, self.particles, self.steps, self.time, wall, self.energy_rel
        )
    }
}

fn run_one(
    scene: &Scene,
    opts: &RunOptions,
    logger: &mut SceneLogger,
    snapshot: Option<PathBuf>,
    bar: &ProgressBar,
) -> anyhow::Result<Summary> {
    let exact = blastwave::reference::for_scene(scene)?;
    let mut sim = build(scene, opts)?;
    let e0 = sim.diagnostics().total;
    logger.say = Some((scene.name.clone(), bar.clone()));
    let mut progress = Progress { bar, t_end: scene.t_end };
    let result = {
        let mut observers: [&mut dyn Observer; 2] = [logger, &mut progress];
        driver::run(sim.as_mut(), &mut observers, &|| INTERRUPTED.load(Ordering::SeqCst))
    };
    bar.finish_and_clear();
    let last = sim.frame();
    let snap_path = match snapshot {
        Some(path) if result.is_ok() || matches!(result, Err(Error::Interrupted { .. })) => {
            snapshot::write_file(&path, &scene.name, &last)
                .with_context(|| format!("writing snapshot {}", path.display()))?;
            Some(path)
        }
        _ => None,
    };
    result.map_err(|e| anyhow::Error::new(e).context(format!("scene '{}'", scene.name)))?;
    let d = last.diagnostics;
    let shock = scene.blast.as_ref().map(|_| {
        (blastwave::analysis::shock::shock_radius(&last), exact.as_deref().and_then(|e| e.front(last.time())))
    });
    Ok(Summary {
        name: scene.name.clone(),
        particles: sim.len(),
        steps: sim.steps(),
        time: sim.time(),
        energy_rel: if e0 != 0.0 { (d.total - e0) / e0.abs() } else { 0.0 },
        barotropic: matches!(scene.physics.eos, blastwave::physics::Eos::Barotropic { .. }),
        shock,
        front_radius: d.front_radius,
        l1_density: exact.as_deref().and_then(|e| blastwave::reference::l1_density(e, &last)),
        snapshot: snap_path,
        last,
    })
}

/// The progress bar as an observer of the run.
struct Progress<'a> {
    bar: &'a ProgressBar,
    t_end: f64,
}

impl Observer for Progress<'_> {
    fn observe(&mut self, sim: &dyn Sim, _frame: Option<&Frame>) -> blastwave::Result<()> {
        self.bar.set_position((sim.time() / self.t_end * 1000.0) as u64);
        self.bar.set_message(format!("step {} t = {:.4}", sim.steps(), sim.time()));
        Ok(())
    }
}

// ---- recording ---------------------------------------------------------------------------

/// Where frames go: a Rerun recording, or nowhere.
struct Output {
    #[cfg(feature = "rerun")]
    recorder: Recorder,
    /// The layout file matching this recording, if `blueprints/` has it.
    #[cfg(feature = "rerun")]
    layout_file: Option<PathBuf>,
    /// Keep serving the web viewer after the run, until Ctrl-C.
    #[cfg(feature = "rerun")]
    serving: bool,
}

/// The per-scene end of [`Output`]: an observer that logs the frames it wants.
struct SceneLogger {
    #[cfg_attr(not(feature = "rerun"), allow(dead_code))]
    every: u64,
    /// Where messages for the user (decimation, fallbacks) go, once each: the scene name and
    /// the bar to print above.
    say: Option<(String, ProgressBar)>,
    #[cfg(feature = "rerun")]
    rec: Option<record::SceneRecorder>,
}

impl Observer for SceneLogger {
    fn wants_frame(&self, step: u64, last: bool) -> bool {
        #[cfg(feature = "rerun")]
        if self.rec.is_some() {
            return step.is_multiple_of(self.every) || last;
        }
        let _ = (step, last);
        false
    }

    fn observe(&mut self, sim: &dyn Sim, frame: Option<&Frame>) -> blastwave::Result<()> {
        #[cfg(feature = "rerun")]
        if let (Some(rec), Some(frame)) = (self.rec.as_mut(), frame) {
            let logged = if sim.finished() { rec.log_last(frame) } else { rec.log(frame) };
            logged.map_err(|e| Error::Io { context: "recording".into(), source: std::io::Error::other(e) })?;
            for n in rec.take_notices() {
                match &self.say {
                    Some((name, bar)) => bar.suspend(|| eprintln!("{name}: {n}")),
                    None => eprintln!("{n}"),
                }
            }
        }
        #[cfg(not(feature = "rerun"))]
        let _ = (sim, frame);
        Ok(())
    }
}

impl SceneLogger {
    /// Draws the last frame again if the scales shared with the other scenes moved since it was
    /// logged (see `SceneRecorder::refresh`).
    fn refresh(&mut self, last: &Frame) -> anyhow::Result<()> {
        #[cfg(feature = "rerun")]
        if let Some(rec) = self.rec.as_mut() {
            rec.refresh(last)
                .map_err(|e| Error::Io { context: "recording".into(), source: std::io::Error::other(e) })?;
        }
        #[cfg(not(feature = "rerun"))]
        let _ = last;
        Ok(())
    }
}

#[cfg(feature = "rerun")]
impl Output {
    fn open(scenes: &[Scene], c: &Common, compare: bool) -> anyhow::Result<Output> {
        let _: ColorBy = c.color_by.parse().map_err(|e: String| Error::input(format!("--color-by: {e}")))?;
        let sink = if c.spawn {
            Sink::Spawn
        } else if let Some(url) = &c.connect {
            Sink::Connect(url.clone())
        } else if let Some(p) = &c.save {
            Sink::Save(p.clone())
        } else if c.serve {
            Sink::Serve
        } else if c.headless {
            Sink::Headless
        } else {
            Sink::default_for_environment()
        };
        let specs: Vec<record::blueprint::SceneSpec> = scenes.iter().map(record::blueprint::SceneSpec::of).collect();
        let layout = if compare {
            record::blueprint::Layout::Compare(specs)
        } else {
            record::blueprint::Layout::Single(specs.into_iter().next().context("no scene")?)
        };
        let blueprint = layout.blueprint();
        let fallback = PathBuf::from("blastwave.rrd");
        let (recorder, why) =
            Recorder::open_or_save(&sink, &blueprint, &fallback).map_err(|e| Error::input(e.to_string()))?;
        // a missing viewer is not an error (DESIGN 5): say so even with --quiet
        if let Some(w) = why {
            eprintln!("note: {w}; recording to {} instead", fallback.display());
        }
        // the address of a served viewer is said even with --quiet: there is no other way to it
        if !c.quiet || matches!(sink, Sink::Serve) {
            eprintln!("{}", recorder.describe());
        }
        let layout_file = Some(Path::new("blueprints").join(layout.file_name())).filter(|p| p.exists());
        Ok(Output { recorder, layout_file, serving: matches!(sink, Sink::Serve) })
    }

    fn scene_logger(&self, k: usize, scene: &Scene, c: &Common, compare: bool) -> anyhow::Result<SceneLogger> {
        let rec = if self.recorder.is_enabled() {
            let color_by = c.color_by.parse().unwrap_or(ColorBy::DENSITY);
            let options = RecordOptions {
                log_every: c.log_every,
                max_points: c.max_points,
                color_by,
                map_every: c.map_every,
                map_size: c.map_size,
                kernel: scene.physics.kernel,
                blast: scene.blast.is_some(),
                series_color: compare.then(|| record::SCENE_COLORS[k % record::SCENE_COLORS.len()]),
            };
            let exact = blastwave::reference::for_scene(scene)?;
            Some(self.recorder.scene(&scene.name, scene.dim, &scene.to_toml(), options, exact))
        } else {
            None
        };
        Ok(SceneLogger { every: c.log_every, say: None, rec })
    }

    fn finish(&self) {
        if let Err(e) = self.recorder.flush() {
            eprintln!("warning: {e}");
        }
    }

    fn report(self) {
        if let Some(d) = self.recorder.dropped() {
            eprintln!("warning: {d}");
        }
        if self.serving && !INTERRUPTED.load(Ordering::SeqCst) {
            eprintln!("the run is over; still serving the viewer: press Ctrl-C to stop");
            while !INTERRUPTED.load(Ordering::SeqCst) {
                std::thread::sleep(std::time::Duration::from_millis(200));
            }
        }
        let how = self.recorder.how_to_open(self.layout_file.as_deref());
        if let Err(e) = self.recorder.close() {
            eprintln!("warning: {e}");
        }
        // where the file went is said even with --quiet: the default sink picks it silently
        if let Some(how) = how {
            eprintln!("{how}");
        }
    }
}

#[cfg(not(feature = "rerun"))]
impl Output {
    fn open(_scenes: &[Scene], c: &Common, _compare: bool) -> anyhow::Result<Output> {
        if c.spawn || c.connect.is_some() || c.save.is_some() || c.serve {
            return Err(Error::input(
                "this blastwave was built without the `rerun` feature: only --headless is available",
            )
            .into());
        }
        Ok(Output {})
    }
    fn scene_logger(&self, _k: usize, _scene: &Scene, c: &Common, _compare: bool) -> anyhow::Result<SceneLogger> {
        Ok(SceneLogger { every: c.log_every, say: None })
    }
    fn finish(&self) {}
    fn report(self) {}
}

#[cfg(feature = "rerun")]
fn write_blueprints(out: &Path) -> anyhow::Result<()> {
    record::blueprint::write_all(out, &record::blueprint::standard_layouts()).map_err(|e| Error::Io {
        context: format!("writing blueprints to {}", out.display()),
        source: std::io::Error::other(e.to_string()),
    })?;
    eprintln!("blueprints written to {}", out.display());
    Ok(())
}
