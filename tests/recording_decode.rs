//! The recording layout of DESIGN 8 is a contract: a short fake run is saved to an `.rrd`, decoded
//! with the SDK's own decoder, and every contract entity, component and step is checked.
#![cfg(feature = "rerun")]

use crate::common;

use std::path::{Path, PathBuf};

use blastwave::frame::{self, Column, Diagnostics, Frame};
use blastwave::record::decode::summarize;
use blastwave::record::{ColorBy, RecordOptions, Recorder, Sink, blueprint};
use blastwave::reference::Exact;

const STEPS: u64 = 5;

/// A scratch directory of this test process, removed by the caller.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("blastwave-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("recording test");
    dir
}

/// `n` particles on a line / disc / ball moving outward, with or without internal energy.
fn frame(dim: usize, n: usize, step: u64, with_u: bool) -> Frame {
    let t = step as f64 * 0.1;
    let positions: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let a = i as f64 * 2.399_963; // golden angle: spread over the disc / sphere
            let r = (1.0 + t) * ((i as f64 + 0.5) / n as f64).sqrt();
            match dim {
                1 => [r * a.cos().signum(), 0.0, 0.0],
                2 => [r * a.cos(), r * a.sin(), 0.0],
                _ => [r * a.cos(), r * a.sin(), r * (a * 0.5).cos()],
            }
        })
        .collect();
    let density: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
    let col = |field, values| Column { field, values };
    let mut columns = vec![
        col(frame::PRESSURE, density.iter().map(|r| 0.6 * r * r).collect()),
        col(frame::H, vec![0.05; n]),
        col(frame::SPEED, vec![t; n]),
    ];
    columns.insert(0, col(frame::DENSITY, density));
    if with_u {
        columns.push(col(frame::U, vec![1.5; n]));
    }
    Frame {
        dim,
        ids: (0..n as u32).collect(),
        velocities: positions.iter().map(|p| [p[0] * 0.1, p[1] * 0.1, p[2] * 0.1]).collect(),
        positions,
        masses: vec![1.0 / n as f64; n],
        columns,
        diagnostics: Diagnostics { step, time: t, dt: 0.1, total: 1.0, ..Default::default() },
        timebins: Vec::new(),
    }
}

/// An exact solution for the fake frames of a scene that has one: the gas ball of `dim`.
fn exact(dim: usize, with_profile: bool) -> Option<Box<dyn Exact>> {
    let preset = ["gas-ball-1d", "gas-ball-2d", "gas-ball-3d"][dim - 1];
    let scene = blastwave::scene::presets::preset(preset).expect("preset");
    with_profile.then(|| blastwave::reference::for_scene(&scene).expect("exact").expect("gas ball"))
}

