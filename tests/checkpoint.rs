//! Checkpoints and restart (issue 11 item 6): a run of 2N steps equals N steps, a checkpoint
//! file and N resumed steps bit for bit (every particle field, the scheme's fields, the clocks of
//! individual stepping and the counters); a truncated, corrupted or other-version file is refused
//! with exit 2 and one line; `run --checkpoint` writes it at its cadence, at the end and when a
//! signal stops the run; `resume` continues it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common;

use blastwave::checkpoint::{self, FORMAT_VERSION, HEADER_LEN};
use blastwave::physics::Stepping;
use blastwave::scene::Scene;
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, Sim, build, restore};
use common::blastwave;

fn scene(name: &str, particles: Option<u64>) -> Scene {
    let s = preset(name).expect("preset");
    match particles {
        Some(n) => s.with_particles(n).expect("rescale"),
        None => s,
    }
}

fn steps(sim: &mut dyn Sim, n: u64) {
    for _ in 0..n {
        assert!(!sim.finished(), "the scene ends before the test's steps");
        sim.step().expect("step");
    }
}

/// Every particle's fields as bits, by id, for a readable failure.
fn particle_bits(sim: &dyn Sim) -> Vec<(u32, Vec<u64>)> {
    let f = sim.frame();
    let mut rows: Vec<(u32, Vec<u64>)> = (0..f.len())
        .map(|i| {
            let mut v: Vec<u64> = f.positions[i].iter().chain(&f.velocities[i]).map(|x| x.to_bits()).collect();
            v.push(f.masses[i].to_bits());
            v.extend(f.columns.iter().map(|c| c.values[i].to_bits()));
            (f.ids[i], v)
        })
        .collect();
    rows.sort_by_key(|r| r.0);
    rows
}

/// Runs `scene` 2n steps straight, and n steps, a checkpoint (through the file's bytes) and n
/// resumed steps; asserts the two end states are the same bits.
fn resumed_equals_straight(scene: &Scene, n: u64) {
    let opts = RunOptions::default();
    let mut straight = build(scene, &opts).expect("build");
    steps(straight.as_mut(), 2 * n);

    let mut first = build(scene, &opts).expect("build");
    steps(first.as_mut(), n);
    let bytes = checkpoint::encode(first.scene(), &first.save_state().expect("save")).expect("encode");
    drop(first);
    let ckpt = checkpoint::decode(&bytes).expect("decode");
    assert_eq!(&ckpt.scene, scene, "the scene comes back identical");
    assert_eq!(ckpt.state.step, n);
    let mut resumed = restore(&ckpt.scene, &ckpt.state, &ckpt.state.options(None)).expect("restore");
    assert_eq!(resumed.steps(), n);
    steps(resumed.as_mut(), n);

    assert_eq!(resumed.steps(), straight.steps());
    assert_eq!(resumed.time().to_bits(), straight.time().to_bits(), "time");
    let (a, b) = (particle_bits(straight.as_ref()), particle_bits(resumed.as_ref()));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x, y, "{}: particle {} differs after the resume", scene.name, x.0);
    }
    assert_eq!(a.len(), b.len());
    // and everything else the state holds: the scheme's fields, clocks, groups, counters
    let (sa, sb) = (straight.save_state().expect("save"), resumed.save_state().expect("save"));
    assert!(sa == sb, "{}: the complete states differ after the resume", scene.name);
}

#[test]
fn a_barotropic_seed_scene_resumes_bitwise() {
    // the original method with evolved h: relaxation and resets by step count, a Morton sort
    // every 10 steps (one before the checkpoint at step 12, one after it)
    resumed_equals_straight(&scene("square-2d", None), 12);
}

#[test]
fn a_modern_sedov_scene_resumes_bitwise_with_global_steps() {
    resumed_equals_straight(&scene("sedov-2d", Some(400)), 9);
    resumed_equals_straight(&common::free_sedov_3d().with_particles(512).expect("rescale"), 6);
    // the preset itself: a periodic box (its smallest, 18^3)
    resumed_equals_straight(&scene("sedov-3d", Some(5832)), 4);
}

#[test]
fn a_sedov_scene_with_individual_steps_resumes_bitwise() {
    // the clocks, the timeline and the Morton sort counter are in the state; the neighbour
    // index kept between substeps is not (it is rebuilt at the first step after the resume)
    let mut s = scene("sedov-2d", Some(600));
    s.physics.stepping = Stepping::Individual { dt_max: None };
    let mut sim = build(&s, &RunOptions::default()).expect("build");
    blastwave::driver::run_to_end(sim.as_mut()).expect("run");
    let total = sim.steps();
    assert!(total >= 30, "{total} steps");
    // early (the first Morton sort after the resume), and halfway (the whole run)
    for n in [3, total / 2] {
        resumed_equals_straight(&s, n);
    }
}

