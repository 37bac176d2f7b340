//! Compares the front radius (99% of the mass) of a round cloud and of an elongated one of the
//! same area and density, over time: the elongated cloud's pressure gradient is steeper across
//! its short axis, so it expands faster there and its front runs ahead.
//!
//! cargo run --release --example front_radius

use blastwave::scene::{Layout, Region, Scene, Shape, presets::preset};
use blastwave::solver::{RunOptions, Sim, build};

fn cloud(name: &str, shape: Shape) -> Result<Scene, blastwave::Error> {
    let mut scene = preset("square-2d").ok_or_else(|| blastwave::Error::input("no square-2d preset"))?;
    scene.name = name.to_string();
    scene.regions = vec![Region {
        shape,
        layout: Layout::Lattice { spacing: 0.03 },
        density: 1.0,
        profile: None,
        velocity: Vec::new(),
        pressure: None,
    }];
    scene.t_end = 1.0;
    scene.validate()?;
    Ok(scene)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let round = cloud("round", Shape::Ball { center: vec![0.0, 0.0], radius: 0.5 })?;
    // same area as the disc: pi 0.5^2 = pi a b
    let long = cloud("elongated", Shape::Ellipsoid { center: vec![0.0, 0.0], semi_axes: vec![1.0, 0.25] })?;
    let mut sims: Vec<Box<dyn Sim>> =
        vec![build(&round, &RunOptions::default())?, build(&long, &RunOptions::default())?];
    println!("{:>6} {:>12} {:>12}", "t", "round", "elongated");
    for k in 1..=10 {
        let t = 0.1 * k as f64;
        for s in sims.iter_mut() {
            while s.time() < t - 1e-12 && !s.finished() {
                s.step()?;
            }
        }
        println!(
            "{:>6.2} {:>12.4} {:>12.4}",
            t,
            sims[0].diagnostics().front_radius,
            sims[1].diagnostics().front_radius
        );
    }
    Ok(())
}
