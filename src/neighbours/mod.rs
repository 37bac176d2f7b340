//! Neighbour search: which particles lie inside a particle's kernel support.
//!
//! The solver's loops use [`search::Search`]: one query per group of Morton-adjacent particles
//! ([`groups`]) returns a superset that the loops test exactly, with the scatter side found
//! through support classes. Three interchangeable indexes serve it: a tree over index ranges of
//! the Morton-ordered particles ([`leaf_tree`], the `kdtree` method and the default), a cell list
//! a class (the original study's "compartmentalised" search), and none (brute force, the
//! reference). Every candidate list is sorted by index and every test is exact, so the physics is
//! bitwise identical whichever is used.
//!
//! Per-particle lists in compressed sparse rows ([`gather`], [`NeighbourList`]; by the kiddo
//! kd-tree for the `kdtree` method, an index independent of the group search's) remain as the
//! reference the tests compare with: the gather
//! list of particle i holds every j with |r_i - r_j| < radius_i (i itself included);
//! [`NeighbourList::symmetrised`] adds the scatter side (every j whose radius_j reaches i).

pub mod brute;
pub mod cells;
pub mod columns;
pub mod groups;
pub mod kdtree;
pub mod leaf_tree;
pub mod runs;
pub mod search;
pub mod varint;

use rayon::prelude::*;

use crate::space::Vector;

use kdtree::KdPoint;

/// A position the searches can index: a [`Vector`] of 1, 2 or 3 dimensions that the kd-tree
/// knows (the solver is generic over it).
pub trait Point: Vector + KdPoint {}

impl<V: Vector + KdPoint> Point for V {}

/// Which neighbour search to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum NeighbourMethod {
    /// A tree: the groups' search by [`leaf_tree`] (rebuilt every step, or reused within its
    /// drift bound under individual stepping), the per-particle lists by the kiddo kd-tree.
    #[default]
    Kdtree,
    /// Uniform cell list ("compartmentalised", as in the original study).
    Cells,
    /// All pairs: O(N^2), the reference.
    Brute,
}

impl NeighbourMethod {
    /// Name as on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            NeighbourMethod::Kdtree => "kdtree",
            NeighbourMethod::Cells => "cells",
            NeighbourMethod::Brute => "brute",
        }
    }
}

/// Neighbour lists in compressed sparse row form, each row sorted by index.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NeighbourList {
    /// Row i is `indices[offsets[i]..offsets[i + 1]]`.
    pub offsets: Vec<usize>,
    /// Neighbour indices.
    pub indices: Vec<u32>,
}

impl NeighbourList {
    /// The neighbours of particle i.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }
    /// Number of rows (particles).
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Total number of entries.
    pub fn total(&self) -> usize {
        self.indices.len()
    }

    /// Builds the lists from per-chunk results (rows in order).
    fn from_chunks(chunks: Vec<(Vec<usize>, Vec<u32>)>) -> Self {
        let total: usize = chunks.iter().map(|c| c.1.len()).sum();
        let rows: usize = chunks.iter().map(|c| c.0.len()).sum();
        let mut offsets = Vec::with_capacity(rows + 1);
        let mut indices = Vec::with_capacity(total);
        offsets.push(0);
        for (lens, idx) in chunks {
            for l in lens {
                let last = offsets.last().copied().unwrap_or(0);
                offsets.push(last + l);
            }
            indices.extend_from_slice(&idx);
        }
        NeighbourList { offsets, indices }
    }

    /// The union of these (gather) lists with their transpose (the scatter side): row i holds
    /// every j with i in row j or j in row i. Rows stay sorted.
    pub fn symmetrised(&self) -> NeighbourList {
        let n = self.len();
        let (start, from) = transpose(n, || (0..n).map(|i| (i as u32, self.of(i).iter().copied())), |_| true);
        let chunks: Vec<(Vec<usize>, Vec<u32>)> = (0..n)
            .collect::<Vec<_>>()
            .par_chunks(CHUNK)
            .map(|rows| {
                let mut lens = Vec::with_capacity(rows.len());
                let mut out = Vec::new();
                for &i in rows {
                    let a = self.of(i);
                    let b = &from[start[i] as usize..start[i + 1] as usize];
                    let before = out.len();
                    merge_sorted_unique(a, b, &mut out);
                    lens.push(out.len() - before);
                }
                (lens, out)
            })
            .collect();
        NeighbourList::from_chunks(chunks)
    }
}

/// The transpose of `rows()` (each a source id and the ascending indices it lists) restricted
/// to the indices `keep` accepts: for each index x < n, the sources listing it, in the order
/// of `rows()`, as `from[start[x]..start[x + 1]]`.
pub(crate) fn transpose<R: Iterator<Item = (u32, I)>, I: IntoIterator<Item = u32>>(
    n: usize,
    rows: impl Fn() -> R,
    keep: impl Fn(usize) -> bool,
) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    for (_, row) in rows() {
        for x in row {
            if keep(x as usize) {
                start[x as usize + 1] += 1;
            }
        }
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut from = vec![0u32; start[n] as usize];
    for (source, row) in rows() {
        for x in row {
            if keep(x as usize) {
                let f = &mut fill[x as usize];
                from[*f as usize] = source;
                *f += 1;
            }
        }
    }
    (start, from)
}

