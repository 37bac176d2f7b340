//! A run whose state turns non-finite stops with the step, the particle and the quantity.

use blastwave::error::Error;
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, Sim, Simulation};
use blastwave::space::DVec2;

#[test]
fn non_finite_velocity_is_reported_with_particle_and_quantity() {
    let scene = preset("square-2d").expect("preset");
    let mut sim = Simulation::<DVec2>::new(&scene, &RunOptions::default()).expect("build");
    sim.step().expect("a good step");
    let k = 17;
    let before = sim.particles.clone();
    sim.particles[k].vel.x = f64::NAN;
    match sim.step() {
        Err(Error::Numerical { step, particle, quantity, .. }) => {
            assert_eq!(step, 2);
            // the NaN spreads to neighbours through the forces: the report names k or a neighbour
            assert!(quantity == "position" || quantity == "velocity", "{quantity}");
            let j = before.iter().position(|q| q.id == particle).expect("a real particle");
            let dist = (before[j].pos - before[k].pos).length();
            assert!(dist <= 2.0 * 2.0 * before[k].h.max(before[j].h), "particle {particle} is {dist} from the NaN");
        }
        other => panic!("expected a numerical failure, got {other:?}"),
    }
}
