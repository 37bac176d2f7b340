//! The command line: exit codes, one-line errors for bad input (refused before running), the
//! snapshot contract, and `scenes`.

use crate::common;

use common::{blastwave, stderr, tmp};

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

/// The files in `dir` other than `keep` (temporary or partial files left behind).
fn leftovers(dir: &std::path::Path, keep: &[&str]) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("read dir")
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| !keep.contains(&n.as_str()))
        .collect()
}

#[test]
fn outputs_never_destroy_inputs_nor_leave_partial_files() {
    let dir = tmp("safety");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let scene = dir.join("mine.toml");
    let o = blastwave(&["scenes", "--show", "square-2d"]);
    let scene_bytes = o.stdout;
    std::fs::write(&scene, &scene_bytes).expect("write scene");
    let old = b"old snapshot\n".to_vec();
    let snap = dir.join("p3.txt");
    std::fs::write(&snap, &old).expect("write old snapshot");
    let (s, p) = (scene.to_str().expect("path"), snap.to_str().expect("path"));
    // the scene file as the snapshot, directly and through a symlink
    refused(&["run", s, "--headless", "--snapshot", s], "refusing to overwrite an input");
    #[cfg(unix)]
    {
        let link = dir.join("link.csv");
        std::os::unix::fs::symlink(&scene, &link).expect("symlink");
        refused(&["run", s, "--headless", "--snapshot", link.to_str().expect("path")], "is the scene file");
        std::fs::remove_file(&link).expect("remove link");
    }
    refused(&["run", s, "--headless", "--snapshot", dir.to_str().expect("path")], "is a directory");
    // a run refused for another flag, and a run that fails (exit 3), leave the old snapshot
    refused(&["run", s, "--headless", "--max-points", "0", "--snapshot", p], "--max-points");
    let far = scene_file("floor2.toml", "t_end = 1.0", "t_end = 1e13");
    let o = blastwave(&["run", &far, "--headless", "--snapshot", p]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert_eq!(std::fs::read(&snap).expect("read"), old, "the old snapshot is untouched");
    assert_eq!(std::fs::read(&scene).expect("read"), scene_bytes, "the scene is untouched");
    assert_eq!(leftovers(&dir, &["mine.toml", "p3.txt"]), Vec::<String>::new(), "no partial file");
    // a good run replaces it whole
    let o = blastwave(&["run", s, "--headless", "--max-steps", "2", "--snapshot", p]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&snap).expect("read").starts_with("# scene=square-2d"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn wrong_runs_do_not_exit_0() {
    // a velocity whose square overflows: every particle finite, the kinetic energy not
    let f = scene_file("fast.toml", "density = 1.0\n", "density = 1.0\nvelocity = [1e300, 0.0]\n");
    let o = blastwave(&["run", &f, "--headless"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("step 0") && err.contains("kinetic energy = inf"), "{err}");
    assert_eq!(err.matches("square-2d").count(), 1, "the scene is named once: {err}");
    // a region so far out that its particles cannot be told apart
    let f = scene_file(
        "far.toml",
        "kind = \"box\"\nmin = [-0.5, -0.5]\nmax = [0.5, 0.5]",
        "kind = \"ball\"\ncenter = [1e300, 0.0]\nradius = 0.5",
    );
    refused(&["run", &f, "--headless"], "too small for its distance from the origin");
    // a blast with no gas within reach would lose its energy
    let o = blastwave(&["scenes", "--show", "sedov-2d"]);
    let text = String::from_utf8(o.stdout).expect("utf8");
    let text =
        text.replace("spacing = 0.0078125", "spacing = 0.05").replace("center = [0.0, 0.0]", "center = [3.0, 0.0]");
    let p = tmp("lost-blast.toml");
    std::fs::write(&p, text).expect("write");
    refused(
        &["run", p.to_str().expect("path"), "--headless"],
        "blast.center [3.0, 0.0] has no gas within the kernel support",
    );
}

#[test]
fn hfact_must_give_a_sane_neighbour_number() {
    let f = scene_file("hf-small.toml", "hfact = 1.2", "hfact = 1e-6");
    refused(&["run", &f, "--headless"], "gives 1.26e-11 neighbours for the m4 kernel in 2D");
    let f = scene_file("hf-large.toml", "hfact = 1.2", "hfact = 9.5");
    refused(&["run", &f, "--headless"], "it must give 3 to 1000 (hfact 0.489 to 8.921)");
    let f = scene_file("hf-ok.toml", "hfact = 1.2", "hfact = 2.0");
    let o = blastwave(&["run", &f, "--headless", "--max-steps", "2"]);
    assert!(o.status.success(), "hfact 2 (50 neighbours) runs: {}", stderr(&o));
}

#[test]
fn flags_that_cannot_work_are_refused() {
    refused(&["run", "square-2d", "--headless", "--threads", "5000"], "--threads must be 1 to");
    refused(&["run", "square-2d", "--headless", "--max-points", "0"], "--max-points must be at least 1");
    #[cfg(feature = "rerun")]
    refused(&["blueprint", "--out", "/proc/no-such-dir/x"], "blueprint --out");
}