/// Rows handled per parallel task.
const CHUNK: usize = 256;

fn merge_sorted_unique(a: &[u32], b: &[u32], out: &mut Vec<u32>) {
    let (mut x, mut y) = (0, 0);
    while x < a.len() && y < b.len() {
        let (u, v) = (a[x], b[y]);
        if u < v {
            out.push(u);
            x += 1;
        } else if v < u {
            out.push(v);
            y += 1;
        } else {
            out.push(u);
            x += 1;
            y += 1;
        }
    }
    out.extend_from_slice(&a[x..]);
    out.extend_from_slice(&b[y..]);
}

/// Runs `row(i, out)` for every particle in parallel and assembles sorted rows in order.
pub(crate) fn build_rows(n: usize, row: impl Fn(usize, &mut Vec<u32>) + Sync) -> NeighbourList {
    build_rows_with(n, || (), |_, i, out| row(i, out))
}

/// [`build_rows`] with per-task state made by `init` (e.g. a query stack).
pub(crate) fn build_rows_with<S>(
    n: usize,
    init: impl Fn() -> S + Sync,
    row: impl Fn(&mut S, usize, &mut Vec<u32>) + Sync,
) -> NeighbourList {
    let chunks: Vec<(Vec<usize>, Vec<u32>)> = (0..n)
        .collect::<Vec<_>>()
        .par_chunks(CHUNK)
        .map(|rows| {
            let mut state = init();
            let mut lens = Vec::with_capacity(rows.len());
            let mut out = Vec::new();
            for &i in rows {
                let before = out.len();
                row(&mut state, i, &mut out);
                out[before..].sort_unstable();
                lens.push(out.len() - before);
            }
            (lens, out)
        })
        .collect();
    NeighbourList::from_chunks(chunks)
}

/// Gather lists: for each i, every j (i included) with |r_i - r_j| < radius_i.
pub fn gather<V: Point>(method: NeighbourMethod, pos: &[V], radius: &[f64]) -> NeighbourList {
    match method {
        NeighbourMethod::Kdtree => gather_kdtree(pos, radius),
        NeighbourMethod::Cells => cells::gather(pos, radius),
        NeighbourMethod::Brute => brute::gather(pos, radius),
    }
}

/// Gather rows for a few particles only (`subset`, with their own radii), by kd-tree: used to
/// retry the smoothing-length solve of the particles whose first search was too small.
pub fn gather_subset<V: Point>(pos: &[V], subset: &[(usize, f64)]) -> Vec<Vec<u32>> {
    let Some(tree) = V::build_tree(pos) else {
        return vec![Vec::new(); subset.len()];
    };
    use rayon::prelude::*;
    subset
        .par_iter()
        .map_init(
            || V::new_scratch(&tree),
            |scratch, &(i, radius)| {
                let p = pos[i];
                let r2 = radius * radius;
                let mut out = Vec::new();
                V::visit_within(&tree, scratch, &p, r2 * (1.0 + 1e-9), |j| {
                    if (pos[j] - p).norm2() < r2 {
                        out.push(j as u32);
                    }
                });
                out.sort_unstable();
                out
            },
        )
        .collect()
}