fn check_scene(path: &Path, scene: &str, points: &str, with_u: bool, with_profile: bool) {
    let summary = summarize(path).expect("recording test");
    let steps = STEPS as usize + 1;
    let dim = if points == "Points3D" {
        3
    } else if scene.contains("1d") {
        1
    } else {
        2
    };
    let particles = format!("/{scene}/particles");
    assert_eq!(summary.steps(&particles), steps, "{summary:#?}");
    for component in [
        format!("{points}:positions"),
        format!("{points}:colors"),
        format!("{points}:radii"),
        "density".to_owned(),
        "pressure".to_owned(),
        "h".to_owned(),
        "speed".to_owned(),
        "color_by".to_owned(),
        "color_min".to_owned(),
        "color_max".to_owned(),
    ] {
        assert!(
            summary.has(&particles, &component),
            "{particles} lacks {component}: {:?}",
            summary.entities.get(&particles)
        );
    }
    assert_eq!(summary.has(&particles, "u"), with_u);
    for stat in common::CONTRACT_STATS {
        let entity = format!("/{scene}/{stat}");
        assert_eq!(summary.steps(&entity), steps, "{entity}");
        assert!(summary.has(&entity, "Scalars:scalars"), "{entity}");
    }
    let config = format!("/{scene}/config");
    assert!(summary.static_entities.contains(&config));
    assert!(summary.has(&config, "TextDocument:text"));
    for (rel, component) in [
        ("profile/density", "Points2D:positions"),
        ("profile/density_exact", "LineStrips2D:strips"),
        ("stats/error/l1_density", "Scalars:scalars"),
    ] {
        let entity = format!("/{scene}/{rel}");
        assert_eq!(summary.has(&entity, component), with_profile, "{entity}");
        assert_eq!(summary.steps(&entity), if with_profile { steps } else { 0 }, "{entity}");
    }
    // The extensions: profiles of velocity and pressure with axes, the framing box, the colour
    // legend, the slice (3D) and the density map (2D, 3D; every 2nd logged frame here).
    for (rel, component) in [
        ("profile/velocity", "Points2D:positions"),
        ("profile/velocity_exact", "LineStrips2D:strips"),
        ("profile/pressure", "Points2D:positions"),
        ("profile/pressure_exact", "LineStrips2D:strips"),
        ("profile/axes/density/lines", "LineStrips2D:strips"),
        ("profile/axes/density/labels", "Points2D:labels"),
        ("profile/axes/pressure/labels", "Points2D:labels"),
    ] {
        let entity = format!("/{scene}/{rel}");
        assert_eq!(summary.has(&entity, component), with_profile, "{entity}");
    }
    let extent = format!("/{scene}/view_extent");
    let extent_component = match dim {
        1 => "Points2D:positions",
        2 => "LineStrips2D:strips",
        _ => "LineStrips3D:strips",
    };
    assert!(summary.has(&extent, extent_component), "{extent}: {:?}", summary.entities.get(&extent));
    assert_eq!(summary.steps(&extent), steps);
    let legend = format!("/{scene}/legend");
    assert!(summary.has(&legend, "EncodedImage:blob"), "{legend}: {:?}", summary.entities.get(&legend));
    assert!(summary.steps(&legend) >= 1, "{legend}");
    let slice = format!("/{scene}/slice");
    assert_eq!(summary.has(&slice, "Points2D:positions"), dim == 3, "{slice}");
    if dim == 3 {
        assert_eq!(summary.steps(&slice), steps);
        assert!(summary.has(&slice, "density"));
        assert!(summary.max_points_per_entity[&slice] < 300, "only the particles near z = 0");
    }
    let map = format!("/{scene}/map/density");
    assert_eq!(summary.has(&map, "EncodedImage:blob"), dim >= 2, "{map}");
    // Steps 0, 2, 4 by the cadence (every 2nd logged frame); 5 is not the last here.
    assert_eq!(summary.steps(&map), if dim >= 2 { 3 } else { 0 }, "{map}");
}

