//! Recordings made by the command line (DESIGN 8): `run` and `compare` save every contract entity
//! at every logged step; with no viewer on the PATH the default sink saves `blastwave.rrd`; Ctrl-C
//! (and SIGTERM, SIGHUP) leave a decodable recording and exit 130 (143, 129); the committed `blueprints/*.rbl` are current.
#![cfg(feature = "rerun")]

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use blastwave::record::blueprint::{stale_files, standard_layouts};
use blastwave::record::decode::summarize;

const EXACT: &[&str] = &["profile/density", "profile/density_exact", "stats/error/l1_density"];

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("blastwave-rec-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn blastwave(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_blastwave"))
        .args(args)
        .current_dir(cwd)
        .env("CI", "1")
        .output()
        .expect("run blastwave")
}

fn check_scene(rrd: &Path, scene: &str, steps: usize, exact: bool) {
    let s = summarize(rrd).expect("decodable recording");
    assert!(s.application_ids.contains("blastwave"), "{:?}", s.application_ids);
    let exact_entities: &[&str] = if exact { EXACT } else { &[] };
    for e in ["particles"].iter().chain(&common::CONTRACT_STATS).chain(exact_entities) {
        let path = format!("/{scene}/{e}");
        assert_eq!(s.steps(&path), steps, "{path}: logged at every step");
    }
    let particles = &s.entities[&format!("/{scene}/particles")];
    for c in ["density", "pressure", "h", "speed"] {
        assert!(particles.contains(c), "particles carry {c}: {particles:?}");
    }
    assert!(s.static_entities.contains(&format!("/{scene}/config")), "static config");
    // The framing box at every step, and at least one colour legend.
    assert_eq!(s.steps(&format!("/{scene}/view_extent")), steps, "view_extent");
    assert!(s.steps(&format!("/{scene}/legend")) >= 1, "legend");
    assert!(s.timelines.contains("step") && s.timelines.contains("time"), "{:?}", s.timelines);
    assert!(s.blueprint_stores >= 1, "a blueprint is sent with the recording");
}

