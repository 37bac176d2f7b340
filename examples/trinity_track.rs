//! Temporary: the trinity-3d shock track.
use blastwave::scene::presets;
use blastwave::solver::{RunOptions, build};
fn main() {
    let s = presets::preset("trinity-3d").expect("preset");
    let mut sim = build(&s, &RunOptions::default()).expect("build");
    while !sim.finished() {
        sim.step().expect("step");
        let f = sim.frame();
        let t = f.time();
        let r = blastwave::analysis::shock::shock_radius(&f).unwrap_or(f64::NAN);
        let rs = 1.0328 * (8.4e13 * t * t / 1.2f64).powf(0.2);
        println!("{t:.5e} {r:.2} {rs:.2} {:.4}", r / rs);
    }
}
