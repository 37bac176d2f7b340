//! What the viewer costs a run: the time of a solver step against the time to build and log a
//! frame (particles, slice, legend, framing box, profiles) and to draw the SPH density map, for
//! a 3D blast of about 1e5 particles (the figure DESIGN asks for: logging with maps on at most
//! 10 % of the step time at the default settings).
//!
//! cargo run --release --example viewer_overhead [-- PARTICLES STEPS]

use std::time::Instant;

use blastwave::analysis::map::{Grid, density_map};
use blastwave::record::{self, RecordOptions, Recorder, Sink, blueprint};
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, build};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let particles: u64 = args.next().map(|a| a.parse()).transpose()?.unwrap_or(100_000);
    let steps: u64 = args.next().map(|a| a.parse()).transpose()?.unwrap_or(10);
    let scene = preset("sedov-3d").ok_or("no sedov-3d preset")?.with_particles(particles)?;
    let mut sim = build(&scene, &RunOptions::default())?;
    let rrd = std::env::temp_dir().join(format!("blastwave-overhead-{}.rrd", std::process::id()));
    let recorder = Recorder::open(&Sink::Save(rrd.clone()), &blueprint::single(&scene.name, 3, true))?;
    let exact = blastwave::reference::for_scene(&scene)?;
    let options = RecordOptions { kernel: scene.physics.kernel, blast: true, map_every: 0, ..RecordOptions::default() };
    let mut logger = recorder.scene(&scene.name, 3, &scene.to_toml(), options, exact);
    // The same frames once more, with a map on every logged frame: the difference is what a map
    // costs in the recorder (interpolation, colouring, PNG encoding, logging).
    let with_maps = RecordOptions { map_every: 1, ..options };
    let mut mapped = recorder.scene("with-maps", 3, "", with_maps, blastwave::reference::for_scene(&scene)?);

    let (mut step_s, mut frame_s, mut log_s, mut map_s, mut mapped_s) = (0.0, 0.0, 0.0, 0.0, 0.0);
    // One step first: the first one also builds the neighbour structures.
    sim.step()?;
    for _ in 0..steps {
        let t = Instant::now();
        sim.step()?;
        step_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let frame = sim.frame();
        frame_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        logger.log(&frame)?;
        recorder.flush()?;
        log_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        mapped.log(&frame)?;
        recorder.flush()?;
        mapped_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let b = blastwave::analysis::Aabb::of(&frame).ok_or("empty frame")?;
        let half = 0.5 * b.size(0).max(b.size(1));
        let c = b.center();
        let grid = Grid::covering([c[0] - half, c[0] + half], [c[1] - half, c[1] + half], record::DEFAULT_MAP_SIZE)
            .ok_or("no grid")?;
        let map = density_map(&frame, scene.physics.kernel, &grid).ok_or("no map")?;
        std::hint::black_box(&map);
        map_s += t.elapsed().as_secs_f64();
    }
    drop((logger, mapped));
    recorder.close()?;
    let n = steps as f64;
    let (step, frame, log, map, mapped) = (step_s / n, frame_s / n, log_s / n, map_s / n, mapped_s / n);
    let every = record::DEFAULT_MAP_EVERY as f64;
    // The recorder's map cost: logging with a map minus logging without.
    let map_logged = (mapped - log).max(map);
    let per_step = frame + log + map_logged / every;
    println!("sedov-3d, {} particles, {} threads, {steps} steps", sim.len(), rayon::current_num_threads());
    println!("solver step          {:8.1} ms", step * 1e3);
    println!("frame build          {:8.1} ms", frame * 1e3);
    println!("logging (no map)     {:8.1} ms", log * 1e3);
    println!("density map {}^2    {:8.1} ms interpolation only", record::DEFAULT_MAP_SIZE, map * 1e3);
    println!(
        "logging with a map   {:8.1} ms (a map costs {:.1} ms; drawn every {every} logged steps)",
        mapped * 1e3,
        map_logged * 1e3
    );
    println!(
        "viewer cost per step {:8.1} ms = {:.1} % of the step (every step logged, default maps)",
        per_step * 1e3,
        100.0 * per_step / step
    );
    println!(
        "recording            {:8.2} MB for {steps} frames of both loggers",
        std::fs::metadata(&rrd)?.len() as f64 / 1e6
    );
    std::fs::remove_file(&rrd).ok();
    Ok(())
}
