//! Command-line parsing and the run loop shared by `run` and `compare`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget};

use blastwave::checkpoint::{self, Cadence, Writer as CheckpointWriter};
use blastwave::driver::{self, Observer};
use blastwave::error::Error;
use blastwave::frame::Frame;
use blastwave::interrupt;
use blastwave::neighbours::NeighbourMethod;
use blastwave::outputs::{self, Output as OutputFile};
use blastwave::progress::{self, Progress};
use blastwave::scene::sweep::Planned;
use blastwave::scene::{Scene, presets};
use blastwave::snapshot;
use blastwave::solver::{RunOptions, Sim, build, restore};

use crate::setups::{self, ScenePool, SetFlags, VaryFlags};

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

/// Set (to a step number) only by the tests: the run panics in a worker thread at that step, to
/// show that a panic becomes a one-line error with exit 1 and leaves the recording readable.
const TEST_PANIC_ENV: &str = "BLASTWAVE_TEST_PANIC_AT_STEP";

/// `--threads` may ask for this many workers per core at most (but always [`MIN_THREAD_CAP`]):
/// more workers than cores only add scheduling overhead, and thousands of them turn a run of
/// seconds into minutes (measured on 2 cores: 5 steps of 300 particles take 0.1 s with 2
/// threads, 0.75 s with 256, 20 s with 1024).
const THREADS_PER_CORE_CAP: usize = 4;

/// The least upper bound of `--threads`, whatever the core count.
const MIN_THREAD_CAP: usize = 64;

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
        /// Presets or scene files (two or more, or one with --vary); `SCENE@KEY=VALUE` changes
        /// that scene only.
        #[arg(required = true, num_args = 1..)]
        scenes: Vec<String>,
        #[command(flatten)]
        vary: VaryFlags,
        #[command(flatten)]
        common: Common,
    },
    /// Continue a checkpointed run (see `run --checkpoint`) to its scene's t_end, with the same
    /// bits as a run that never stopped.
    ///
    /// The scene, the particle count and the neighbour search come from the checkpoint; --t-end
    /// (global stepping only) and --max-steps (the run's step count, from its step 0) may move
    /// the end. To keep checkpointing, give --checkpoint again (the same file is replaced).
    Resume {
        /// The checkpoint file.
        #[arg(value_name = "CHECKPOINT")]
        file: PathBuf,
        #[command(flatten)]
        common: Common,
    },
    /// List the presets, or print one as an editable scene file.
    Scenes {
        /// Print this preset as TOML (with --set: the scene those overrides make).
        #[arg(long)]
        show: Option<String>,
        #[command(flatten)]
        sets: SetFlags,
    },
    /// Compare each verification case with its exact solution; exit 0 only if all pass.
    Verify {
        /// Cases (default: all): gas-ball-1d|2d|3d, vacuum-1d, sod-1d, sedov-2d, sedov-3d, gas-ellipse-2d,
        /// gas-ellipsoid-3d, sedov-3d-glass, trinity-3d.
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
        #[command(flatten)]
        sets: SetFlags,
    },
    /// Work–precision benchmark: every case at several resolutions and in each variant.
    Bench {
        /// Fewer and smaller runs (about 5 minutes on 2 cores).
        #[arg(long)]
        quick: bool,
        /// Print the rows as JSON lines.
        #[arg(long)]
        json: bool,
        /// Directory for work-precision.csv, the plots and neighbour-search.csv (with --scaling:
        /// scaling.csv and scaling.svg).
        #[arg(long, default_value = "bench-out")]
        out: PathBuf,
        /// Instead: CPU per step and peak RSS of cloud-3d from 1e3 to 1e6 particles (--quick: to
        /// 1e5), each run a child process of this binary.
        #[arg(long)]
        scaling: bool,
        /// Worker threads of the --scaling runs (default: all cores).
        #[arg(long, requires = "scaling")]
        threads: Option<usize>,
        #[command(flatten)]
        sets: SetFlags,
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
    /// Keep the complete state in FILE, to continue with `blastwave resume FILE`: written every
    /// --checkpoint-every steps or --checkpoint-wall seconds (default: every 600 s), at the end
    /// and when a signal stops the run; replaced atomically (compare: one file a scene, named as
    /// the snapshots).
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// Write the checkpoint every K steps.
    #[arg(long, value_name = "K", requires = "checkpoint", conflicts_with = "checkpoint_wall")]
    checkpoint_every: Option<u64>,
    /// Write the checkpoint whenever this much wall time has passed since the last.
    #[arg(long, value_name = "SECONDS", requires = "checkpoint", allow_negative_numbers = true)]
    checkpoint_wall: Option<f64>,
    /// Neighbour search (default: kdtree; resume: the checkpoint's).
    #[arg(long, value_enum)]
    neighbours: Option<NeighbourMethod>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    sets: SetFlags,
}