#[test]
fn a_saved_compare_run_holds_the_contract_layout() {
    let dir = scratch("decode");
    let path = dir.join("run.rrd");
    let scenes = [("line-1d", 1, false, true), ("sedov-2d", 2, true, true), ("cloud-3d", 3, false, false)];
    let layout = blueprint::compare(&scenes.map(|(name, dim, _, _)| (name, dim)));
    let recorder = Recorder::open(&Sink::Save(path.clone()), &layout).expect("recording test");
    // One thread per scene, as `blastwave compare` may do: every row carries its own time.
    std::thread::scope(|s| {
        for (name, dim, with_u, with_profile) in scenes {
            let ex = exact(dim, with_profile);
            let options = RecordOptions { map_every: 2, map_size: 32, ..RecordOptions::default() };
            let mut scene = recorder.scene(name, dim, "[scene]\nname = \"x\"\n", options, ex);
            s.spawn(move || {
                for step in 0..=STEPS {
                    assert!(scene.wants(step));
                    scene.log(&frame(dim, 300, step, with_u)).expect("recording test");
                }
            });
        }
    });
    recorder.close().expect("recording test");

    let summary = summarize(&path).expect("recording test");
    assert_eq!(summary.application_ids.iter().collect::<Vec<_>>(), ["blastwave"]);
    assert!(summary.timelines.contains("step") && summary.timelines.contains("time"));
    assert_eq!(summary.blueprint_stores, 1, "the layout travels with the recording");
    check_scene(&path, "line-1d", "Points2D", false, true);
    check_scene(&path, "sedov-2d", "Points2D", true, true);
    check_scene(&path, "cloud-3d", "Points3D", false, false);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_flushed_recording_is_readable_without_closing() {
    // Ctrl-C: the CLI flushes and exits without the footer that `close` writes.
    let dir = scratch("flush");
    let path = dir.join("interrupted.rrd");
    let recorder =
        Recorder::open(&Sink::Save(path.clone()), &blueprint::single("s", 2, false)).expect("recording test");
    let mut scene = recorder.scene("s", 2, "", RecordOptions::default(), None);
    for step in 0..=STEPS {
        scene.log(&frame(2, 100, step, false)).expect("recording test");
    }
    recorder.flush().expect("recording test");
    let summary = summarize(&path).expect("recording test");
    assert_eq!(summary.steps("/s/particles"), STEPS as usize + 1);
    assert_eq!(summary.steps("/s/stats/front_radius"), STEPS as usize + 1);
    // Keep the recorder alive until after reading, as a process killed right after the flush would.
    drop(scene);
    drop(recorder);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn large_frames_are_thinned_to_max_points_and_log_every_is_honoured() {
    let dir = scratch("thin");
    let path = dir.join("thin.rrd");
    let recorder =
        Recorder::open(&Sink::Save(path.clone()), &blueprint::single("big", 3, false)).expect("recording test");
    let options = RecordOptions {
        log_every: 2,
        max_points: 1000,
        color_by: ColorBy(frame::U), // the scene has no u: falls back to density, says so once
        ..RecordOptions::default()
    };
    let mut scene = recorder.scene("big", 3, "", options, None);
    for step in 0..=STEPS {
        if scene.wants(step) {
            scene.log(&frame(3, 2500, step, false)).expect("recording test");
        }
    }
    assert_eq!(scene.display_stride(), 3);
    let notices = scene.take_notices();
    assert_eq!(notices.len(), 2, "{notices:?}");
    assert!(scene.take_notices().is_empty());
    drop(scene);
    recorder.close().expect("recording test");
    let summary = summarize(&path).expect("recording test");
    assert_eq!(summary.steps("/big/particles"), 3); // steps 0, 2, 4
    assert_eq!(summary.max_points_per_entity.get("/big/particles"), Some(&834));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn headless_records_nothing_and_wants_no_frames() {
    let recorder = Recorder::open(&Sink::Headless, &blueprint::single("h", 2, false)).expect("recording test");
    assert!(!recorder.is_enabled());
    let mut scene = recorder.scene("h", 2, "", RecordOptions::default(), None);
    assert!(!scene.wants(0));
    scene.log(&frame(2, 10, 0, false)).expect("recording test");
    recorder.flush().expect("recording test");
    assert!(recorder.how_to_open(None).is_none());
}

#[test]
fn inconsistent_frames_are_refused() {
    let recorder = Recorder::open(&Sink::Headless, &blueprint::single("h", 2, false)).expect("recording test");
    drop(recorder);
    let dir = scratch("bad");
    let path = dir.join("bad.rrd");
    let recorder = Recorder::open(&Sink::Save(path), &blueprint::single("b", 2, false)).expect("recording test");
    let mut scene = recorder.scene("b", 2, "", RecordOptions::default(), None);
    assert!(scene.log(&frame(3, 10, 0, false)).is_err());
    let mut f = frame(2, 10, 0, false);
    f.columns.iter_mut().find(|c| c.field == frame::H).expect("h").values.pop();
    let err = scene.log(&f).expect_err("recording: expected an error").to_string();
    assert!(err.contains("h has 9 values for 10 particles"), "{err}");
    drop(scene);
    recorder.close().expect("recording test");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_blast_logs_its_shock_radius_and_the_last_frame_its_map() {
    let dir = scratch("blast");
    let path = dir.join("blast.rrd");
    let preset = blastwave::scene::presets::preset("sedov-2d").expect("preset");
    let exact = blastwave::reference::for_scene(&preset).expect("exact");
    let recorder =
        Recorder::open(&Sink::Save(path.clone()), &blueprint::single("blast", 2, true)).expect("recording test");
    let options = RecordOptions { blast: true, map_every: 100, map_size: 16, ..RecordOptions::default() };
    let mut scene = recorder.scene("blast", 2, "", options, exact);
    for step in 0..STEPS {
        scene.log(&frame(2, 200, step, true)).expect("recording test");
    }
    let last = frame(2, 200, STEPS, true);
    scene.log_last(&last).expect("recording test");
    // Nothing moved since: refreshing the last frame logs nothing.
    assert!(!scene.refresh(&last).expect("recording test"));
    drop(scene);
    recorder.close().expect("recording test");
    let summary = summarize(&path).expect("recording test");
    let steps = STEPS as usize + 1;
    assert_eq!(summary.steps("/blast/stats/shock_radius"), steps);
    assert_eq!(summary.steps("/blast/stats/shock_radius_exact"), steps);
    // The first frame by the cadence, and the last whatever the cadence.
    assert_eq!(summary.steps_per_entity["/blast/map/density"].iter().copied().collect::<Vec<_>>(), [0, STEPS as i64]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn scenes_of_one_recording_share_the_frame_and_colour_range_after_a_refresh() {
    let dir = scratch("shared");
    let path = dir.join("shared.rrd");
    let recorder =
        Recorder::open(&Sink::Save(path.clone()), &blueprint::compare(&[("a", 2), ("b", 2)])).expect("recording test");
    let mut a = recorder.scene("a", 2, "", RecordOptions::default(), None);
    let mut b = recorder.scene("b", 2, "", RecordOptions::default(), None);
    // a finishes first, small; b grows afterwards: a's last frame must be drawn again.
    let small = frame(2, 100, 0, false);
    a.log_last(&small).expect("recording test");
    let mut big = frame(2, 100, 30, false);
    for d in big.columns.iter_mut().filter(|c| c.field == frame::DENSITY) {
        d.values.iter_mut().for_each(|v| *v *= 40.0);
    }
    b.log_last(&big).expect("recording test");
    assert!(a.refresh(&small).expect("recording test"), "a's scales moved");
    assert!(!b.refresh(&big).expect("recording test"), "b drew with the final scales");
    drop((a, b));
    recorder.close().expect("recording test");
    let summary = summarize(&path).expect("recording test");
    assert!(summary.has("/a/particles", "color_max"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_periodic_box_is_drawn_once_and_free_space_draws_none() {
    let dir = scratch("boundary");
    let path = dir.join("box.rrd");
    let boxed = |preset: &str| {
        let mut scene = blastwave::scene::presets::preset(preset).expect("preset");
        scene.boundary = blastwave::scene::Boundary::Periodic { lo: Vec::new(), hi: Vec::new() };
        scene.to_toml()
    };
    let scenes = [
        ("box-1d", 1, boxed("sod-1d")),
        ("box-2d", 2, boxed("sedov-2d")),
        ("box-3d", 3, boxed("sedov-3d")),
        ("free-3d", 3, blastwave::scene::presets::preset("sedov-3d-glass").expect("preset").to_toml()),
    ];
    let layout = blueprint::compare(&scenes.each_ref().map(|(name, dim, _)| (*name, *dim)));
    let recorder = Recorder::open(&Sink::Save(path.clone()), &layout).expect("recording test");
    for (name, dim, toml) in &scenes {
        let mut scene = recorder.scene(name, *dim, toml, RecordOptions::default(), None);
        for step in 0..2 {
            scene.log(&frame(*dim, 50, step, true)).expect("recording test");
        }
    }
    recorder.close().expect("recording test");
    let summary = summarize(&path).expect("recording test");
    for (entity, component) in [
        ("/box-1d/boundary", "LineStrips2D:strips"),
        ("/box-2d/boundary", "LineStrips2D:strips"),
        ("/box-3d/boundary", "LineStrips3D:strips"),
        ("/box-3d/slice/boundary", "LineStrips2D:strips"),
    ] {
        assert!(summary.static_entities.contains(entity), "{entity} is static: {:?}", summary.static_entities);
        assert!(summary.has(entity, component), "{entity}: {:?}", summary.entities.get(entity));
        assert_eq!(summary.steps(entity), 0, "{entity} is logged once, statically");
    }
    for entity in ["/free-3d/boundary", "/free-3d/slice/boundary"] {
        assert!(!summary.entities.contains_key(entity) && !summary.static_entities.contains(entity), "{entity}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