#[test]
fn a_one_dimensional_scene_resumes_bitwise() {
    resumed_equals_straight(&scene("sod-1d", Some(200)), 8);
}

#[test]
fn a_state_is_refused_by_a_scene_it_does_not_fit() {
    let s = scene("sedov-2d", Some(400));
    let mut sim = build(&s, &RunOptions::default()).expect("build");
    steps(sim.as_mut(), 2);
    let state = sim.save_state().expect("save");
    let mut other = scene("square-2d", None);
    other.name = s.name.clone();
    match restore(&other, &state, &state.options(None)) {
        Err(blastwave::Error::Input(m)) => assert!(m.contains("does not fit"), "{m}"),
        Ok(_) => panic!("a sedov state restored into square-2d"),
        Err(e) => panic!("{e}"),
    }
}

// ---- the command line -------------------------------------------------------------------

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("blastwave-ckpt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(0), "{err}");
    err
}

/// Asserts exit 2 and one error line containing `needle`.
fn refused(args: &[&str], needle: &str) {
    let o = blastwave(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(lines.len(), 1, "{args:?}: one error line: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
}

#[test]
fn run_then_resume_equals_one_run_and_bad_files_are_refused() {
    let dir = scratch("resume");
    let (straight, resumed, ckpt) = (dir.join("straight.csv"), dir.join("resumed.csv"), dir.join("run.ckpt"));
    let head = ["--headless", "--quiet"];
    let stepping = "physics.stepping.kind=individual";
    for (scene, set) in [("square-2d", None), ("sedov-2d", Some(stepping))] {
        let mut base = vec!["run", scene, "--particles", "400"];
        if let Some(set) = set {
            base.extend(["--set", set]);
        }
        base.extend(head);
        let run = |extra: &[&str]| blastwave(&[&base[..], extra].concat());
        ok(&run(&["--max-steps", "16", "--snapshot", s(&straight)]));
        ok(&run(&["--max-steps", "8", "--checkpoint", s(&ckpt), "--checkpoint-every", "3"]));
        // the file holds the last state: the end of the run (step 8), not step 6
        assert_eq!(checkpoint::read_file(&ckpt).expect("read").state.step, 8);
        let o = blastwave(&[&["resume", s(&ckpt), "--max-steps", "16", "--snapshot", s(&resumed)], &head[..]].concat());
        ok(&o);
        let (a, b) = (std::fs::read_to_string(&straight).expect("a"), std::fs::read_to_string(&resumed).expect("b"));
        assert!(a.contains("step=16") && a == b, "{scene}: 16 steps differ from 8 + 8 resumed");
    }

    // a truncated, a corrupted and an other-version checkpoint: exit 2, one line each
    let bytes = std::fs::read(&ckpt).expect("read");
    let bad = |name: &str, content: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, content).expect("write");
        p
    };
    let cut = bad("cut.ckpt", &bytes[..bytes.len() * 2 / 3]);
    refused(&["resume", s(&cut), "--headless"], "truncated");
    let cut = bad("cut-header.ckpt", &bytes[..HEADER_LEN - 3]);
    refused(&["resume", s(&cut), "--headless"], "truncated");
    let mut flipped = bytes.clone();
    let k = HEADER_LEN + (bytes.len() - HEADER_LEN) / 2;
    flipped[k] ^= 0x10;
    let flipped = bad("flipped.ckpt", &flipped);
    refused(&["resume", s(&flipped), "--headless"], "corrupted");
    let mut other = bytes.clone();
    other[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let other = bad("other.ckpt", &other);
    refused(&["resume", s(&other), "--headless"], &format!("format version {}", FORMAT_VERSION + 1));
    let text = bad("scene.ckpt", b"name = \"x\"\n");
    refused(&["resume", s(&text), "--headless"], "not a blastwave checkpoint");
    refused(&["resume", s(&dir.join("missing.ckpt")), "--headless"], "missing.ckpt");
    // the file refused is left as it was
    assert_eq!(std::fs::read(&flipped).expect("read")[k], bytes[k] ^ 0x10);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn checkpoint_flags_and_outputs_are_checked_before_running() {
    let dir = scratch("flags");
    let ckpt = dir.join("a.ckpt");
    let c = s(&ckpt);
    refused(&["run", "square-2d", "--headless", "--checkpoint", c, "--checkpoint-every", "0"], "--checkpoint-every");
    refused(&["run", "square-2d", "--headless", "--checkpoint", c, "--checkpoint-wall", "-1"], "--checkpoint-wall");
    refused(&["run", "square-2d", "--headless", "--checkpoint", c, "--snapshot", c], "give each output its own file");
    refused(&["run", "square-2d", "--headless", "--checkpoint", s(&dir)], "is a directory");
    let scene = dir.join("mine.toml");
    std::fs::write(&scene, blastwave(&["scenes", "--show", "square-2d"]).stdout).expect("scene");
    refused(&["run", s(&scene), "--headless", "--checkpoint", s(&scene)], "is the scene file");
    // clap's own refusals (exit 2): a cadence without a file, both cadences
    let o = blastwave(&["run", "square-2d", "--headless", "--checkpoint-every", "3"]);
    assert_eq!(o.status.code(), Some(2));
    let o = blastwave(&[
        "run",
        "square-2d",
        "--headless",
        "--checkpoint",
        c,
        "--checkpoint-every",
        "3",
        "--checkpoint-wall",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!ckpt.exists(), "nothing was written by a refused run");

    // resume: its checkpoint may be kept up to date in place, but no other output may be it
    ok(&blastwave(&["run", "square-2d", "--headless", "--quiet", "--max-steps", "3", "--checkpoint", c]));
    let before = std::fs::read(&ckpt).expect("read");
    refused(&["resume", c, "--headless", "--snapshot", c], "is the checkpoint being resumed");
    refused(&["resume", c, "--headless", "--particles", "100"], "keeps its checkpoint's");
    refused(&["resume", c, "--headless", "--max-steps", "2"], "at step 3");
    assert_eq!(std::fs::read(&ckpt).expect("read"), before, "a refused resume leaves the checkpoint whole");
    ok(&blastwave(&["resume", c, "--headless", "--quiet", "--max-steps", "5", "--checkpoint", c]));
    assert_eq!(checkpoint::read_file(&ckpt).expect("read").state.step, 5);
    // at its end already: nothing to resume (global stepping may go further with --t-end)
    ok(&blastwave(&["run", "square-2d", "--headless", "--quiet", "--t-end", "0.05", "--checkpoint", c]));
    refused(&["resume", c, "--headless"], "nothing to resume");
    ok(&blastwave(&["resume", c, "--headless", "--quiet", "--t-end", "0.08"]));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn compare_writes_one_checkpoint_a_scene_named_as_the_snapshots() {
    let dir = scratch("compare");
    let base = dir.join("c.ckpt");
    let o = blastwave(&[
        "compare",
        "square-2d",
        "gas-ball-1d",
        "--headless",
        "--quiet",
        "--max-steps",
        "4",
        "--checkpoint",
        s(&base),
    ]);
    ok(&o);
    for name in ["square-2d", "gas-ball-1d"] {
        let p = dir.join(format!("c-{name}.ckpt"));
        let c = checkpoint::read_file(&p).expect("a checkpoint per scene");
        assert_eq!((c.scene.name.as_str(), c.state.step), (name, 4));
    }
    assert!(!base.exists());
    let _ = std::fs::remove_dir_all(dir);
}

/// SIGTERM (and Ctrl-C, SIGHUP: the same path) writes the checkpoint of the interrupted step,
/// and the resumed run ends where a run that was never stopped does.
#[test]
fn a_signal_writes_the_checkpoint_of_the_interrupted_step() {
    let dir = scratch("signal");
    let ckpt = dir.join("t.ckpt");
    let child = Command::new(env!("CARGO_BIN_EXE_blastwave"))
        .args(["run", "square-2d", "--t-end", "1e6", "--headless", "--quiet", "--threads", "1"])
        .args(["--checkpoint", s(&ckpt), "--checkpoint-every", "20"])
        .env("CI", "1")
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    while !ckpt.exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "the run never wrote its checkpoint");
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{err}");
    let step: u64 = err
        .split("interrupted at step ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("the interrupted step in: {err}"));
    assert!(err.contains("blastwave resume"), "{err}");
    let c = checkpoint::read_file(&ckpt).expect("the checkpoint after the signal");
    assert_eq!(c.state.step, step, "the checkpoint is of the interrupted step");
    assert!(step >= 20);

    let (straight, resumed) = (dir.join("straight.csv"), dir.join("resumed.csv"));
    let end = (step + 3).to_string();
    ok(&blastwave(&[
        "run",
        "square-2d",
        "--t-end",
        "1e6",
        "--headless",
        "--max-steps",
        &end,
        "--snapshot",
        s(&straight),
    ]));
    ok(&blastwave(&["resume", s(&ckpt), "--headless", "--max-steps", &end, "--snapshot", s(&resumed)]));
    assert_eq!(std::fs::read(&straight).expect("a"), std::fs::read(&resumed).expect("b"));
    let _ = std::fs::remove_dir_all(dir);
}