#[test]
fn run_saves_every_contract_entity_at_every_step() {
    let dir = scratch("run");
    let rrd = dir.join("a.rrd");
    let o = blastwave(&["run", "square-2d", "--max-steps", "20", "--save", rrd.to_str().expect("path")], &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    check_scene(&rrd, "square-2d", 21, false);
    // a scene with an exact solution also logs its profile and error
    let rrd = dir.join("g.rrd");
    let o = blastwave(
        &["run", "gas-ball-1d", "--max-steps", "6", "--log-every", "2", "--save", rrd.to_str().expect("path")],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    check_scene(&rrd, "gas-ball-1d", 4, true);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn compare_puts_both_scenes_in_one_recording() {
    let dir = scratch("compare");
    let rrd = dir.join("b.rrd");
    let o = blastwave(
        &[
            "compare",
            "square-2d",
            "asymmetric-2d",
            "--max-steps",
            "20",
            "--particles",
            "600",
            "--save",
            rrd.to_str().expect("p"),
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    check_scene(&rrd, "square-2d", 21, false);
    check_scene(&rrd, "asymmetric-2d", 21, false);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn without_a_viewer_the_default_sink_saves_a_file_and_says_how_to_open_it() {
    let dir = scratch("default");
    let o = Command::new(env!("CARGO_BIN_EXE_blastwave"))
        .args(["run", "gas-ball-1d", "--max-steps", "3", "--quiet"])
        .current_dir(&dir)
        .env("PATH", &dir) // no `rerun` anywhere on it
        .env_remove("DISPLAY")
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let rrd = dir.join("blastwave.rrd");
    assert!(rrd.exists(), "blastwave.rrd saved: {err}");
    assert!(err.contains("open it with: rerun"), "{err}");
    check_scene(&rrd, "gas-ball-1d", 4, true);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn unwritable_save_path_is_refused_before_the_run() {
    let dir = scratch("unwritable");
    let o = blastwave(&["run", "square-2d", "--save", "/nonexistent-dir/x.rrd"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(dir);
}

/// Ctrl-C, SIGTERM and SIGHUP each stop the run at a step boundary: the recording is closed
/// (decodable), the snapshot is written at the interrupted step, and the exit code is 128 + the
/// signal number.
#[test]
fn signals_flush_a_decodable_recording_write_the_snapshot_and_exit_128_plus_n() {
    for (signal, code, name) in [("INT", 130, "Ctrl-C"), ("TERM", 143, "SIGTERM"), ("HUP", 129, "SIGHUP")] {
        let dir = scratch(&format!("sig{signal}"));
        let rrd = dir.join("c.rrd");
        let snap = dir.join("c.csv");
        let child = Command::new(env!("CARGO_BIN_EXE_blastwave"))
            .args(["run", "square-2d", "--t-end", "1e6", "--save", rrd.to_str().expect("path")])
            .args(["--snapshot", snap.to_str().expect("path"), "--quiet"])
            .current_dir(&dir)
            .env("CI", "1")
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        // wait until steps are being written
        let start = Instant::now();
        while std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0) < 200_000 {
            assert!(start.elapsed() < Duration::from_secs(60), "the run never wrote its recording");
            std::thread::sleep(Duration::from_millis(50));
        }
        let status =
            Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().expect("kill");
        assert!(status.success());
        let out = child.wait_with_output().expect("wait");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{signal}: {err}");
        assert!(err.contains("interrupted at step") && err.contains(name), "{err}");
        let s = summarize(&rrd).expect("a decodable recording after the signal");
        let logged = s.steps("/square-2d/stats/energy/total");
        assert!(logged > 2, "steps logged before the interrupt");
        let header = std::fs::read_to_string(&snap).expect("the snapshot of the interrupted step");
        let step: usize = header
            .lines()
            .next()
            .and_then(|l| l.rsplit("step=").next())
            .and_then(|n| n.trim().parse().ok())
            .expect("a step in the header");
        assert!(step > 0 && step + 1 >= logged, "{signal}: snapshot at step {step}, {logged} steps logged");
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// `--save` onto the scene file is refused and leaves it whole; a `--connect` target that
/// answers TCP but is not a viewer falls back to `blastwave.rrd` and says so.
#[test]
fn save_never_overwrites_the_scene_and_a_silent_connect_target_falls_back_to_a_file() {
    let dir = scratch("safety");
    let scene = dir.join("mine.toml");
    let text = blastwave(&["scenes", "--show", "square-2d"], &dir).stdout;
    std::fs::write(&scene, &text).expect("write scene");
    let s = scene.to_str().expect("path");
    let o = blastwave(&["run", s, "--save", s], &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("refusing to overwrite an input"), "{err}");
    let o = blastwave(&["run", s, "--save", "same.out", "--snapshot", "same.out"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.join("same.out").exists(), "nothing written");
    assert_eq!(std::fs::read(&scene).expect("read"), text, "the scene is untouched");

    // a listener that accepts and never speaks
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = listener.local_addr().expect("addr").port();
    let held = std::thread::spawn(move || {
        let mut kept = Vec::new();
        for _ in 0..4 {
            match listener.accept() {
                Ok((c, _)) => kept.push(c),
                Err(_) => break,
            }
        }
        std::thread::sleep(Duration::from_secs(10));
    });
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let o = blastwave(&["run", "square-2d", "--max-steps", "5", "--connect", &url], &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("not a Rerun viewer") && err.contains("blastwave.rrd"), "{err}");
    check_scene(&dir.join("blastwave.rrd"), "square-2d", 6, false);
    drop(held);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn committed_blueprint_files_are_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("blueprints");
    let stale = stale_files(&dir, &standard_layouts()).expect("read blueprints");
    assert!(stale.is_empty(), "stale layouts (run `blastwave blueprint --out blueprints`): {stale:?}");
}

#[test]
fn a_blast_records_its_shock_radius_slice_and_map_and_says_so_at_the_end() {
    let dir = scratch("blast");
    let rrd = dir.join("s.rrd");
    let o = blastwave(
        &[
            "run",
            "sedov-3d",
            "--particles",
            "5832",
            "--max-steps",
            "4",
            "--map-every",
            "3",
            "--save",
            rrd.to_str().expect("p"),
        ],
        &dir,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("shock radius") && err.contains("(exact"), "{err}");
    assert!(!err.contains("front radius") && !err.contains("viscous heat"), "an ideal gas keeps its heat: {err}");
    check_scene(&rrd, "sedov-3d", 5, true);
    let s = summarize(&rrd).expect("decodable recording");
    for e in ["stats/shock_radius", "stats/shock_radius_exact", "slice", "view_extent"] {
        assert_eq!(s.steps(&format!("/sedov-3d/{e}")), 5, "{e}");
    }
    // Steps 0 and 3 by the cadence, and the last step.
    assert_eq!(s.steps("/sedov-3d/map/density"), 3);
    assert!(s.has("/sedov-3d/legend", "EncodedImage:blob"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_barotropic_cloud_reports_its_front_and_that_viscous_heat_is_not_kept() {
    let dir = scratch("baro");
    let o = blastwave(&["run", "square-2d", "--max-steps", "3", "--headless"], &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("front radius") && err.contains("viscous heat is not kept"), "{err}");
    assert!(!err.contains("shock radius"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}
