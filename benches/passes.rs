//! Micro-benchmarks of the hot parts: the three neighbour searches and the symmetrisation at
//! N = 1e4 and 1e5 in 2D and 3D, one whole evaluation (h, density, forces), one full
//! kick–drift–kick step at N = 5e4 in 3D, and each pass of an evaluation on its own
//! (`pass-3d`: tree build, group query, density, force, on the 3D cloud at N = 2e4).
//!
//! The `pass-3d` group times the solver's public pieces as its loops call them
//! (`Search::build`, one `Search::gather` / `Search::pairs` per octree leaf of
//! `GROUP_SIZE`, the exact `smoothing::within` test and `smoothing::density_sum`, the scheme's
//! `begin_force` / `force_pair` / `end_force` over the pair candidates); the candidate lists the
//! density and force benches walk are built once outside the timing. It mirrors the loops of
//! src/solver/loops.rs (private) rather than calling them: a change there is timed here only
//! where it changes these pieces.
//!
//! cargo bench --bench passes [-- FILTER]

// criterion_group! generates undocumented functions
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

use std::ops::Range;

use criterion::BenchmarkGroup;
use criterion::measurement::WallTime;
use rayon::prelude::*;

use blastwave::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2, WendlandC4};
use blastwave::neighbours::groups::leaf_groups;
use blastwave::neighbours::search::Search;
use blastwave::neighbours::{self, NeighbourList, NeighbourMethod, Point};
use blastwave::particles::{Particle, morton_bits, morton_sort, permute};
use blastwave::physics::scheme::{Scheme, SchemeVisitor, Smoothing};
use blastwave::physics::{Integrator, schemes};
use blastwave::scene::presets::preset;
use blastwave::smoothing;
use blastwave::solver::{GROUP_SIZE, RunOptions, Sim, Simulation};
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

/// The bounding sphere (centre, half-diagonal) of a group and the largest `reach` of its members.
fn sphere<V: Point>(pos: &[V], g: &Range<usize>, reach: &[f64]) -> (V, f64, f64) {
    let d = V::DIM;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut r_max = 0.0f64;
    for i in g.clone() {
        for k in 0..d {
            lo[k] = lo[k].min(pos[i].get(k));
            hi[k] = hi[k].max(pos[i].get(k));
        }
        r_max = r_max.max(reach[i]);
    }
    let mut c = [0.0; 3];
    let mut half2 = 0.0;
    for k in 0..d {
        c[k] = 0.5 * (lo[k] + hi[k]);
        half2 += (0.5 * (hi[k] - lo[k])).powi(2);
    }
    (V::from_slice(&c), half2.sqrt() * (1.0 + 1e-12), r_max)
}

/// Gather candidates of every group (the density pass's query), one list a group.
fn group_gather<V: Point>(search: &Search<V>, pos: &[V], groups: &[Range<usize>], reach: &[f64]) -> Vec<Vec<u32>> {
    groups
        .par_iter()
        .map_init(
            || search.scratch(),
            |scratch, g| {
                let (c, half, r_max) = sphere(pos, g, reach);
                let mut out = Vec::new();
                search.gather(scratch, &c, half + r_max, &mut out);
                out
            },
        )
        .collect()
}

/// Pair candidates of every group (the force pass's query), one list a group.
fn group_pairs<V: Point>(search: &Search<V>, pos: &[V], groups: &[Range<usize>], support: &[f64]) -> Vec<Vec<u32>> {
    groups
        .par_iter()
        .map_init(
            || search.scratch(),
            |scratch, g| {
                let (c, half, s_max) = sphere(pos, g, support);
                let mut out = Vec::new();
                search.pairs(scratch, &c, half, s_max, &mut out);
                out
            },
        )
        .collect()
}

/// The particles of a settled cloud, Morton-sorted, and their octree-leaf groups.
struct Setup<V: Point> {
    particles: Vec<Particle<V>>,
    groups: Vec<Range<usize>>,
}

/// Runs the pass benches with the scene's own scheme and kernel (as the solver does).
struct PassBenches<'a, 'g, V: Point> {
    group: &'a mut BenchmarkGroup<'g, WallTime>,
    setup: &'a Setup<V>,
}

