//! The candidate search that serves groups of particles: every particle `j` that can be a
//! neighbour of some member of a group, a superset that the loops then test exactly.
//!
//! Particles are split into support classes (support radius within a factor 2^(1/2) of each other,
//! the largest supports in the last class). The `kdtree` method indexes them all in one
//! [`LeafTree`] (a bounding-box tree over index ranges whose nodes know the largest class they
//! hold); `cells` gives each class a cell list, and `brute` none. A group asks
//! - for the gather side: every j within `radius` of a point (its members' bounding sphere plus
//!   their largest support, with a margin for the smoothing-length solve);
//! - for the force side (pairs within either support): every j of class k within the sphere plus
//!   max(the group's largest support, class k's largest support). This finds the scatter side
//!   (j whose own support reaches the group) without a global h_max query and without storing
//!   neighbour lists, because each class knows its own largest support. A class (or a tree
//!   node) whose members' bounding box the query's sphere misses is skipped.
//!
//! The index is built on the positions of one moment and can serve later, drifted ones: every
//! query widens by [`Search::drift`], a bound on how far any particle has moved since the build,
//! so a stale index still returns a superset (the exact test uses the current positions).
//! Candidates come back sorted by index, so sums over them do not depend on the method.
//!
//! In a periodic box ([`Search::with_domain`]) each query also asks the copies of its sphere
//! that reach across the faces ([`Domain::images`]), and the candidates are deduplicated; the
//! exact tests then use the minimum image. The drift bound is then a bound on the minimum-image
//! distance moved, so a particle that wrapped across a face since the build is still found.

use rayon::prelude::*;

use super::leaf_tree::LeafTree;
use super::{NeighbourMethod, Point};
use crate::domain::Domain;
use crate::space::Bounds;

/// Support classes to a factor of 2: a particle's class is
/// floor(CLASSES_PER_OCTAVE log2(s / s_min)), capped at [`MAX_CLASSES`] - 1. A group's pair
/// query reaches its largest support or each class's, whichever is larger: finer classes keep a
/// class's largest support nearer its members' own, and the candidates fewer (a factor 2 had
/// 622 candidates a group on sedov-3d 32^3, 2^(1/2) has 402).
pub const CLASSES_PER_OCTAVE: f64 = 2.0;
/// The most support classes (a factor 2^(MAX_CLASSES / CLASSES_PER_OCTAVE) = 256 between the
/// smallest support and the start of the last class).
pub const MAX_CLASSES: usize = 16;

/// A cell list over one class: cells of about the class's support, members counting-sorted.
#[derive(Clone, Debug)]
struct Grid {
    lo: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    /// Cell c holds `order[start[c]..start[c + 1]]` (indices into the class's members).
    start: Vec<u32>,
    order: Vec<u32>,
}

/// At most this many cells per member, so that a sparse class cannot make a huge grid.
const MAX_CELLS_PER_MEMBER: usize = 4;

