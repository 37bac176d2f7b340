//! Scene files: every preset round-trips through TOML and runs back to the identical result;
//! unknown keys and bad values are refused with a message naming the field.

use crate::common;

use blastwave::scene::Scene;
use blastwave::scene::presets::{PRESETS, preset};
use blastwave::solver::RunOptions;

#[test]
fn every_preset_round_trips_through_toml() {
    for (name, _) in PRESETS {
        let s = preset(name).expect("preset");
        let text = s.to_toml();
        let back = Scene::from_toml(&text, "test").unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        assert_eq!(s, back, "{name}");
    }
}

#[test]
fn toml_of_a_preset_runs_to_the_identical_result() {
    let s = preset("square-2d").expect("preset");
    let back = Scene::from_toml(&s.to_toml(), "test").expect("parse");
    let run = |scene: &Scene| common::run_snapshot(scene, &RunOptions { max_steps: Some(20), ..Default::default() });
    assert_eq!(run(&s), run(&back));
}

fn refused(text: &str) -> String {
    match Scene::from_toml(text, "bad.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => {
            assert_eq!(e.exit_code(), 2);
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "one line: {msg}");
            msg
        }
    }
}

fn base() -> String {
    preset("square-2d").expect("preset").to_toml()
}

#[test]
fn unknown_keys_are_errors() {
    let text = base().replace("seed = 1", "seed = 1\ncolour = \"red\"");
    let msg = refused(&text);
    assert!(msg.contains("colour"), "{msg}");
    let text = base().replace("kind = \"barotropic\"", "kind = \"barotropic\"\nkappa = 2");
    let msg = refused(&text);
    assert!(msg.contains("kappa"), "{msg}");
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let msg = refused("name = \"x\"\ndim = = 2\n");
    assert!(msg.contains("line 2") && msg.contains("column"), "{msg}");
}

#[test]
fn bad_values_name_their_field() {
    let cases = [
        ("gamma = 1.6666666666666667", "gamma = 1.0", "gamma"),
        ("gamma = 1.6666666666666667", "gamma = 0.5", "gamma"),
        ("k = 0.6", "k = -1.0", "eos.k"),
        ("k = 0.6", "k = nan", "eos.k"),
        ("t_end = 1.0", "t_end = 0.0", "t_end"),
        ("t_end = 1.0", "t_end = inf", "t_end"),
        ("density = 1.0", "density = -2.0", "density"),
        ("density = 1.0", "density = 0.0", "density"),
        ("hfact = 1.2", "hfact = 0.0", "hfact"),
        ("count = 300", "count = 0", "count"),
        ("dim = 2", "dim = 4", "dim"),
    ];
    for (from, to, field) in cases {
        let text = base().replace(from, to);
        assert_ne!(text, base(), "substitution {from} applied");
        let msg = refused(&text);
        assert!(msg.contains(field), "{to}: {msg}");
    }
}

#[test]
fn particle_counts_that_cannot_fit_are_refused_before_allocating() {
    let s = preset("cloud-3d").expect("preset");
    let e = s.with_particles(1_000_000_000_000).expect_err("too many");
    assert!(e.to_string().contains("GiB"), "{e}");
    assert!(s.with_particles(0).is_err());
}
