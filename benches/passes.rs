//! Micro-benchmarks of the hot parts: the three neighbour searches and the symmetrisation at
//! N = 1e4 and 1e5 in 2D and 3D, one whole evaluation (h, density, forces), and one full
//! kick–drift–kick step at N = 5e4 in 3D.
//!
//! cargo bench --bench passes [-- FILTER]

// criterion_group! generates undocumented functions
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

use blastwave::kernel::{CubicSpline, Kernel};
use blastwave::neighbours::{self, NeighbourList, NeighbourMethod, Point};
use blastwave::physics::Integrator;
use blastwave::scene::presets::preset;
use blastwave::solver::{RunOptions, Sim, Simulation};
use blastwave::space::{DVec2, DVec3};

/// A settled uniform cloud of about `n` particles (M4, hfact 1.2: ~58 neighbours in 3D, ~18 in 2D).
fn cloud<V: Point>(n: u64) -> Simulation<V> {
    let mut scene = preset("cloud-3d").expect("preset");
    if V::DIM == 2 {
        scene = preset("asymmetric-2d").expect("preset");
        scene.regions.truncate(1);
    }
    let scene = scene.with_particles(n).expect("rescale");
    Simulation::<V>::new(&scene, &RunOptions::default()).expect("build")
}

fn gather_of<V: Point>(s: &Simulation<V>, method: NeighbourMethod) -> NeighbourList {
    let pos: Vec<V> = s.particles.iter().map(|p| p.pos).collect();
    let radius: Vec<f64> = s.particles.iter().map(|p| CubicSpline::SUPPORT * p.h).collect();
    neighbours::gather(method, &pos, &radius)
}

fn passes<V: Point>(c: &mut Criterion) {
    let mut group = c.benchmark_group(format!("passes-{}d", V::DIM));
    group.sample_size(10);
    for n in [10_000u64, 100_000] {
        let mut s = cloud::<V>(n);
        let gather = gather_of(&s, NeighbourMethod::Kdtree);
        let label = format!("{}", s.len());
        group.bench_function(BenchmarkId::new("evaluate", &label), |b| b.iter(|| s.refresh()));
        for method in [NeighbourMethod::Kdtree, NeighbourMethod::Cells] {
            group.bench_function(BenchmarkId::new(format!("neighbours-{}", method.as_str()), &label), |b| {
                b.iter(|| gather_of(&s, method))
            });
        }
        if n <= 10_000 {
            group.bench_function(BenchmarkId::new("neighbours-brute", &label), |b| {
                b.iter(|| gather_of(&s, NeighbourMethod::Brute))
            });
        }
        group.bench_function(BenchmarkId::new("symmetrise", &label), |b| b.iter(|| gather.symmetrised()));
    }
    group.finish();
}

fn full_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step-3d");
    group.sample_size(10);
    let mut scene = preset("cloud-3d").expect("preset").with_particles(50_000).expect("rescale");
    scene.physics.integrator = Integrator::Kdk;
    scene.t_end = 1e9;
    let mut sim = Simulation::<DVec3>::new(&scene, &RunOptions::default()).expect("build");
    group.bench_function(BenchmarkId::new("kdk", sim.len()), |b| b.iter(|| sim.step().expect("step")));
    group.finish();
}

criterion_group!(benches, passes::<DVec2>, passes::<DVec3>, full_step);
criterion_main!(benches);