/// Parses the command line, runs it, and returns the process exit code. A panic anywhere
/// becomes one error line and exit 1 (never Rust's 101 and its multi-line report).
pub fn main() -> i32 {
    install_panic_hook();
    let run = || {
        std::panic::catch_unwind(run_command).unwrap_or_else(|payload| {
            eprintln!("{}error: internal error: {}", rank_prefix(), panic_message(payload.as_ref()));
            1
        })
    };
    launch(run)
}

/// Runs `run` alone (built without the feature `mpi`).
#[cfg(not(feature = "mpi"))]
fn launch(run: impl FnOnce() -> i32) -> i32 {
    run()
}

/// Runs `run` as a rank of an MPI job: see [`with_mpi`].
#[cfg(feature = "mpi")]
fn launch(run: impl FnOnce() -> i32) -> i32 {
    with_mpi(run)
}

/// Runs `run` as one rank of an MPI job (`mpirun -n R blastwave run ...`; alone, a job of
/// one): MPI is initialised for calls from the scene's thread, one at a time, and finalised at
/// the end. An exit that the other ranks cannot have reached by themselves (an error of this
/// rank's own: a file it could not write, a bug) aborts the job with its code, since the others
/// would wait for it in their next pass.
#[cfg(feature = "mpi")]
fn with_mpi(run: impl FnOnce() -> i32) -> i32 {
    use mpi::traits::Communicator;
    let Some((universe, level)) = mpi::initialize_with_threading(mpi::Threading::Serialized) else {
        eprintln!("error: MPI cannot be initialised (already initialised in this process)");
        return 1;
    };
    if !matches!(level, mpi::Threading::Serialized | mpi::Threading::Multiple) {
        eprintln!("error: this MPI offers {level:?} threading; blastwave needs MPI_THREAD_SERIALIZED");
        return 1;
    }
    let world = universe.world();
    if world.size() > 1 {
        blastwave::distributed::join(Box::new(blastwave::distributed::World::new()));
    }
    let code = run();
    if world.size() > 1 && !same_on_every_rank(code) {
        world.abort(code);
    }
    drop(universe);
    code
}

/// Whether every rank of a distributed run ends with exit `code` when one does: success, bad
/// input (every rank reads the same command line and files), a numerical failure (every rank
/// holds the same state) and a signal (the ranks agree on it before each step). Anything else
/// (exit 1: an output this rank could not write, a bug) is the rank's own.
fn same_on_every_rank(code: i32) -> bool {
    matches!(code, 0 | 2 | 3) || code > 128
}

/// `rank R: ` before a message of rank R > 0 of a distributed run (nothing alone or on the lead).
fn rank_prefix() -> String {
    let r = blastwave::distributed::ranks();
    if r.rank() == 0 { String::new() } else { format!("rank {}: ", r.rank()) }
}

fn run_command() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let ranks = blastwave::distributed::ranks();
    if ranks.size() > 1 && !matches!(cli.command, None | Some(Command::Run { .. } | Command::Resume { .. })) {
        if ranks.rank() == 0 {
            eprintln!(
                "error: under mpirun ({} ranks) only `run` and `resume` are distributed (`compare`, `verify`, \
                 `bench` and the others run in one process: start them without mpirun)",
                ranks.size()
            );
        }
        return 2;
    }
    // Only the commands that stop at a step boundary catch the signals; the others keep the
    // default action, which ends them at once.
    if matches!(cli.command, None | Some(Command::Run { .. } | Command::Compare { .. } | Command::Resume { .. }))
        && let Err(e) = interrupt::install()
    {
        eprintln!("warning: cannot catch Ctrl-C, SIGTERM and SIGHUP: {e}");
    }
    let result = match cli.command {
        None => run_scenes(presets::DEFAULT_PRESET, &default_common(), false),
        Some(Command::Run { scene, common }) => {
            setups::plan_run(&scene, &common.sets).map_err(Into::into).and_then(|p| run_plans(&p, &common, false))
        }
        Some(Command::Compare { scenes, vary, common }) => setups::plan_compare(&scenes, &common.sets, &vary)
            .map_err(Into::into)
            .and_then(|p| run_plans(&p, &common, true)),
        Some(Command::Resume { file, common }) => resume(&file, &common),
        Some(Command::Scenes { show, sets }) => scenes(show.as_deref(), &sets),
        Some(Command::Verify { cases, resolution, convergence, json, sets }) => {
            let overrides = match sets.overrides() {
                Ok(o) => o,
                Err(e) => {
                    eprintln!("error: {e}");
                    return e.exit_code();
                }
            };
            match blastwave::verify::command(
                &cases,
                resolution,
                convergence,
                json,
                &overrides,
                &mut std::io::stdout(),
                &mut std::io::stderr(),
            ) {
                Ok(true) => Ok(()),
                // some case is outside its bounds: a plain failure (exit 1)
                Ok(false) => return 1,
                Err(e) => Err(e.into()),
            }
        }
        Some(Command::Bench { quick, json, out, scaling: true, threads, sets }) => {
            bench_scaling(quick, json, &out, threads, &sets)
        }
        Some(Command::Bench { quick, json, out, sets, .. }) => sets
            .overrides()
            .and_then(|overrides| {
                blastwave::bench::command(quick, json, &out, &overrides, &mut std::io::stdout(), &mut std::io::stderr())
            })
            .map_err(Into::into),
        #[cfg(feature = "rerun")]
        Some(Command::Blueprint { out }) => write_blueprints(&out),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            let code = e.downcast_ref::<Error>().map(Error::exit_code).unwrap_or(1);
            // an error every rank meets is said once, by the lead
            if blastwave::distributed::is_lead() || !same_on_every_rank(code) {
                eprintln!("{}error: {}", rank_prefix(), one_line(&e));
            }
            code
        }
    }
}

