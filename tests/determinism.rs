//! Results are bitwise identical at 1 and 2 threads and whichever neighbour search is used.

use crate::common;

use blastwave::neighbours::NeighbourMethod;
use blastwave::scene::presets::preset;
use blastwave::solver::RunOptions;

fn snapshot(name: &str, particles: u64, threads: usize, neighbours: NeighbourMethod, steps: u64) -> String {
    let scene = preset(name).expect("preset").with_particles(particles).expect("rescale");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let opts = RunOptions { neighbours, max_steps: Some(steps), ..Default::default() };
    let bytes = pool.install(|| common::run_snapshot(&scene, &opts));
    String::from_utf8(bytes).expect("utf8")
}

#[test]
fn bitwise_identical_across_thread_counts() {
    for (name, n) in [("asymmetric-2d", 1500), ("cloud-3d", 1500), ("gas-ball-1d", 300)] {
        let one = snapshot(name, n, 1, NeighbourMethod::Kdtree, 25);
        let two = snapshot(name, n, 2, NeighbourMethod::Kdtree, 25);
        assert!(one.lines().count() > 100);
        assert_eq!(one, two, "{name}: 1 vs 2 threads");
    }
}

#[test]
fn bitwise_identical_across_neighbour_searches() {
    for (name, n) in [("square-2d", 300), ("cloud-3d", 800)] {
        let k = snapshot(name, n, 2, NeighbourMethod::Kdtree, 15);
        let c = snapshot(name, n, 2, NeighbourMethod::Cells, 15);
        let b = snapshot(name, n, 2, NeighbourMethod::Brute, 15);
        assert_eq!(k, c, "{name}: kdtree vs cells");
        assert_eq!(k, b, "{name}: kdtree vs brute");
    }
}