impl<V: Point> SchemeVisitor<V> for PassBenches<'_, '_, V> {
    type Out = ();
    fn visit<S: Scheme<V>>(self, scheme: S) {
        let Setup { particles, groups } = self.setup;
        let n = particles.len();
        let label = format!("{n}");
        let pos: Vec<V> = particles.iter().map(|p| p.pos).collect();
        let mass: Vec<f64> = particles.iter().map(|p| p.mass).collect();
        let support: Vec<f64> = particles.iter().map(|p| S::Kernel::SUPPORT * p.h).collect();
        let support2: Vec<f64> = support.iter().map(|s| s * s).collect();
        // the density pass searches a little wider under Newton–Raphson h
        let margin = match scheme.smoothing() {
            Smoothing::NewtonRaphson { .. } => smoothing::MARGIN,
            _ => 1.0,
        };
        let reach: Vec<f64> = support.iter().map(|s| s * margin).collect();
        for method in [NeighbourMethod::Kdtree, NeighbourMethod::Cells] {
            let m = method.as_str();
            self.group.bench_function(BenchmarkId::new(format!("tree-build-{m}"), &label), |b| {
                b.iter(|| Search::build(method, &pos, &reach))
            });
            let search = Search::build(method, &pos, &reach);
            self.group.bench_function(BenchmarkId::new(format!("group-query-{m}"), &label), |b| {
                b.iter(|| group_gather(&search, &pos, groups, &reach))
            });
            self.group.bench_function(BenchmarkId::new(format!("group-pairs-{m}"), &label), |b| {
                b.iter(|| group_pairs(&search, &pos, groups, &support))
            });
        }
        let search = Search::build(NeighbourMethod::Kdtree, &pos, &reach);
        let gathered = group_gather(&search, &pos, groups, &reach);
        let pairs = group_pairs(&search, &pos, groups, &support);
        // density: the exact gather test and the kernel sums of every particle
        self.group.bench_function(BenchmarkId::new("density", &label), |b| {
            b.iter(|| {
                groups
                    .par_iter()
                    .zip(gathered.par_iter())
                    .map_init(Vec::new, |near, (g, cand)| {
                        let mut rho = 0.0;
                        for i in g.clone() {
                            smoothing::within(i, reach[i], &pos, cand, near);
                            rho += smoothing::density_sum::<V, S::Kernel>(i, particles[i].h, &pos, &mass, near).rho;
                        }
                        rho
                    })
                    .sum::<f64>()
            })
        });
        // force: every pair within either support through the scheme's pair function
        let extra: Vec<S::Extra> = particles.iter().map(|p| scheme.init_extra(p)).collect();
        let nbr: Vec<S::ForceNbr> = particles.iter().zip(&extra).map(|(p, x)| scheme.force_nbr(p, x)).collect();
        let mut out = particles.clone();
        let mut out_extra = extra.clone();
        self.group.bench_function(BenchmarkId::new("force", &label), |b| {
            b.iter(|| {
                out.par_iter_mut().zip(out_extra.par_iter_mut()).enumerate().for_each(|(i, (p, x))| {
                    // the group of i: groups are contiguous and sorted
                    let k = groups.partition_point(|g| g.end <= i);
                    let me = &nbr[i];
                    let mut s = scheme.begin_force(me);
                    for &j in &pairs[k] {
                        let j = j as usize;
                        if j == i {
                            continue;
                        }
                        let dx = pos[i] - pos[j];
                        let r2 = dx.norm2();
                        if !(r2 < support2[i] || r2 < support2[j]) || r2 == 0.0 {
                            continue;
                        }
                        scheme.force_pair(&mut s, me, &nbr[j], dx, r2);
                    }
                    scheme.end_force(p, x, &s);
                });
                std::hint::black_box(&out);
            })
        });
    }
}

/// Each pass of an evaluation on its own, at N = 2e4 on the 3D cloud.
fn each_pass(c: &mut Criterion) {
    let mut group = c.benchmark_group("pass-3d");
    group.sample_size(10);
    let scene = preset("cloud-3d").expect("preset").with_particles(20_000).expect("rescale");
    let sim = Simulation::<DVec3>::new(&scene, &RunOptions::default()).expect("build");
    let mut particles = sim.particles.clone();
    let (perm, keys) = morton_sort(particles.iter().map(|p| p.pos));
    permute(&mut particles, &perm);
    let groups = leaf_groups(&keys, 3, morton_bits(3), GROUP_SIZE);
    let setup = Setup { particles, groups };
    let ph = &scene.physics;
    let visitor = PassBenches { group: &mut group, setup: &setup };
    match ph.kernel {
        KernelKind::M4 => schemes::visit::<DVec3, CubicSpline, _>(&ph.scheme, ph.eos, ph.hfact(), visitor),
        KernelKind::WendlandC2 => schemes::visit::<DVec3, WendlandC2, _>(&ph.scheme, ph.eos, ph.hfact(), visitor),
        KernelKind::WendlandC4 => schemes::visit::<DVec3, WendlandC4, _>(&ph.scheme, ph.eos, ph.hfact(), visitor),
    }
    group.finish();
}

criterion_group!(benches, passes::<DVec2>, passes::<DVec3>, full_step, each_pass);
criterion_main!(benches);