/// `bench --scaling`: the `--set` overrides are checked here and passed on to every child run.
fn bench_scaling(quick: bool, json: bool, out: &Path, threads: Option<usize>, sets: &SetFlags) -> anyhow::Result<()> {
    sets.overrides()?;
    let threads = match threads {
        Some(0) => return Err(Error::input("--threads: must be at least 1").into()),
        Some(t) => t,
        None => std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
    };
    let exe = std::env::current_exe().context("bench --scaling: cannot find this binary to run it again")?;
    blastwave::bench::scaling::command(
        &exe,
        quick,
        json,
        out,
        threads,
        &sets.set,
        &mut std::io::stdout(),
        &mut std::io::stderr(),
    )?;
    Ok(())
}

/// The error and its causes on one line, each said once: a cause already contained in what was
/// printed is skipped, and one that repeats its context (`scene 'x'` around `scene 'x': ...`)
/// replaces it.
fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let s = cause.to_string().lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ");
        if parts.iter().any(|p| p.contains(&s)) {
            continue;
        }
        match parts.last_mut() {
            Some(last) if s.starts_with(last.as_str()) => *last = s,
            _ => parts.push(s),
        }
    }
    parts.join(": ")
}

/// What the last panic said and where (set by the hook, read when the panic is caught).
static LAST_PANIC: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// A panic is reported once, as one line, where it is caught ([`main`], or the scene's thread);
/// with `RUST_BACKTRACE` set the default report is printed as well.
fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let what = info.payload_as_str().unwrap_or("a panic");
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        *LAST_PANIC.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(format!("{what}{at}"));
        if std::env::var_os("RUST_BACKTRACE").is_some_and(|v| v != "0") {
            default(info);
        }
    }));
}

/// The message of a panic: the recorded one with its location, else the payload's text.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(m) = LAST_PANIC.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take() {
        return m;
    }
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".to_owned())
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

/// `c` with nothing shown or written: the other ranks of a distributed run.
fn silent(c: &Common) -> Common {
    Common {
        spawn: false,
        connect: None,
        save: None,
        serve: false,
        headless: true,
        snapshot: None,
        checkpoint: None,
        quiet: true,
        ..c.clone()
    }
}