fn gather_kdtree<V: Point>(pos: &[V], radius: &[f64]) -> NeighbourList {
    let Some(tree) = V::build_tree(pos) else {
        return NeighbourList { offsets: vec![0], indices: Vec::new() };
    };
    build_rows_with(
        pos.len(),
        || V::new_scratch(&tree),
        |scratch, i, out| {
            let p = pos[i];
            let r2 = radius[i] * radius[i];
            // The tree's own distance may round differently from ours: query a hair wider and
            // apply the exact test that every search shares.
            V::visit_within(&tree, scratch, &p, r2 * (1.0 + 1e-9), |j| {
                if (pos[j] - p).norm2() < r2 {
                    out.push(j as u32);
                }
            });
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Domain;
    use crate::space::{DVec2, DVec3, V1};
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn random_set<V: Point>(n: usize, seed: u64, clustered: bool, multiscale: bool) -> (Vec<V>, Vec<f64>) {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut pos = Vec::with_capacity(n);
        let mut rad = Vec::with_capacity(n);
        for i in 0..n {
            let mut c = [0.0; 3];
            let scale = if clustered && i % 3 == 0 { 0.01 } else { 1.0 };
            for x in c.iter_mut() {
                *x = rng.random_range(-1.0..1.0) * scale;
            }
            pos.push(V::from_slice(&c));
            let r = if multiscale {
                // h spanning a factor 100, small in the clustered core
                0.005 * 100f64.powf(rng.random::<f64>())
            } else {
                0.15
            };
            rad.push(r);
        }
        (pos, rad)
    }

    fn agree<V: Point>() {
        for (seed, clustered, multi) in [(1, false, false), (2, true, false), (3, true, true), (4, false, true)] {
            let (pos, rad) = random_set::<V>(700, seed, clustered, multi);
            let b = gather(NeighbourMethod::Brute, &pos, &rad);
            let k = gather(NeighbourMethod::Kdtree, &pos, &rad);
            let c = gather(NeighbourMethod::Cells, &pos, &rad);
            assert!(b.total() > pos.len(), "test set has neighbours");
            assert_eq!(b, k, "kdtree vs brute, dim {}, seed {seed}", V::DIM);
            assert_eq!(b, c, "cells vs brute, dim {}, seed {seed}", V::DIM);
            let s = b.symmetrised();
            for i in 0..pos.len() {
                let want: Vec<u32> = (0..pos.len())
                    .filter(|&j| {
                        let d2 = (pos[i] - pos[j]).norm2();
                        d2 < rad[i] * rad[i] || d2 < rad[j] * rad[j]
                    })
                    .map(|j| j as u32)
                    .collect();
                assert_eq!(s.of(i), &want[..], "symmetrised row {i}");
            }
        }
    }

    #[test]
    fn searches_agree_1d() {
        agree::<V1>();
    }
    #[test]
    fn searches_agree_2d() {
        agree::<DVec2>();
    }
    #[test]
    fn searches_agree_3d() {
        agree::<DVec3>();
    }

    /// The rows of [`gather`] in `domain`, by one-particle queries of a [`search::Search`] (with
    /// its copies across the faces): in a periodic box, j is i's neighbour when their
    /// minimum-image separation is below radius_i. Tested against brute force for every method.
    fn gather_in<V: Point>(method: NeighbourMethod, domain: &Domain<V>, pos: &[V], radius: &[f64]) -> NeighbourList {
        let search = search::Search::build(method, pos, radius).with_domain(*domain);
        build_rows_with(
            pos.len(),
            || (search.scratch(), Vec::new()),
            |(scratch, cand), i, out| {
                search.gather(scratch, &pos[i], radius[i], cand);
                let r2 = radius[i] * radius[i];
                out.extend(cand.iter().copied().filter(|&j| domain.delta(pos[j as usize], pos[i]).norm2() < r2));
            },
        )
    }

    /// [`gather_subset`] in `domain` (see [`gather_in`]).
    fn gather_subset_in<V: Point>(domain: &Domain<V>, pos: &[V], subset: &[(usize, f64)]) -> Vec<Vec<u32>> {
        let support = vec![0.0; pos.len()];
        let search = search::Search::build(NeighbourMethod::Kdtree, pos, &support).with_domain(*domain);
        subset
            .par_iter()
            .map_init(
                || (search.scratch(), Vec::new()),
                |(scratch, cand), &(i, radius)| {
                    search.gather(scratch, &pos[i], radius, cand);
                    let r2 = radius * radius;
                    cand.iter().copied().filter(|&j| domain.delta(pos[j as usize], pos[i]).norm2() < r2).collect()
                },
            )
            .collect()
    }

    fn agree_periodic<V: Point>() {
        use crate::domain::PeriodicBox;
        let domain = Domain::Periodic(PeriodicBox::new(V::from_slice(&[-1.0; 3]), V::from_slice(&[1.0; 3])));
        let (pos, rad) = random_set::<V>(500, 9, false, true);
        let want = build_rows(pos.len(), |i, out| {
            for j in 0..pos.len() {
                if domain.delta(pos[j], pos[i]).norm2() < rad[i] * rad[i] {
                    out.push(j as u32);
                }
            }
        });
        let free = gather(NeighbourMethod::Brute, &pos, &rad);
        assert!(want.total() > free.total(), "pairs across the faces");
        for m in [NeighbourMethod::Kdtree, NeighbourMethod::Cells, NeighbourMethod::Brute] {
            assert_eq!(gather_in(m, &domain, &pos, &rad), want, "{m:?}, dim {}", V::DIM);
        }
        let subset: Vec<(usize, f64)> = (0..pos.len()).step_by(13).map(|i| (i, 2.0 * rad[i])).collect();
        for (&(i, r), row) in subset.iter().zip(gather_subset_in(&domain, &pos, &subset)) {
            let w: Vec<u32> =
                (0..pos.len() as u32).filter(|&j| domain.delta(pos[j as usize], pos[i]).norm2() < r * r).collect();
            assert_eq!(row, w, "subset row {i}");
        }
    }

    #[test]
    fn periodic_searches_agree() {
        agree_periodic::<V1>();
        agree_periodic::<DVec2>();
        agree_periodic::<DVec3>();
    }

    #[test]
    fn single_particle_and_coincident_points() {
        let pos = vec![DVec2::new(0.0, 0.0)];
        let l = gather(NeighbourMethod::Kdtree, &pos, &[1.0]);
        assert_eq!(l.of(0), &[0]);
        let pos = vec![DVec3::ZERO; 5];
        for m in [NeighbourMethod::Kdtree, NeighbourMethod::Cells, NeighbourMethod::Brute] {
            let l = gather(m, &pos, &[0.1; 5]);
            assert_eq!(l.total(), 25, "{m:?}");
        }
    }
}
