//! The command line: exit codes, one-line errors for bad input (refused before running), the
//! snapshot contract, and `scenes`.

use std::path::PathBuf;
use std::process::{Command, Output};

fn blastwave(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_blastwave")).args(args).env("CI", "1").output().expect("run blastwave")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("blastwave-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit code 2 and a single error line mentioning `needle`.
fn refused(args: &[&str], needle: &str) {
    let o = blastwave(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(lines.len(), 1, "{args:?}: one error line: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn scene_file(name: &str, from: &str, to: &str) -> String {
    let o = blastwave(&["scenes", "--show", "square-2d"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).expect("utf8");
    let changed = text.replace(from, to);
    assert_ne!(text, changed, "substitution applied");
    let p = tmp(name);
    std::fs::write(&p, changed).expect("write scene");
    p.to_string_lossy().into_owned()
}

#[test]
fn bad_input_exits_2_with_one_line() {
    refused(&["run", "no-such-scene", "--headless"], "unknown scene 'no-such-scene'");
    refused(&["run", "square-2d", "--headless", "--particles", "0"], "--particles");
    refused(&["run", "cloud-3d", "--headless", "--particles", "1000000000000"], "GiB");
    refused(&["run", "square-2d", "--headless", "--t-end", "-1"], "--t-end");
    refused(&["run", "square-2d", "--headless", "--log-every", "0"], "--log-every");
    refused(&["run", "square-2d", "--headless", "--threads", "0"], "--threads");
    refused(&["run", "square-2d", "--headless", "--map-size", "0"], "--map-size");
    refused(&["compare", "square-2d", "cloud-3d", "--headless", "--map-size", "5000"], "--map-size");
    refused(&["run", "square-2d", "--headless", "--snapshot", "/nonexistent-dir/x.csv"], "--snapshot");
    refused(&["scenes", "--show", "nope"], "unknown preset");
    let f = scene_file("gamma.toml", "gamma = 1.6666666666666667", "gamma = 1.0");
    refused(&["run", &f, "--headless"], "gamma");
    let f = scene_file("k.toml", "k = 0.6", "k = 0.0");
    refused(&["run", &f, "--headless"], "eos.k");
    let f = scene_file("unknown.toml", "seed = 1", "seed = 1\nspeed = 3");
    refused(&["run", &f, "--headless"], "speed");
    let f = scene_file("malformed.toml", "seed = 1", "seed = = 1");
    refused(&["run", &f, "--headless"], "line");
    refused(&["run", "/no/such/file.toml", "--headless"], "cannot read");
}

#[test]
fn collapsed_timestep_exits_3_naming_step_particle_and_quantity() {
    // dt ~ 1e-2 is below the floor of 1e-12 t_end when t_end = 1e13
    let f = scene_file("floor.toml", "t_end = 1.0", "t_end = 1e13");
    let snap = tmp("floor.csv");
    let o = blastwave(&["run", &f, "--headless", "--snapshot", snap.to_str().expect("path")]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("step 0") && err.contains("particle") && err.contains("dt"), "{err}");
}

#[test]
fn snapshot_follows_the_contract_in_every_dimension() {
    for (scene, dim, header) in [
        ("gas-ball-1d", 1, "id,x,vx,mass,density,pressure,h"),
        ("square-2d", 2, "id,x,y,vx,vy,mass,density,pressure,h"),
        ("cloud-3d", 3, "id,x,y,z,vx,vy,vz,mass,density,pressure,h"),
    ] {
        let p = tmp(&format!("{scene}.csv"));
        let o = blastwave(&[
            "run",
            scene,
            "--headless",
            "--quiet",
            "--particles",
            "200",
            "--max-steps",
            "3",
            "--snapshot",
            p.to_str().expect("path"),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = std::fs::read_to_string(&p).expect("snapshot");
        let mut lines = text.lines();
        let meta = lines.next().expect("meta");
        assert!(meta.starts_with(&format!("# scene={scene} dim={dim} t=")), "{meta}");
        assert!(meta.ends_with(" step=3"), "{meta}");
        assert_eq!(lines.next(), Some(header));
        let rows: Vec<&str> = lines.collect();
        assert!(rows.len() > 100);
        for (k, r) in rows.iter().enumerate() {
            let vals: Vec<f64> = r.split(',').map(|v| v.parse().expect("number")).collect();
            assert_eq!(vals.len(), header.split(',').count());
            assert_eq!(vals[0], k as f64, "rows by id");
            assert!(vals.iter().all(|v| v.is_finite()));
        }
    }
}

#[test]
fn scenes_lists_every_preset_and_show_prints_a_runnable_file() {
    let o = blastwave(&["scenes"]);
    let out = String::from_utf8_lossy(&o.stdout);
    for name in [
        "square-2d",
        "square-2d-dense",
        "square-2d-massive",
        "asymmetric-2d",
        "cloud-3d",
        "gas-ball-1d",
        "gas-ball-2d",
        "gas-ball-3d",
        "vacuum-1d",
    ] {
        assert!(out.lines().any(|l| l.starts_with(name)), "{name} listed");
    }
    let f = scene_file("runnable.toml", "seed = 1", "seed = 7");
    let o = blastwave(&["run", &f, "--headless", "--quiet", "--max-steps", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
}