fn scenes(show: Option<&str>, sets: &SetFlags) -> anyhow::Result<()> {
    match show {
        Some(name) => print!("{}", setups::show(name, sets)?),
        None if !sets.set.is_empty() => {
            return Err(Error::input("--set needs --show NAME: it changes the scene printed").into());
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

/// Loads a scene with its `--set` overrides and applies the other flags; validation errors exit
/// with 2.
fn resolve_scene(plan: &Planned, c: &Common) -> anyhow::Result<Scene> {
    let mut scene = plan.resolve()?;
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

/// The snapshot path of scene `k` of `n` (in a comparison, the scene name is inserted).
fn snapshot_path(base: &Path, scene: &str, n: usize) -> PathBuf {
    if n == 1 {
        return base.to_path_buf();
    }
    let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = base.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    base.with_file_name(format!("{stem}-{}{ext}", setups::file_component(scene)))
}

/// Refuses bad values of the flags of `run` and `compare` (exit 2) before anything is read.
fn check_flags(c: &Common) -> anyhow::Result<()> {
    if c.log_every == 0 {
        return Err(Error::input("--log-every must be at least 1").into());
    }
    if let Some(t) = c.threads {
        let cores = std::thread::available_parallelism().map_or(1, usize::from);
        let cap = (THREADS_PER_CORE_CAP * cores).max(MIN_THREAD_CAP);
        if !(1..=cap).contains(&t) {
            return Err(Error::input(format!(
                "--threads must be 1 to {cap} (got {t}): at most {THREADS_PER_CORE_CAP} per core of the {cores} here, or {MIN_THREAD_CAP}; more workers than cores only add overhead"
            ))
            .into());
        }
    }
    if c.checkpoint_every == Some(0) {
        return Err(Error::input("--checkpoint-every must be at least 1 step").into());
    }
    if let Some(w) = c.checkpoint_wall
        && !(w.is_finite() && w > 0.0)
    {
        return Err(Error::input(format!("--checkpoint-wall must be a positive number of seconds (got {w})")).into());
    }
    if c.max_points == 0 {
        return Err(Error::input("--max-points must be at least 1 (0 would draw no particles at all)").into());
    }
    let max_pixels = blastwave::analysis::map::MAX_PIXELS;
    if !(1..=max_pixels).contains(&c.map_size) {
        return Err(Error::input(format!("--map-size must be 1 to {max_pixels} pixels (got {})", c.map_size)).into());
    }
    check_recording_flags(c)
}

/// The scene files among the plans' sources (the presets are not files): what no output may
/// overwrite.
fn scene_files(plans: &[Planned]) -> Vec<PathBuf> {
    plans
        .iter()
        .map(|p| p.source.as_str())
        .filter(|n| presets::preset(n).is_none())
        .map(PathBuf::from)
        .filter(|p| p.exists())
        .collect()
}

/// Runs one scene (a preset or file) with the `--set` overrides of `c`.
fn run_scenes(name: &str, c: &Common, compare: bool) -> anyhow::Result<()> {
    run_plans(&setups::plan_run(name, &c.sets)?, c, compare)
}

fn run_plans(plans: &[Planned], c: &Common, compare: bool) -> anyhow::Result<()> {
    check_flags(c)?;
    let mut scenes = Vec::new();
    for plan in plans {
        let mut s = resolve_scene(plan, c)?;
        // the same scene twice in a comparison gets distinct entity paths
        let base = s.name.clone();
        let mut k = 2;
        while scenes.iter().any(|o: &Scene| o.name == s.name) {
            s.name = format!("{base}-{k}");
            k += 1;
        }
        scenes.push(s);
    }
    let opts =
        RunOptions { neighbours: c.neighbours.unwrap_or_default(), max_steps: c.max_steps, ..Default::default() };
    run_built(&scenes, c, compare, &scene_files(plans), None, &|scene| build(scene, &opts))
}

/// Continues the run in the checkpoint `file` (`blastwave resume`).
fn resume(file: &Path, c: &Common) -> anyhow::Result<()> {
    check_flags(c)?;
    if c.particles.is_some() || c.seed.is_some() || !c.sets.set.is_empty() {
        return Err(Error::input(
            "resume: --particles, --seed and --set would change the scene; a resumed run keeps its checkpoint's",
        )
        .into());
    }
    let ckpt = checkpoint::read_file(file)?;
    let (mut scene, state) = (ckpt.scene, ckpt.state);
    let at = format!("checkpoint {} is at step {}, t = {:.6e}", file.display(), state.step, state.time);
    if let Some(t) = c.t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::input(format!("--t-end must be positive and finite (got {t})")).into());
        }
        if state.individual && t != scene.t_end {
            return Err(Error::input(format!(
                "--t-end: individual stepping keeps the timeline of its scene's t_end = {}; resume it without --t-end",
                scene.t_end
            ))
            .into());
        }
        if t <= state.time {
            return Err(Error::input(format!("--t-end {t}: {at} already")).into());
        }
        scene.t_end = t;
    }
    if state.time >= scene.t_end {
        let more = if state.individual { "" } else { "; give --t-end T to go further" };
        return Err(Error::input(format!("{at}, its scene's end: nothing to resume{more}")).into());
    }
    if let Some(m) = c.max_steps
        && m <= state.step
    {
        return Err(Error::input(format!("--max-steps {m} (counted from the run's step 0): {at} already")).into());
    }
    let opts = RunOptions {
        neighbours: c.neighbours.unwrap_or(state.neighbours),
        max_steps: c.max_steps,
        sort_every: state.sort_every,
    };
    if !c.quiet {
        eprintln!("resuming '{}' ({} particles): {at}", scene.name, state.particles);
    }
    let resumed = Resumed { file, step: state.step };
    run_built(std::slice::from_ref(&scene), c, false, &[], Some(resumed), &|scene| restore(scene, &state, &opts))
}

/// The checkpoint a resumed run was read from, and its step.
struct Resumed<'a> {
    file: &'a Path,
    step: u64,
}

/// The cadence of `--checkpoint-every` / `--checkpoint-wall` (checked by [`check_flags`]).
fn cadence(c: &Common) -> Cadence {
    match (c.checkpoint_every, c.checkpoint_wall) {
        (Some(k), _) => Cadence::Steps(k),
        (None, Some(w)) => Cadence::Wall(std::time::Duration::try_from_secs_f64(w).unwrap_or(std::time::Duration::MAX)),
        (None, None) => Cadence::Wall(checkpoint::DEFAULT_WALL),
    }
}

/// A simulation of a scene, made for the run: built from the scene or restored from a checkpoint.
type Make<'a> = &'a (dyn Fn(&Scene) -> blastwave::Result<Box<dyn Sim>> + Sync);

