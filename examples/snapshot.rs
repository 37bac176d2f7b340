//! Builds a scene in code (a 2D polytropic disc, coarser than the preset and with KDK), runs it
//! through the public API and writes the final state as a CSV snapshot.
//!
//! cargo run --release --example snapshot -- [OUT.csv]

use blastwave::physics::Integrator;
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, build};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "gas-ball-2d.csv".to_string());
    let mut scene = preset("gas-ball-2d").ok_or("no gas-ball-2d preset")?.with_particles(2000)?;
    scene.name = "my-disc".into();
    scene.physics.integrator = Integrator::Kdk;
    scene.t_end = 0.5;
    let exact = blastwave::reference::for_scene(&scene)?.ok_or("gas-ball-2d has an exact solution")?;
    let mut sim = build(&scene, &RunOptions::default())?;
    blastwave::driver::run_to_end(sim.as_mut())?;
    let frame = sim.frame();
    let d = frame.diagnostics;
    let l1 = blastwave::reference::l1_density(exact.as_ref(), &frame);
    blastwave::snapshot::write_file(std::path::Path::new(&out), &scene.name, &frame)?;
    println!(
        "{} particles, {} steps to t = {}; front radius {:.4}, L1 density error {:.3e}; snapshot in {out}",
        sim.len(),
        sim.steps(),
        sim.time(),
        d.front_radius,
        l1.unwrap_or(f64::NAN)
    );
    Ok(())
}
