//! Setups without files through the command line (issue 13): `--set KEY=VALUE` on every command
//! that runs scenes, `compare --vary` sweeps and `SCENE@KEY=VALUE`, refusals with exit 2 naming the
//! key, and the round trip `scenes --show X --set k=v` -> file -> run, bitwise.

use crate::common;

use std::process::Output;

use common::{blastwave, stderr, stdout, tmp};

/// Asserts exit code 2, one error line, naming every one of `needles`.
fn refused(args: &[&str], needles: &[&str]) {
    let o = blastwave(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(lines.len(), 1, "{args:?}: one error line: {err}");
    for n in needles {
        assert!(lines[0].contains(n), "{args:?}: expected '{n}' in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// A short headless run of `args` (a few steps of a small cloud).
fn short(args: &[&str]) -> Output {
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--headless", "--quiet", "--particles", "300", "--max-steps", "4", "--threads", "2"]);
    blastwave(&all)
}

#[test]
fn scenes_show_prints_every_issue_example_resolved() {
    let o = blastwave(&[
        "scenes",
        "--show",
        "asymmetric-2d",
        "--set",
        "t_end=2",
        "--set",
        "physics.hfact=1.3",
        "--set",
        "physics.eos.gamma=1.4",
        "--set",
        "region.1.density=3",
        "--set",
        "region.0.shape.semi_axes=[1.0,0.3]",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.starts_with("# asymmetric-2d with --set t_end=2, physics.hfact=1.3"), "{text}");
    let scene = blastwave::scene::Scene::from_toml(&text, "shown").expect("the printed scene parses");
    let preset = blastwave::scene::presets::load("asymmetric-2d").expect("preset");
    assert_eq!((scene.t_end, scene.physics.hfact, scene.regions[1].density), (2.0, Some(1.3), 3.0));
    assert_ne!(scene.physics.eos, preset.physics.eos);
    assert_eq!(
        scene.regions[0].shape,
        blastwave::scene::Shape::Ellipsoid { center: vec![0.0, 0.0], semi_axes: vec![1.0, 0.3] }
    );
    assert_eq!(scene.name, "asymmetric-2d");
    // without --set: the preset exactly as before
    let plain = stdout(&blastwave(&["scenes", "--show", "asymmetric-2d"]));
    assert_eq!(blastwave::scene::Scene::from_toml(&plain, "plain").expect("parses"), preset);
}

#[test]
fn bad_overrides_exit_2_naming_the_key() {
    // wrong type
    refused(&["run", "asymmetric-2d", "--headless", "--set", "physics.hfact=abc"], &["physics.hfact=abc", "string"]);
    refused(&["run", "asymmetric-2d", "--headless", "--set", "seed=1.5"], &["seed=1.5"]);
    // out of range: the scene file's own check, with the key in front
    refused(
        &["run", "asymmetric-2d", "--headless", "--set", "region.1.density=-3"],
        &["--set region.1.density=-3", "region[1].density must be positive"],
    );
    refused(&["run", "asymmetric-2d", "--headless", "--set", "physics.eos.gamma=0.5"], &["physics.eos.gamma=0.5"]);
    // unknown key: the closest one suggested
    refused(
        &["run", "asymmetric-2d", "--headless", "--set", "physcs.hfact=1.3"],
        &["physcs.hfact", "did you mean 'physics.hfact'"],
    );
    refused(&["run", "asymmetric-2d", "--headless", "--set", "nokey"], &["--set nokey", "KEY=VALUE"]);
    // every command that takes --set refuses the same way, before anything runs
    refused(&["compare", "square-2d", "asymmetric-2d", "--headless", "--set", "t_end=-1"], &["t_end=-1", "t_end"]);
    refused(
        &["compare", "asymmetric-2d@region.1.densty=3", "square-2d", "--headless"],
        &["did you mean 'region.1.density'"],
    );
    refused(&["compare", "asymmetric-2d", "--vary", "region.1.density=2,-4", "--headless"], &["region.1.density=-4"]);
    refused(&["verify", "gas-ball-1d", "--set", "physics.hfatc=1.3"], &["did you mean 'physics.hfact'"]);
    refused(&["bench", "--quick", "--set", "t_end=0", "--out", tmp("bench-bad").to_str().expect("path")], &["t_end=0"]);
    refused(&["scenes", "--show", "sedov-2d", "--set", "physics.eos.gamma=1"], &["physics.eos.gamma=1"]);
    refused(&["scenes", "--set", "t_end=1"], &["--show"]);
    // more than eight scenes, or a single one
    refused(&["compare", "asymmetric-2d", "--vary", "region.1.density=1,2,3", "--vary", "seed=1,2,3"], &["9 scenes"]);
    refused(&["compare", "asymmetric-2d", "--headless"], &["at least two scenes"]);
}

#[test]
fn a_shown_variation_runs_bitwise_like_its_overrides() {
    let sets = ["--set", "region.1.density=3", "--set", "region.0.shape.semi_axes=[1.0,0.4]"];
    let mut show = vec!["scenes", "--show", "asymmetric-2d"];
    show.extend(sets);
    let o = blastwave(&show);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = tmp("knot3.toml");
    std::fs::write(&file, o.stdout).expect("write scene");
    let (a, b) = (tmp("from-file.csv"), tmp("from-set.csv"));
    let o = short(&["run", file.to_str().expect("path"), "--snapshot", a.to_str().expect("path")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut with_set = vec!["run", "asymmetric-2d", "--snapshot", b.to_str().expect("path")];
    with_set.extend(sets);
    let o = short(&with_set);
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (std::fs::read(&a).expect("snapshot"), std::fs::read(&b).expect("snapshot"));
    assert!(a.len() > 1000);
    assert!(a == b, "the snapshots differ");
    // and the override changed the run: the preset's own snapshot is another
    let c = tmp("preset.csv");
    assert!(short(&["run", "asymmetric-2d", "--snapshot", c.to_str().expect("path")]).status.success());
    assert!(std::fs::read(&c).expect("snapshot") != a);
}

#[test]
fn compare_vary_runs_one_scene_per_value_with_a_summary_table() {
    let o = short(&["compare", "asymmetric-2d", "--vary", "region.1.density=2,4,8"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let header = out.lines().position(|l| l.starts_with("scene ")).expect("table header");
    let rows: Vec<&str> = out.lines().skip(header + 1).take(3).collect();
    for (row, d) in rows.iter().zip(["2", "4", "8"]) {
        assert!(row.starts_with(&format!("asymmetric-2d[region.1.density={d}]")), "{out}");
        assert!(row.contains("front "), "{row}");
        // steps: the fourth column from the name
        let cols: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cols[2], "4", "{row}");
    }
    // the same lattice, so the same particle count, but a heavier knot: another run
    let cols = |r: &str| r.split_whitespace().map(str::to_string).collect::<Vec<_>>();
    assert_eq!(cols(rows[0])[1], cols(rows[2])[1]);
    assert_ne!(cols(rows[0])[4..], cols(rows[2])[4..], "{out}");
}

#[test]
fn compare_applies_set_to_every_scene_and_at_to_its_own() {
    let base = tmp("cmp.csv");
    let o = short(&[
        "compare",
        "square-2d",
        "square-2d@seed=7",
        "--set",
        "t_end=0.004",
        "--snapshot",
        base.to_str().expect("path"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    // both end at the shared t_end (without it, 4 steps reach t = 0.0047 and 0.0119)
    for name in ["square-2d ", "square-2d[seed=7] "] {
        let row = out.lines().find(|l| l.starts_with(name)).unwrap_or_else(|| panic!("{name}: {out}"));
        assert_eq!(row.split_whitespace().nth(3), Some("0.0040"), "{row}");
    }
    let a = std::fs::read_to_string(tmp("cmp-square-2d.csv")).expect("first snapshot");
    let b = std::fs::read_to_string(tmp("cmp-square-2d[seed=7].csv")).expect("second snapshot");
    assert!(a.starts_with("# scene=square-2d dim=2") && b.starts_with("# scene=square-2d[seed=7] dim=2"));
    // a different seed: different random positions
    assert_ne!(a.lines().nth(2), b.lines().nth(2));
}

/// The scenes of a comparison build side by side, each on its own pool's worker, and wait for one
/// another: one refused while building (a blast with no gas within its support) stops them all
/// before any output is written, and the first refused in the scenes' order is the error.
#[test]
fn compare_with_a_scene_refused_while_building_writes_nothing() {
    let base = tmp("refused.csv");
    let snap = base.to_str().expect("path");
    let far2 = "sedov-2d@blast.center=[9.0,9.0]";
    // (in free space: sedov-3d's periodic box refuses a centre outside it before building)
    let far3 = "sedov-3d@boundary.kind=free@blast.center=[9.0,9.0,9.0]";
    for (args, named) in [
        (vec!["compare", "sod-1d", far2], "sedov-2d[blast.center=[9.0,9.0]]"),
        (vec!["compare", far2, "sod-1d", far3, "--particles", "4096"], "sedov-2d[blast.center=[9.0,9.0]]"),
        (
            vec!["compare", "sod-1d", far3, far2, "--particles", "4096"],
            "sedov-3d[boundary.kind=free,blast.center=[9.0,9.0,9.0]]",
        ),
    ] {
        let mut all = args.clone();
        all.extend(["--headless", "--snapshot", snap, "--t-end", "0.001"]);
        refused(&all, &[named, "no gas within the kernel support"]);
        let left: Vec<_> = std::fs::read_dir(base.parent().expect("dir"))
            .expect("tmp dir")
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with("refused"))
            .collect();
        assert!(left.is_empty(), "{args:?}: no snapshot of any scene: {left:?}");
    }
}

#[test]
fn verify_takes_set() {
    let o = blastwave(&["verify", "gas-ball-1d", "--resolution", "100", "--set", "physics.hfact=1.3"]);
    let err = stderr(&o);
    assert!(err.contains("verify with --set physics.hfact=1.3"), "{err}");
    assert!(stdout(&o).contains("gas-ball-1d"), "{}", stdout(&o));
}

#[test]
fn set_switches_a_scene_to_individual_timesteps() {
    use blastwave::physics::Stepping;
    let show = |sets: &[&str]| {
        let mut args = vec!["scenes", "--show", "sedov-2d"];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = blastwave(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = stdout(&o);
        (blastwave::scene::Scene::from_toml(&text, "shown").expect("the printed scene parses"), text)
    };
    // sedov-2d steps individually (issue 9); the overrides set the table's keys
    let (scene, text) = show(&["physics.stepping.kind=individual"]);
    assert_eq!(scene.physics.stepping, Stepping::Individual { dt_max: None });
    assert!(text.contains("[physics.stepping]") && text.contains("kind = \"individual\""), "{text}");
    let (scene, _) = show(&["physics.stepping.kind=individual", "physics.stepping.dt_max=0.01"]);
    assert_eq!(scene.physics.stepping, Stepping::Individual { dt_max: Some(0.01) });
    let (scene, _) = show(&["physics.stepping={ kind = \"individual\", dt_max = 0.02 }"]);
    assert_eq!(scene.physics.stepping, Stepping::Individual { dt_max: Some(0.02) });

    // it runs, and not as the global step does (set back by the same key)
    let (a, b) = (tmp("individual.csv"), tmp("global.csv"));
    let o =
        short(&["run", "sedov-2d", "--set", "physics.stepping.kind=individual", "--snapshot", a.to_str().expect("p")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = short(&["run", "sedov-2d", "--set", "physics.stepping.kind=global", "--snapshot", b.to_str().expect("p")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (std::fs::read(&a).expect("snapshot"), std::fs::read(&b).expect("snapshot"));
    assert!(a.len() > 1000 && a != b);

    // refused, naming the key, where it cannot work: the seed presets use the original leapfrog
    refused(
        &["run", "asymmetric-2d", "--headless", "--set", "physics.stepping.kind=individual"],
        &["--set physics.stepping.kind=individual", "kdk"],
    );
    refused(
        &[
            "run",
            "sedov-2d",
            "--headless",
            "--set",
            "physics.stepping.kind=individual",
            "--set",
            "physics.stepping.dt_max=-1",
        ],
        &["--set physics.stepping.dt_max=-1", "dt_max must be positive"],
    );
    refused(
        &["run", "sedov-2d", "--headless", "--set", "physics.stepping.kind=block"],
        &["physics.stepping.kind=block"],
    );

    // and a sweep over it
    let o = short(&["compare", "sedov-2d", "--vary", "physics.stepping.kind=global,individual"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for name in ["sedov-2d[physics.stepping.kind=global] ", "sedov-2d[physics.stepping.kind=individual] "] {
        assert!(out.lines().any(|l| l.starts_with(name)), "{out}");
    }
}

/// The acceptance example: `compare asymmetric-2d --vary region.1.density=2,4,8 --save sweep.rrd`
/// makes one recording with the three scenes, each with its particles at every step and its
/// resolved config, and one blueprint laying them side by side.
#[cfg(feature = "rerun")]
#[test]
fn a_vary_sweep_makes_one_recording_with_every_scene() {
    use rerun::external::re_log_types::EntityPathPart;
    let rrd = tmp("sweep.rrd");
    let o = blastwave(&[
        "compare",
        "asymmetric-2d",
        "--vary",
        "region.1.density=2,4,8",
        "--particles",
        "300",
        "--max-steps",
        "4",
        "--threads",
        "2",
        "--quiet",
        "--save",
        rrd.to_str().expect("p"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = blastwave::record::decode::summarize(&rrd).expect("decodable recording");
    assert!(s.blueprint_stores >= 1, "a blueprint is sent with the recording");
    let roots: std::collections::BTreeSet<String> =
        s.entities.keys().filter_map(|e| e.strip_suffix("/particles")).map(str::to_string).collect();
    let expect: std::collections::BTreeSet<String> = ["2", "4", "8"]
        .iter()
        .map(|d| format!("/{}", EntityPathPart::new(format!("asymmetric-2d[region.1.density={d}]")).escaped_string()))
        .collect();
    assert_eq!(roots, expect);
    for root in &expect {
        assert_eq!(s.steps(&format!("{root}/particles")), 5, "{root}: logged at every step");
        assert!(s.static_entities.contains(&format!("{root}/config")), "{root}: static config");
    }
    // each scene's config is its resolved scene: the knot's density is the sweep's value
    let configs = config_texts(&rrd);
    for (root, d) in expect.iter().zip(["2", "4", "8"]) {
        let text = configs.get(&format!("{root}/config")).unwrap_or_else(|| panic!("{root}: no config in {configs:?}"));
        let scene = blastwave::scene::Scene::from_toml(text, "config").expect("the config parses");
        assert_eq!(scene.regions[1].density.to_string(), d, "{text}");
    }
}

/// The text of every `/<scene>/config` document in a recording, by entity path.
#[cfg(feature = "rerun")]
fn config_texts(rrd: &std::path::Path) -> std::collections::BTreeMap<String, String> {
    use rerun::external::arrow::array::{Array as _, AsArray as _};
    use rerun::external::re_log_types::LogMsg;
    let mut out = std::collections::BTreeMap::new();
    for msg in blastwave::record::decode::read_messages(rrd).expect("decodable recording") {
        let LogMsg::ArrowMsg(_, arrow) = &msg else { continue };
        let chunk = rerun::log::Chunk::from_arrow_msg(arrow).expect("a chunk");
        let entity = chunk.entity_path().to_string();
        if !entity.ends_with("/config") {
            continue;
        }
        for column in chunk.components().0.values() {
            if column.descriptor.component.as_str().ends_with(":text") && !column.list_array.is_empty() {
                let texts = column.list_array.values().as_string::<i32>().clone();
                out.insert(entity.clone(), texts.value(0).to_string());
            }
        }
    }
    out
}