/// What a scene's thread is handed once every scene is built: its logger and progress bar, or
/// nothing when another scene was refused or the recording could not be opened.
type Go = Option<(anyhow::Result<SceneLogger>, ProgressBar)>;

/// How a scene's thread ended: run (its logger and summary), unrun (`None`: refused while
/// building, which it said on its channel, or stopped because another was), or failed.
type Ran = anyhow::Result<Option<(SceneLogger, Summary)>>;

/// A scene's run as the summary sees it: its logger and summary, or why it failed.
type Done = anyhow::Result<(SceneLogger, Summary)>;

/// Runs `scenes` (made by `make`; `inputs` are the scene files no output may be) into one
/// recording, each with its snapshot and checkpoint.
fn run_built(
    scenes: &[Scene],
    c: &Common,
    compare: bool,
    inputs: &[PathBuf],
    resumed: Option<Resumed<'_>>,
    make: Make<'_>,
) -> anyhow::Result<()> {
    let per_scene = |base: &Option<PathBuf>| -> Vec<Option<PathBuf>> {
        scenes.iter().map(|s| base.as_ref().map(|b| snapshot_path(b, &s.name, scenes.len()))).collect()
    };
    let snapshots = per_scene(&c.snapshot);
    let checkpoints = per_scene(&c.checkpoint);
    // Outputs never destroy inputs (DESIGN 5): every file this run writes is checked now, and
    // nothing is created or truncated until the scenes are built.
    let mut files = recording_files(c);
    files.extend(snapshots.iter().flatten().map(|p| OutputFile::new("--snapshot", p)));
    files.extend(checkpoints.iter().flatten().map(|p| OutputFile::new("--checkpoint", p)));
    if let Some(r) = &resumed {
        // a resumed run may keep its checkpoint in the file it came from (replaced atomically by
        // later states of the same run); no other output may be that file
        if let Some(f) = files.iter().find(|f| f.flag != "--checkpoint" && outputs::same_file(&f.path, r.file)) {
            return Err(Error::input(format!(
                "{} {}: is the checkpoint being resumed; refusing to overwrite an input",
                f.flag,
                f.path.display()
            ))
            .into());
        }
    }
    outputs::check(inputs, &files)?;
    // a distributed run: the other ranks check the same outputs (so that they refuse alike) and
    // write none; their frames, progress and lines are the lead's
    let lead = blastwave::distributed::is_lead();
    let quiet_rank;
    let c = if lead {
        c
    } else {
        quiet_rank = silent(c);
        &quiet_rank
    };
    let snapshots: Vec<Option<PathBuf>> = snapshots.into_iter().map(|p| p.filter(|_| lead)).collect();
    let checkpoints: Vec<Option<PathBuf>> = checkpoints.into_iter().map(|p| p.filter(|_| lead)).collect();
    let writers: Vec<Option<CheckpointWriter>> = checkpoints
        .into_iter()
        .map(|p| {
            p.map(|p| {
                let start = resumed.as_ref().map_or(0, |r| r.step);
                let in_file = resumed.as_ref().filter(|r| outputs::same_file(&p, r.file)).map(|r| r.step);
                CheckpointWriter::new(p, cadence(c), start, in_file)
            })
        })
        .collect();

    // one pool a scene, the threads split between them: each scene's CPU time is its pool's
    let pools = scenes.iter().map(|_| ScenePool::new(c.threads, scenes.len())).collect::<anyhow::Result<Vec<_>>>()?;

    let started = Instant::now();
    let show_progress = !c.quiet && std::io::stderr().is_terminal();
    let multi = MultiProgress::with_draw_target(if show_progress {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let panic_at: Option<u64> = std::env::var(TEST_PANIC_ENV).ok().and_then(|v| v.parse().ok());
    // Each scene runs on its own OS thread, which hands its work to its pool with `install` and
    // waits outside it: no pool worker ever blocks, so `--threads N` means N computing workers
    // (wrapping the scope itself in `install` parked one worker in `join`, computing with N - 1
    // and hanging with one thread). A scene is built and run in one `install`, so on one worker:
    // glibc gives each thread its own arena, and a build on one worker with the run on another
    // held both arenas' high-water marks (peak RSS of sedov-3d at 56^3, 10 runs each: 113.6-130.0,
    // median 127.5 MB, against 111.9-114.3, median 113.4).
    //
    // Building generates the particles and settles h. The scenes build at once, and each waits
    // for the others: a scene refused there (a blast with no gas around it, a layout that cannot
    // be placed) leaves every output untouched, and the first refused in the scenes' order is the
    // error. A scene's CPU time counts its build.
    let ran = std::thread::scope(|scope| -> anyhow::Result<(Vec<Done>, Output)> {
        let mut built = Vec::with_capacity(scenes.len());
        let mut go = Vec::with_capacity(scenes.len());
        let mut handles = Vec::with_capacity(scenes.len());
        for (((scene, pool), snap), ckpt) in scenes.iter().zip(&pools).zip(snapshots).zip(writers) {
            let (built_tx, built_rx) = std::sync::mpsc::sync_channel::<anyhow::Result<()>>(1);
            let (go_tx, go_rx) = std::sync::mpsc::sync_channel::<Go>(1);
            built.push(built_rx);
            go.push(go_tx);
            handles.push(scope.spawn(move || -> Ran {
                let cpu0 = pool.cpu_seconds();
                let bar_cell = std::sync::OnceLock::<ProgressBar>::new();
                let bar = &bar_cell;
                let job = move || {
                    pool.install(move || {
                        let sim = match make(scene) {
                            Ok(sim) => sim,
                            Err(e) => {
                                let _ = built_tx.send(Err(e.into()));
                                return Ok(None);
                            }
                        };
                        let _ = built_tx.send(Ok(()));
                        // nothing comes when another scene was refused (or the recording
                        // could not be opened): this one ends unrun
                        let Ok(Some((logger, b))) = go_rx.recv() else { return Ok(None) };
                        let bar = bar.get_or_init(|| b);
                        let mut logger = logger?;
                        let summary = run_one(scene, sim, c.max_steps, &mut logger, snap, ckpt, bar, panic_at)?;
                        Ok(Some((logger, summary)))
                    })
                };
                // a panic (a bug) ends this scene with one error line; the others go on and
                // the recording is closed as after any failure
                let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job)).unwrap_or_else(|p| {
                    if let Some(bar) = bar.get() {
                        bar.finish_and_clear();
                    }
                    Err(anyhow::anyhow!("internal error in scene '{}': {}", scene.name, panic_message(p.as_ref())))
                });
                ran.map(|r| {
                    r.map(|(logger, mut summary)| {
                        summary.cpu_s = pool.cpu_seconds() - cpu0;
                        (logger, summary)
                    })
                })
            }));
        }
        let join = |handles: Vec<std::thread::ScopedJoinHandle<'_, Ran>>| -> Vec<Ran> {
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|p| Err(anyhow::anyhow!("internal error: {}", panic_message(p.as_ref()))))
                })
                .collect()
        };
        // a thread that ended before saying (a panic while building) says why when joined
        let mut built: Vec<Option<anyhow::Result<()>>> = built.iter().map(|b| b.recv().ok()).collect();
        let refused = built.iter().position(|b| !matches!(b, Some(Ok(()))));
        // the recording opens only once every scene is built; `None`: a scene was refused
        let opened = match refused {
            None => Output::open(scenes, c, compare).map_err(Some),
            Some(_) => Err(None),
        };
        let output = match opened {
            Ok(output) => output,
            Err(open_failed) => {
                drop(go);
                let mut ran = join(handles);
                return Err(open_failed.unwrap_or_else(|| {
                    let k = refused.expect("no recording error without a refused scene");
                    match built.swap_remove(k) {
                        Some(Err(e)) => e,
                        _ => ran
                            .swap_remove(k)
                            .err()
                            .unwrap_or_else(|| anyhow::anyhow!("internal error: a scene ended unbuilt")),
                    }
                }));
            }
        };
        for (k, (scene, go)) in scenes.iter().zip(go).enumerate() {
            let bar = multi.add(progress::bar(&scene.name, show_progress));
            // a scene that ended already (it cannot: each waits for this) just drops its start
            let _ = go.send(Some((output.scene_logger(k, scene, c, compare), bar)));
        }
        let ran = join(handles)
            .into_iter()
            .map(|r| r.and_then(|r| r.ok_or_else(|| anyhow::anyhow!("internal error: a scene ended unrun"))))
            .collect();
        Ok((ran, output))
    });
    let (results, output) = ran?;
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
    let mut table = Vec::new();
    for (r, scene) in results.into_iter().zip(scenes) {
        table.push(match &r {
            Ok(s) => Ok(s.row()),
            Err(e) => Err((scene.name.clone(), format!("{e:#}"))),
        });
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
                if let Some(w) = s.checkpoint
                    && !c.quiet
                {
                    let (count, bytes, seconds) = w.stats();
                    eprintln!(
                        "checkpoint written to {} ({count} times, the last {:.1} MB, {:.3} s a write)",
                        w.path().display(),
                        bytes as f64 / 1e6,
                        seconds
                    );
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
    let ranks = blastwave::distributed::ranks();
    if ranks.size() > 1 && !c.quiet {
        let t = blastwave::distributed::traffic();
        let busy = blastwave::distributed::busy_seconds();
        let most = busy.iter().copied().fold(0.0, f64::max);
        let mean = busy.iter().sum::<f64>() / busy.len() as f64;
        eprintln!(
            "{} ranks: {} passes cut by active particles (busiest rank {:.3}x the mean), {:.1} MB received by the \
             lead ({:.0} items a pass), {:.2} s of its time in the exchange (waiting for the slowest rank included); \
             each rank's own share of the passes took {} s (busiest {:.3}x the mean; pass by pass the slowest \
             {:.3}x)",
            ranks.size(),
            t.passes,
            t.imbalance(ranks.size()),
            t.received as f64 / 1e6,
            t.items as f64 / t.passes.max(1) as f64,
            t.exchange_s,
            busy.iter().map(|b| format!("{b:.2}")).collect::<Vec<_>>().join(" / "),
            if mean > 0.0 { most / mean } else { 1.0 },
            t.time_imbalance(ranks.size())
        );
        // where the rest of the time goes: what is left after the own shares and the exchange
        // is done whole on every rank (the replicated part of a strong-scaling estimate)
        let [smoothing, passes, pairs] = t.phase_s;
        eprintln!(
            "the lead's {wall:.2} s: h iteration {smoothing:.2} s, density and force passes {passes:.2} s, pair \
             exchange {pairs:.2} s (of these, its own shares {:.2} s and exchanging results {:.2} s), the rest {:.2} s",
            busy.get(ranks.rank()).copied().unwrap_or(0.0),
            t.exchange_s,
            wall - smoothing - passes - pairs
        );
    }
    if compare {
        println!("{}", setups::summary_table(&table));
    }
    match first_err {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// What one scene's run ended with.
struct Summary {
    name: String,
    particles: usize,
    steps: u64,
    time: f64,
    energy_rel: f64,
    /// Energy individual stepping booked to u, relative to the initial total (0 otherwise).
    booked_rel: f64,
    /// A barotropic gas has no energy equation: what viscosity dissipates is lost, not heat.
    barotropic: bool,
    /// For a blast: the measured shock radius and, where exact, the exact one; else `None`.
    shock: Option<(Option<f64>, Option<f64>)>,
    front_radius: f64,
    l1_density: Option<f64>,
    snapshot: Option<PathBuf>,
    /// The checkpoint writer, if it wrote (or kept) the file.
    checkpoint: Option<CheckpointWriter>,
    /// The final state.
    last: Frame,
    /// CPU seconds of the scene's worker pool.
    cpu_s: f64,
}

impl Summary {
    /// The scene's row of a comparison's summary table.
    fn row(&self) -> setups::Row {
        let radius = match self.shock {
            Some((measured, _)) => ("shock", measured),
            None => ("front", Some(self.front_radius)),
        };
        setups::Row {
            name: self.name.clone(),
            particles: self.particles,
            steps: self.steps,
            time: self.time,
            radius,
            energy_rel: self.energy_rel,
            cpu_s: self.cpu_s,
        }
    }

    /// The line printed at the end of the run: the size of the run, the energy change (with a
    /// note for a barotropic gas), the shock radius of a blast or the front radius of a cloud,
    /// and the L1 density error where exact.
    fn line(&self, wall: f64) -> String {
        let note = if self.barotropic {
            "; barotropic: viscous heat is not kept".to_owned()
        } else if self.booked_rel != 0.0 {
            format!("; kick work booked to u {:+.3e}", self.booked_rel)
        } else {
            String::new()
        };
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
    mut sim: Box<dyn Sim>,
    max_steps: Option<u64>,
    logger: &mut SceneLogger,
    snapshot: Option<PathBuf>,
    mut checkpoint: Option<CheckpointWriter>,
    bar: &ProgressBar,
    panic_at: Option<u64>,
) -> anyhow::Result<Summary> {
    let exact = blastwave::reference::for_scene(scene)?;
    let e0 = sim.diagnostics().total;
    logger.say = Some(bar.clone());
    let mut progress = Progress::new(bar, scene.t_end, max_steps);
    let mut panic = PanicAt(panic_at);
    let result = {
        let mut observers: Vec<&mut dyn Observer> = vec![logger, &mut progress, &mut panic];
        if let Some(w) = checkpoint.as_mut() {
            observers.push(w);
        }
        // the ranks of a distributed run stop at the same step
        driver::run_until(sim.as_mut(), &mut observers, &|| blastwave::distributed::agree(interrupt::received()))
    };
    bar.finish_and_clear();
    let last = sim.frame();
    // The state of the last completed step is written on success and on an interrupt (the
    // checkpoint too: the writer has written it already at the end of a finished run); after a
    // numerical failure it is not physical, and the last checkpoint stays as it was.
    let interrupted = matches!(result, Err(Error::Interrupted { .. }));
    let snap_path = match snapshot {
        Some(path) if result.is_ok() || interrupted => {
            snapshot::write_file(&path, &scene.name, &last)
                .with_context(|| format!("writing snapshot {}", path.display()))?;
            Some(path)
        }
        _ => None,
    };
    if let Some(w) = checkpoint.as_mut()
        && interrupted
    {
        w.write(sim.as_ref())?;
        eprintln!(
            "checkpoint of step {} written to {}: continue with `blastwave resume {}`",
            sim.steps(),
            w.path().display(),
            w.path().display()
        );
    }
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
        // a growing box's added ambient gas is not an energy error
        energy_rel: if e0 != 0.0 { (d.total - d.added - e0) / e0.abs() } else { 0.0 },
        booked_rel: if e0 != 0.0 { d.booked / e0.abs() } else { 0.0 },
        barotropic: matches!(scene.physics.eos, blastwave::physics::Eos::Barotropic { .. }),
        shock,
        front_radius: d.front_radius,
        l1_density: exact.as_deref().and_then(|e| blastwave::reference::l1_density(e, &last)),
        snapshot: snap_path,
        checkpoint: checkpoint.filter(|w| w.in_file().is_some()),
        last,
        cpu_s: 0.0,
    })
}

/// For the tests only (see [`TEST_PANIC_ENV`]): panics in a pool worker at the given step.
struct PanicAt(Option<u64>);

impl Observer for PanicAt {
    fn observe(&mut self, sim: &dyn Sim, _frame: Option<&Frame>) -> blastwave::Result<()> {
        if self.0 == Some(sim.steps()) {
            use rayon::prelude::*;
            let step = sim.steps();
            (0..64u64).into_par_iter().for_each(|i| {
                if i == 63 {
                    panic!("{TEST_PANIC_ENV}: a worker panics at step {step} as asked");
                }
            });
        }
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
    /// The bar to print messages for the user above (decimation, fallbacks; each names its
    /// scene already).
    say: Option<ProgressBar>,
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
                    Some(bar) => bar.suspend(|| eprintln!("{n}")),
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

/// The sink the flags ask for (the default one: a viewer if there is one, else a file).
#[cfg(feature = "rerun")]
fn choose_sink(c: &Common) -> Sink {
    if c.spawn {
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
    }
}

/// Refuses recording flags that cannot work (exit 2) before anything is built: an unknown
/// `--color-by`, a malformed `--connect` URL, `--serve` without the web viewer.
#[cfg(feature = "rerun")]
fn check_recording_flags(c: &Common) -> anyhow::Result<()> {
    let _: ColorBy = c.color_by.parse().map_err(|e: String| Error::input(format!("--color-by: {e}")))?;
    choose_sink(c).check().map_err(|e| Error::input(e.to_string()))?;
    Ok(())
}

/// The recording file the sink may write, for the output checks: the `--save` file, the default
/// `blastwave.rrd`, or the one a viewer that does not answer falls back to.
#[cfg(feature = "rerun")]
fn recording_files(c: &Common) -> Vec<OutputFile> {
    match choose_sink(c) {
        Sink::Save(p) if c.save.is_some() => vec![OutputFile::new("--save", p)],
        Sink::Save(p) => vec![OutputFile::new("the default recording", p)],
        Sink::Spawn | Sink::Connect(_) => vec![OutputFile::new("the fallback recording", record::DEFAULT_RRD)],
        Sink::Serve | Sink::Headless => Vec::new(),
    }
}

#[cfg(not(feature = "rerun"))]
fn check_recording_flags(c: &Common) -> anyhow::Result<()> {
    if c.spawn || c.connect.is_some() || c.save.is_some() || c.serve {
        return Err(
            Error::input("this blastwave was built without the `rerun` feature: only --headless is available").into()
        );
    }
    Ok(())
}

#[cfg(not(feature = "rerun"))]
fn recording_files(_c: &Common) -> Vec<OutputFile> {
    Vec::new()
}

#[cfg(feature = "rerun")]
impl Output {
    fn open(scenes: &[Scene], c: &Common, compare: bool) -> anyhow::Result<Output> {
        let sink = choose_sink(c);
        let specs: Vec<record::blueprint::SceneSpec> = scenes.iter().map(record::blueprint::SceneSpec::of).collect();
        let layout = if compare {
            record::blueprint::Layout::Compare(specs)
        } else {
            record::blueprint::Layout::Single(specs.into_iter().next().context("no scene")?)
        };
        let blueprint = layout.blueprint();
        let fallback = PathBuf::from(record::DEFAULT_RRD);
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
        if self.serving && interrupt::received().is_none() {
            eprintln!("the run is over; still serving the viewer: press Ctrl-C to stop");
            while interrupt::received().is_none() {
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
    fn open(_scenes: &[Scene], _c: &Common, _compare: bool) -> anyhow::Result<Output> {
        Ok(Output {})
    }
    fn scene_logger(&self, _k: usize, _scene: &Scene, c: &Common, _compare: bool) -> anyhow::Result<SceneLogger> {
        Ok(SceneLogger { every: c.log_every, say: None })
    }
    fn finish(&self) {}
    fn report(self) {}
}

/// Writes the layouts under `out`; a place that cannot be written is bad input (exit 2, one line).
#[cfg(feature = "rerun")]
fn write_blueprints(out: &Path) -> anyhow::Result<()> {
    record::blueprint::write_all(out, &record::blueprint::standard_layouts())
        .map_err(|e| Error::input(format!("blueprint --out: {e}")))?;
    eprintln!("blueprints written to {}", out.display());
    Ok(())
}
