//! A box that grows with its blast (`[growth]`, trinity-3d): at its doubling the run keeps its
//! particle count, conserves mass-weighted momentum and (less the ambient gas added) energy,
//! holds its blast in the middle of a box twice as wide, and a checkpoint taken on either side of
//! the doubling resumes to the same bits as the straight run.

use blastwave::checkpoint;
use blastwave::scene::Scene;
use blastwave::scene::growth::schedule;
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, Sim, build, restore};

/// trinity-3d at 16^3 (the smallest periodic box of four kernel supports), ended a little after
/// its first doubling (1.17 ms).
fn small() -> (Scene, f64) {
    let mut s = preset("trinity-3d").expect("preset").with_particles(4096).expect("rescale");
    let first = schedule(&s).expect("schedule")[0];
    s.t_end = 1.25 * first;
    assert_eq!(schedule(&s).expect("schedule"), vec![first], "one doubling before t_end");
    (s, first)
}

/// The largest |coordinate| of any particle.
fn extent(sim: &dyn Sim) -> f64 {
    sim.frame().positions.iter().flat_map(|p| p.iter().map(|x| x.abs())).fold(0.0, f64::max)
}

#[test]
fn the_box_doubles_on_schedule_and_conserves_what_it_should() {
    let (scene, first) = small();
    let mut sim = build(&scene, &RunOptions::default()).expect("build");
    let n = sim.len();
    let e0 = sim.diagnostics().total;
    let half = 48.0;
    let mut grew_at = None;
    while !sim.finished() {
        let before = sim.time();
        sim.step().expect("step");
        let d = sim.diagnostics();
        if sim.time() < first {
            assert!(extent(sim.as_ref()) <= half, "before the doubling every particle is in the first box");
            assert_eq!(d.added, 0.0);
        } else if grew_at.is_none() {
            assert_eq!(before.max(sim.time()), first, "the step lands on the doubling");
            grew_at = Some(sim.steps());
            let x = extent(sim.as_ref());
            assert!(x > half && x <= 2.0 * half, "the new gas fills a box twice as wide: extent {x}");
            assert!(d.added > 0.0, "the new ambient gas brings its internal energy");
        }
        assert_eq!(sim.len(), n, "the particle count stays the same");
        // energy is conserved at the synchronised times (with individual steps, inactive
        // particles carry half kicks between): the doubling and the end
        if grew_at == Some(sim.steps()) || sim.finished() {
            let rel = (d.total - d.added - e0) / e0;
            assert!(rel.abs() < 1e-9, "step {}: energy less the added gas changed by {rel:e}", sim.steps());
        }
    }
    assert!(grew_at.is_some(), "the box doubled");
    let f = sim.frame();
    let (mut p, mut scale) = ([0.0f64; 3], 0.0);
    for (m, v) in f.masses.iter().zip(&f.velocities) {
        for k in 0..3 {
            p[k] += m * v[k];
        }
        scale += m * v.iter().map(|x| x * x).sum::<f64>().sqrt();
    }
    assert!(p.iter().all(|x| x.abs() <= 1e-10 * scale), "momentum {p:?} against sum m|v| = {scale}");
    assert_eq!(sim.time(), scene.t_end);
}

/// Every particle's fields as bits, by id.
fn bits(sim: &dyn Sim) -> Vec<(u32, Vec<u64>)> {
    let f = sim.frame();
    let mut rows: Vec<(u32, Vec<u64>)> = (0..f.len())
        .map(|i| {
            let mut v: Vec<u64> = f.positions[i].iter().chain(&f.velocities[i]).map(|x| x.to_bits()).collect();
            v.extend(f.columns.iter().map(|c| c.values[i].to_bits()));
            (f.ids[i], v)
        })
        .collect();
    rows.sort_by_key(|r| r.0);
    rows
}

#[test]
fn a_checkpoint_on_either_side_of_the_doubling_resumes_to_the_same_bits() {
    let (scene, first) = small();
    let opts = RunOptions::default();
    let mut straight = build(&scene, &opts).expect("build");
    let mut doubling_step = 0;
    while !straight.finished() {
        straight.step().expect("step");
        if doubling_step == 0 && straight.time() >= first {
            doubling_step = straight.steps();
        }
    }
    let end = straight.steps();
    let want = bits(straight.as_ref());
    assert!(doubling_step > 1 && doubling_step + 1 < end, "doubling at step {doubling_step} of {end}");
    for at in [doubling_step - 1, doubling_step + 1] {
        let mut first = build(&scene, &opts).expect("build");
        while first.steps() < at {
            first.step().expect("step");
        }
        let bytes = checkpoint::encode(first.scene(), &first.save_state().expect("save")).expect("encode");
        drop(first);
        let ckpt = checkpoint::decode(&bytes).expect("decode");
        let mut resumed = restore(&ckpt.scene, &ckpt.state, &ckpt.state.options(None)).expect("restore");
        while !resumed.finished() {
            resumed.step().expect("step");
        }
        assert_eq!(resumed.steps(), end, "checkpoint at step {at}");
        assert_eq!(resumed.time().to_bits(), straight.time().to_bits());
        let got = bits(resumed.as_ref());
        assert_eq!(got.len(), want.len());
        for (x, y) in want.iter().zip(&got) {
            assert_eq!(x, y, "checkpoint at step {at}: particle {} differs", x.0);
        }
    }
}