impl Grid {
    fn new<V: Point>(pos: &[V], cell: f64) -> Grid {
        let d = V::DIM;
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for k in 0..d {
            lo[k] = pos.iter().map(|p| p.get(k)).fold(f64::INFINITY, f64::min);
            hi[k] = pos.iter().map(|p| p.get(k)).fold(f64::NEG_INFINITY, f64::max);
        }
        let mut cell = cell.max(f64::MIN_POSITIVE);
        let count = |cell: f64| -> f64 { (0..d).map(|k| ((hi[k] - lo[k]) / cell).floor() + 1.0).product() };
        while count(cell) > (MAX_CELLS_PER_MEMBER * pos.len()).max(1) as f64 {
            cell *= 1.5;
        }
        let mut dims = [1usize; 3];
        for k in 0..d {
            dims[k] = ((hi[k] - lo[k]) / cell).floor() as usize + 1;
        }
        let mut g = Grid { lo, cell, dims, start: Vec::new(), order: Vec::new() };
        let ncells = dims[0] * dims[1] * dims[2];
        let flat: Vec<usize> = pos.iter().map(|p| g.flat(g.coords(p))).collect();
        let mut start = vec![0u32; ncells + 1];
        for &f in &flat {
            start[f + 1] += 1;
        }
        for c in 0..ncells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; pos.len()];
        for (m, &f) in flat.iter().enumerate() {
            order[fill[f] as usize] = m as u32;
            fill[f] += 1;
        }
        g.start = start;
        g.order = order;
        g
    }

    fn coord(&self, x: f64, k: usize) -> usize {
        (((x - self.lo[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1)
    }

    fn coords<V: Point>(&self, p: &V) -> [usize; 3] {
        let mut c = [0usize; 3];
        for (k, ck) in c.iter_mut().enumerate().take(V::DIM) {
            *ck = self.coord(p.get(k), k);
        }
        c
    }

    fn flat(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Calls `visit` with every member in a cell that overlaps the box center ± r.
    fn visit<V: Point>(&self, center: &V, r: f64, mut visit: impl FnMut(usize)) {
        let mut a = [0usize; 3];
        let mut b = [0usize; 3];
        for k in 0..V::DIM {
            a[k] = self.coord(center.get(k) - r, k);
            b[k] = self.coord(center.get(k) + r, k);
        }
        for cz in a[2]..=b[2] {
            for cy in a[1]..=b[1] {
                for cx in a[0]..=b[0] {
                    let f = self.flat([cx, cy, cz]);
                    for &m in &self.order[self.start[f] as usize..self.start[f + 1] as usize] {
                        visit(m as usize);
                    }
                }
            }
        }
    }
}

/// How the particles are indexed.
enum Index<V: Point> {
    /// One tree over every class (the `kdtree` method).
    Tree(LeafTree<V>),
    /// An index a class (the `cells` and `brute` methods).
    Classes(Vec<Class<V>>),
}

/// One support class of the `cells` and `brute` methods.
struct Class<V: Point> {
    /// Global indices of the members, ascending.
    members: Vec<u32>,
    /// The members' positions at the build.
    pos: Vec<V>,
    /// Their bounding box: a query whose sphere misses it has no candidate in the class (most
    /// classes of a blast lie in one part of it), and skips the index.
    bounds: Bounds<V>,
    /// The cell list, or None for brute force (every member a candidate).
    grid: Option<Grid>,
}

/// Per-thread query state (the tree's stack and the sort's buffer).
pub struct Scratch {
    stack: Vec<u32>,
    sort: Vec<u32>,
}

/// Sorts indices ascending (duplicates kept: a periodic box's queries can find one twice): an
/// LSD radix sort on 8-bit digits of `x - min` (as many passes as the spread of the values
/// needs: two for 65,536 particles, three for 16 million),
/// with `tmp` as its buffer; short lists go to the comparison sort. The candidate lists of a
/// group (hundreds of indices) sort several times faster so than by `sort_unstable`, which
/// took 13% of a sedov-3d run (measured in the commit that added this).
pub fn sort_indices(v: &mut Vec<u32>, tmp: &mut Vec<u32>) {
    const SHORT: usize = 48;
    if v.len() <= SHORT {
        v.sort_unstable();
        return;
    }
    let (lo, hi) = v.iter().fold((u32::MAX, 0u32), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    let passes = (u32::BITS - (hi - lo).leading_zeros()).div_ceil(8);
    tmp.clear();
    tmp.resize(v.len(), 0);
    for pass in 0..passes {
        let shift = 8 * pass;
        let digit = |x: u32| (((x - lo) >> shift) & 0xff) as usize;
        let mut at = [0u32; 257];
        for &x in v.iter() {
            at[digit(x) + 1] += 1;
        }
        for k in 0..256 {
            at[k + 1] += at[k];
        }
        for &x in v.iter() {
            let d = digit(x);
            tmp[at[d] as usize] = x;
            at[d] += 1;
        }
        std::mem::swap(v, tmp);
    }
}

/// The candidate search (see the module documentation).
pub struct Search<V: Point> {
    index: Index<V>,
    class_of: Vec<u8>,
    /// Each class's largest current support (length).
    smax: Vec<f64>,
    drift: f64,
    domain: Domain<V>,
}

impl<V: Point> Search<V> {
    /// Indexes `pos` with `method`, the particles split into classes by their support radius
    /// `support` (the same length as `pos`).
    pub fn build(method: NeighbourMethod, pos: &[V], support: &[f64]) -> Self {
        let smin = support.iter().copied().filter(|s| *s > 0.0).fold(f64::INFINITY, f64::min);
        let class_of: Vec<u8> = if method == NeighbourMethod::Brute || !smin.is_finite() {
            vec![0; pos.len()]
        } else {
            support
                .iter()
                .map(|&s| {
                    let k = (CLASSES_PER_OCTAVE * (s / smin).log2()).floor();
                    if k.is_finite() && k > 0.0 { (k as usize).min(MAX_CLASSES - 1) as u8 } else { 0 }
                })
                .collect()
        };
        let count = class_of.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
        let smax = class_maxima(&class_of, support, count);
        let index = match method {
            NeighbourMethod::Kdtree => Index::Tree(LeafTree::build(pos, &class_of)),
            NeighbourMethod::Cells | NeighbourMethod::Brute => {
                let mut members: Vec<Vec<u32>> = vec![Vec::new(); count];
                for (i, &c) in class_of.iter().enumerate() {
                    members[c as usize].push(i as u32);
                }
                let classes = members
                    .into_iter()
                    .zip(&smax)
                    .map(|(members, &smax)| {
                        let cpos: Vec<V> = members.iter().map(|&j| pos[j as usize]).collect();
                        let grid = (method == NeighbourMethod::Cells).then(|| Grid::new(&cpos, smax));
                        let bounds = Bounds::of(&cpos);
                        Class { members, pos: cpos, bounds, grid }
                    })
                    .collect();
                Index::Classes(classes)
            }
        };
        // the tree holds its build positions rounded (to f32): its bound starts at the rounding
        let drift = match &index {
            Index::Tree(tree) => tree.rounding(),
            Index::Classes(_) => 0.0,
        };
        Search { index, class_of, smax, drift, domain: Domain::Free }
    }

    /// The same index serving queries in `domain` (built positions inside it): in a periodic
    /// box every query also asks the copies of its sphere across the faces.
    pub fn with_domain(mut self, domain: Domain<V>) -> Self {
        self.domain = domain;
        self
    }

    /// Sets the drift bound to how far any particle has moved since the build (length: the
    /// largest distance between `pos`, every particle's current position by index, and its
    /// build position; the minimum-image distance in a periodic box), and returns it. The tree
    /// keeps its build positions by particle (rounded to f32, so that its bound also covers
    /// the rounding and the candidates it filters on them stay a superset), the classes of the
    /// other methods by class: each compares its own copy, so no index needs a second one.
    pub fn update_drift(&mut self, pos: &[V]) -> f64 {
        debug_assert_eq!(pos.len(), self.len(), "one position a particle indexed");
        let domain = &self.domain;
        let moved = |now: &V, then: &V| domain.delta(*now, *then).norm2();
        // a maximum, the same whatever the order it is taken in
        let d2 = match &self.index {
            Index::Tree(tree) => {
                pos.par_iter().enumerate().map(|(j, a)| moved(a, &tree.position(j))).reduce(|| 0.0, f64::max)
            }
            Index::Classes(classes) => classes
                .iter()
                .map(|c| {
                    c.members
                        .par_iter()
                        .zip(c.pos.par_iter())
                        .map(|(&j, b)| moved(&pos[j as usize], b))
                        .reduce(|| 0.0, f64::max)
                })
                .fold(0.0, f64::max),
        };
        self.drift = d2.sqrt();
        self.drift
    }

    /// Number of particles indexed.
    pub fn len(&self) -> usize {
        self.class_of.len()
    }
    /// Whether none is.
    pub fn is_empty(&self) -> bool {
        self.class_of.is_empty()
    }
    /// Number of support classes.
    pub fn classes(&self) -> usize {
        self.smax.len()
    }
    /// The bound on how far any particle has moved since the build (length).
    pub fn drift(&self) -> f64 {
        self.drift
    }
    /// Adds `d` (length) to the drift bound.
    pub fn add_drift(&mut self, d: f64) {
        self.drift += d;
    }

    /// Updates each class's largest support from the current supports (membership is that of
    /// the build).
    pub fn refresh_supports(&mut self, support: &[f64]) {
        self.smax = class_maxima(&self.class_of, support, self.smax.len());
    }

    /// The largest support of any class (length): the widest reach of a pair query beyond a
    /// group's own supports.
    pub fn largest_support(&self) -> f64 {
        self.smax.iter().copied().fold(0.0, f64::max)
    }

    /// Fresh query state for one thread.
    pub fn scratch(&self) -> Scratch {
        Scratch { stack: Vec::new(), sort: Vec::new() }
    }

    /// Every particle j whose build position is within `reach(class of j)` (+ the drift bound)
    /// of `center`, sorted by index, into `out` (cleared).
    fn query(&self, scratch: &mut Scratch, center: &V, reach: impl Fn(usize) -> f64, out: &mut Vec<u32>) {
        out.clear();
        let n = self.smax.len();
        match &self.index {
            Index::Tree(tree) => {
                let mut r2 = [0.0f64; MAX_CLASSES];
                let mut r_max = 0.0f64;
                for (k, r2k) in r2.iter_mut().enumerate().take(n) {
                    let r = reach(k) + self.drift;
                    // the same hair wider as the cell list asks (rounding of the distances)
                    *r2k = r * r * (1.0 + 1e-9);
                    r_max = r_max.max(r);
                }
                let Scratch { stack, sort } = scratch;
                if !self.domain.is_periodic() {
                    // the leaves come in index order: already sorted
                    tree.within(center, &r2[..n], stack, out);
                    return;
                }
                let mut copies = 0;
                self.domain.images(*center, r_max * (1.0 + 1e-9), |c| {
                    tree.within(&c, &r2[..n], stack, out);
                    copies += 1;
                });
                // one copy (a sphere inside the box, most of them): in index order already, as
                // in free space (the sort was 3.1% of sedov-3d's instructions at 32^3, callgrind)
                if copies > 1 {
                    sort_indices(out, sort);
                }
            }
            Index::Classes(classes) => {
                for (k, c) in classes.iter().enumerate() {
                    self.class_within(c, center, reach(k), out);
                }
                sort_indices(out, &mut scratch.sort);
            }
        }
        if self.domain.is_periodic() {
            // a periodic box's copies of the query sphere can find one particle twice
            out.dedup();
        }
    }

    /// Every member of class `c` whose build position is within `r` (+ the drift bound) of
    /// `center`, appended to `out` (unsorted).
    fn class_within(&self, c: &Class<V>, center: &V, r: f64, out: &mut Vec<u32>) {
        let r = r + self.drift;
        if !self.domain.is_periodic() {
            return class_near(c, center, r, out);
        }
        if c.grid.is_none() {
            return out.extend_from_slice(&c.members);
        }
        self.domain.images(*center, r * (1.0 + 1e-9), |x| class_near(c, &x, r, out));
    }

    /// Gather candidates: every particle within `r` of `center` (a superset: everything whose
    /// build position is within `r` + the drift bound), sorted by index, into `out` (cleared).
    pub fn gather(&self, scratch: &mut Scratch, center: &V, r: f64, out: &mut Vec<u32>) {
        self.query(scratch, center, |_| r, out);
    }

    /// Pair candidates of a group of bounding-sphere radius `half` about `center` whose largest
    /// support is `s_group`: every particle j of class k within `half + max(s_group, smax_k)`,
    /// which includes every pair within either support; sorted, into `out` (cleared).
    pub fn pairs(&self, scratch: &mut Scratch, center: &V, half: f64, s_group: f64, out: &mut Vec<u32>) {
        self.query(scratch, center, |k| half + s_group.max(self.smax[k]), out);
    }

    /// The largest support of each class (length), as the build or the last
    /// [`Search::refresh_supports`] set them.
    pub fn class_supports(&self) -> Vec<f64> {
        self.smax.clone()
    }

    /// [`Search::pairs`] with each class's largest support given, `smax[k]` (one a class, each
    /// at least the class's own) in place of the class's: a superset of the pair candidates
    /// that a later pass can use again while its supports stay within `smax` and `s_group`.
    pub fn pairs_within_supports(
        &self,
        scratch: &mut Scratch,
        center: &V,
        half: f64,
        s_group: f64,
        smax: &[f64],
        out: &mut Vec<u32>,
    ) {
        debug_assert_eq!(smax.len(), self.smax.len(), "one largest support a class");
        self.query(scratch, center, |k| half + s_group.max(smax[k]), out);
    }
}

/// Each class's largest support: `support` over the particles of each of `count` classes.
fn class_maxima(class_of: &[u8], support: &[f64], count: usize) -> Vec<f64> {
    let mut smax = vec![0.0f64; count];
    for (&c, &s) in class_of.iter().zip(support) {
        let m = &mut smax[c as usize];
        *m = m.max(s);
    }
    smax
}

/// The members of class `c` whose build position is within `r` of `center` (the drift already
/// in `r`), appended to `out` (unsorted).
fn class_near<V: Point>(c: &Class<V>, center: &V, r: f64, out: &mut Vec<u32>) {
    // the distances here may round differently from the loops' exact tests: a hair wider
    let r2 = r * r * (1.0 + 1e-9);
    if c.bounds.distance2(center) > r2 {
        return;
    }
    match &c.grid {
        Some(grid) => grid.visit(center, r, |m| {
            if (c.pos[m] - *center).norm2() <= r2 {
                out.push(c.members[m]);
            }
        }),
        None => out.extend_from_slice(&c.members),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::Vector;
    use crate::space::{DVec2, DVec3};
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    /// Points in a clustered core and a sparse halo, supports spanning a factor 100.
    fn set<V: Point>(n: usize, seed: u64) -> (Vec<V>, Vec<f64>) {
        let mut rng = Pcg64::seed_from_u64(seed);
        let pos = (0..n)
            .map(|i| {
                let scale = if i % 3 == 0 { 0.05 } else { 1.0 };
                let c: Vec<f64> = (0..V::DIM).map(|_| rng.random_range(-1.0..1.0) * scale).collect();
                V::from_slice(&c)
            })
            .collect();
        let support = (0..n).map(|_| 0.01 * 100f64.powf(rng.random::<f64>())).collect();
        (pos, support)
    }

    fn covers<V: Point>() {
        let (pos, s) = set::<V>(600, 7);
        for method in [NeighbourMethod::Kdtree, NeighbourMethod::Cells, NeighbourMethod::Brute] {
            let search = Search::build(method, &pos, &s);
            let mut scratch = search.scratch();
            let mut out = Vec::new();
            for i in (0..pos.len()).step_by(17) {
                // a one-particle group: its pair candidates hold every j within either support
                search.pairs(&mut scratch, &pos[i], 0.0, s[i], &mut out);
                assert!(out.windows(2).all(|w| w[0] < w[1]), "sorted, no duplicates");
                for j in 0..pos.len() {
                    let d2 = (pos[i] - pos[j]).norm2();
                    if d2 < s[i] * s[i] || d2 < s[j] * s[j] {
                        assert!(out.binary_search(&(j as u32)).is_ok(), "{method:?}: pair ({i}, {j}) missed");
                    }
                }
                search.gather(&mut scratch, &pos[i], s[i], &mut out);
                for j in 0..pos.len() {
                    if (pos[i] - pos[j]).norm2() < s[i] * s[i] {
                        assert!(out.binary_search(&(j as u32)).is_ok(), "{method:?}: gather ({i}, {j}) missed");
                    }
                }
            }
        }
    }

    /// The pair candidates asked with wider class supports and a wider group support (as the
    /// density pass asks them for the force pass) hold those asked with the true ones, and
    /// the supports a class reports are its members' largest.
    fn widened_pairs_hold_the_pairs<V: Point>() {
        let (pos, s) = set::<V>(600, 11);
        for method in [NeighbourMethod::Kdtree, NeighbourMethod::Cells, NeighbourMethod::Brute] {
            let mut search = Search::build(method, &pos, &s);
            // the supports shrink a little after the build, as h does in a density pass
            let now: Vec<f64> = s.iter().enumerate().map(|(i, s)| s * (0.9 + 0.01 * (i % 7) as f64)).collect();
            search.refresh_supports(&now);
            let smax = search.class_supports();
            for k in 0..smax.len() {
                let members = (0..pos.len()).filter(|&j| search.class_of[j] as usize == k);
                let own = members.map(|j| now[j]).fold(0.0, f64::max);
                assert_eq!(smax[k], own, "class {k}");
            }
            let wide: Vec<f64> = smax.iter().map(|s| s * 1.05).collect();
            let mut scratch = search.scratch();
            let (mut exact, mut wider) = (Vec::new(), Vec::new());
            for i in (0..pos.len()).step_by(13) {
                let half = 0.1 * now[i];
                search.pairs(&mut scratch, &pos[i], half, now[i], &mut exact);
                search.pairs_within_supports(&mut scratch, &pos[i], half, 1.25 * now[i], &wide, &mut wider);
                assert!(wider.windows(2).all(|w| w[0] < w[1]), "sorted, no duplicates");
                assert!(wider.len() >= exact.len());
                for j in &exact {
                    assert!(
                        wider.binary_search(j).is_ok(),
                        "{method:?}: {j} found for {i} only with the true supports"
                    );
                }
            }
        }
    }

    #[test]
    fn widened_pairs_hold_the_pairs_2d() {
        widened_pairs_hold_the_pairs::<DVec2>();
    }

    #[test]
    fn widened_pairs_hold_the_pairs_3d() {
        widened_pairs_hold_the_pairs::<DVec3>();
    }

    #[test]
    fn the_radix_sort_sorts() {
        let mut rng = Pcg64::seed_from_u64(5);
        let mut tmp = Vec::new();
        for (len, spread) in
            [(0usize, 10u32), (1, 10), (47, 100), (49, 100), (500, 3000), (700, 1 << 20), (900, u32::MAX)]
        {
            // distinct values, shuffled, offset from zero
            let mut v: Vec<u32> = Vec::new();
            while v.len() < len {
                let x = 7 + rng.random_range(0..spread.saturating_sub(7).max(1));
                if !v.contains(&x) {
                    v.push(x);
                }
            }
            let mut want = v.clone();
            want.sort_unstable();
            sort_indices(&mut v, &mut tmp);
            assert_eq!(v, want, "{len} values below {spread}");
        }
        // duplicates (the candidates of a periodic box's overlapping copies) stay, in order
        for (len, spread) in [(40usize, 20u32), (300, 100), (600, 1 << 17)] {
            let mut v: Vec<u32> = (0..len).map(|_| 3 + rng.random_range(0..spread)).collect();
            v.extend_from_within(..len / 3);
            let mut want = v.clone();
            want.sort_unstable();
            sort_indices(&mut v, &mut tmp);
            assert_eq!(v, want, "{len} values with duplicates below {spread}");
        }
    }

    #[test]
    fn candidates_cover_every_pair_2d() {
        covers::<DVec2>();
    }

    #[test]
    fn candidates_cover_every_pair_3d() {
        covers::<DVec3>();
    }

    #[test]
    fn in_a_periodic_box_the_candidates_cover_every_minimum_image_pair() {
        use crate::domain::PeriodicBox;
        let (pos, s) = set::<DVec3>(600, 11);
        // the set spans [-1, 1): a box with the halo touching every face
        let domain = Domain::Periodic(PeriodicBox::new(DVec3::splat(-1.0), DVec3::splat(1.0)));
        let s: Vec<f64> = s.iter().map(|x| x.min(0.9)).collect();
        for method in [NeighbourMethod::Kdtree, NeighbourMethod::Cells, NeighbourMethod::Brute] {
            let search = Search::build(method, &pos, &s).with_domain(domain);
            let mut scratch = search.scratch();
            let mut out = Vec::new();
            let mut across = 0;
            for i in (0..pos.len()).step_by(7) {
                search.pairs(&mut scratch, &pos[i], 0.0, s[i], &mut out);
                assert!(out.windows(2).all(|w| w[0] < w[1]), "sorted, no duplicates");
                for j in 0..pos.len() {
                    let d2 = domain.delta(pos[i], pos[j]).norm2();
                    if d2 < s[i] * s[i] || d2 < s[j] * s[j] {
                        assert!(out.binary_search(&(j as u32)).is_ok(), "{method:?}: pair ({i}, {j}) missed");
                        across += usize::from((pos[i] - pos[j]).norm2() != d2);
                    }
                }
            }
            assert!(across > 50, "pairs across the faces: {across}");
        }
        // a stale index: every particle moved by up to 0.05 and wrapped
        let moved: Vec<DVec3> = pos
            .iter()
            .enumerate()
            .map(|(i, p)| domain.wrap(*p + DVec3::splat(0.05 / 3f64.sqrt() * (i % 2) as f64)))
            .collect();
        let mut search = Search::build(NeighbourMethod::Kdtree, &pos, &s).with_domain(domain);
        search.add_drift(0.05);
        let mut scratch = search.scratch();
        let mut out = Vec::new();
        for i in (0..moved.len()).step_by(5) {
            search.gather(&mut scratch, &moved[i], s[i], &mut out);
            for j in 0..moved.len() {
                if domain.delta(moved[i], moved[j]).norm2() < s[i] * s[i] {
                    assert!(out.binary_search(&(j as u32)).is_ok(), "wrapped pair ({i}, {j}) missed");
                }
            }
        }
    }

    #[test]
    fn a_stale_index_widened_by_the_drift_still_covers() {
        let (pos, s) = set::<DVec3>(400, 3);
        let mut search = Search::build(NeighbourMethod::Kdtree, &pos, &s);
        // every particle moves by up to 0.02
        let moved: Vec<DVec3> = pos
            .iter()
            .enumerate()
            .map(|(i, p)| *p + DVec3::splat(0.02 * ((i % 5) as f64 / 4.0 - 0.5) / 3f64.sqrt() * 2.0))
            .collect();
        search.add_drift(0.02);
        let mut scratch = search.scratch();
        let mut out = Vec::new();
        for i in (0..moved.len()).step_by(11) {
            search.gather(&mut scratch, &moved[i], s[i], &mut out);
            for j in 0..moved.len() {
                if (moved[i] - moved[j]).norm2() < s[i] * s[i] {
                    assert!(out.binary_search(&(j as u32)).is_ok(), "drifted pair ({i}, {j}) missed");
                }
            }
        }
    }

    #[test]
    fn the_drift_is_the_largest_move_since_the_build_for_every_method() {
        use crate::domain::PeriodicBox;
        let (pos, s) = set::<DVec3>(500, 7);
        // the particle nearest the box's upper x face moves furthest, across it (in the box it
        // wraps); the rest move at most 0.01
        let far = (0..pos.len()).max_by(|&a, &b| pos[a].x.total_cmp(&pos[b].x)).expect("particles");
        let step = |i: usize| if i == far { 1.0 - pos[far].x + 0.01 } else { 0.01 * (i % 3) as f64 / 2.0 };
        let moved: Vec<DVec3> = pos.iter().enumerate().map(|(i, p)| *p + DVec3::new(step(i), 0.0, 0.0)).collect();
        let free = moved.iter().zip(&pos).map(|(a, b)| (*a - *b).norm2()).fold(0.0, f64::max).sqrt();
        assert!((free - step(far)).abs() < 1e-12, "{free}");
        let domain = Domain::Periodic(PeriodicBox::new(DVec3::splat(-1.0), DVec3::splat(1.0)));
        let wrapped: Vec<DVec3> = moved.iter().map(|p| domain.wrap(*p)).collect();
        let across = moved.iter().zip(&wrapped).filter(|(a, b)| a != b).count();
        assert!(across > 0, "some particle wrapped");
        for method in [NeighbourMethod::Kdtree, NeighbourMethod::Cells, NeighbourMethod::Brute] {
            let mut search = Search::build(method, &pos, &s);
            // the tree compares with its f32 copy: its bound is the move plus at most the
            // rounding (positions below 1 here: 2^-24 a coordinate)
            let rounding = if method == NeighbourMethod::Kdtree { 3f64.sqrt() * 2f64.powi(-24) } else { 0.0 };
            let built = search.drift();
            assert!(built <= rounding, "{method:?}: the bound of a new index {built}");
            let still = search.update_drift(&pos);
            assert!(
                still <= rounding && (method == NeighbourMethod::Kdtree || still == 0.0),
                "{method:?}: nothing moved"
            );
            let d = search.update_drift(&moved);
            assert!((d - free).abs() <= rounding, "{method:?}: {d} against {free}");
            assert_eq!(search.drift(), d, "{method:?}: the bound is set");
            // a wrap across a face is the minimum-image move, not the box's width
            let mut boxed = Search::build(method, &pos, &s).with_domain(domain);
            let d = boxed.update_drift(&wrapped);
            assert!((d - free).abs() < 1e-12 + rounding, "{method:?}: {d} in the box against {free}");
        }
    }
}
