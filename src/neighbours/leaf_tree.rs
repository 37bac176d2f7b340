//! A bounding-box tree over contiguous index ranges of the particles, the index of the default
//! (`kdtree`) search. The solver keeps its particles in Morton order, so an index range split
//! where its Morton keys' highest differing bit flips is an octree cell (a binary radix tree,
//! Karras 2012); each node holds its members' bounding box and their largest support class,
//! and each leaf at most [`LEAF_SIZE`] consecutive particles.
//!
//! One descent serves every support class at once (a node is skipped when its box is beyond
//! the reach of the largest class it holds) and tests each member of a leaf it reaches
//! against the reach of the member's own class, four members at a time (the positions are
//! held as coordinate columns; the tests are the scalar ones lane by lane, so the same
//! candidates). Visited left to right, the leaves come in index
//! order, so the candidates are ascending without a sort: a kd-tree a class (kiddo, stops 20-27)
//! answered one query a class and returned its hits unordered, and the class queries plus their
//! sort were 31% of a cloud-3d run (perf, 49,904 particles, 30 steps); this tree's queries are
//! 17% of the same run, which is 12% faster (stop 28).
//!
//! The tree is right for any order of the particles (every box is computed from the positions);
//! the Morton order only makes its boxes tight. Between two Morton sorts the particles drift, and
//! their keys may no longer ascend: a split that does not divide a range falls back to its middle.

use std::ops::Range;

use wide::{CmpLe, f64x4};

use super::Point;
use super::columns::LANES;
use super::search::MAX_CLASSES;
use crate::particles::MortonFrame;
use crate::space::Bounds;

// `within` masks a class into range: a no-op only for a power of two
const _: () = assert!(MAX_CLASSES.is_power_of_two());

/// The most particles a leaf: a leaf's members are tested branch-free (four at a time since
/// stop 43: ~17 instructions a member, against ~30 and a branch that mispredicts a node's
/// box), so larger leaves than Phantom's ~10 pay. In a model of a
/// 3D lattice ball (51k particles, a group's query reaching 700 of them) leaves of 8, 16 and 32
/// visit 538, 353 and 214 nodes a query and test 970, 1091 and 1263 particles; cloud-3d at
/// 49,904 particles measured 12.2 (8) against 11.75 (32) us a particle-step.
pub const LEAF_SIZE: usize = 32;

/// Deeper than this, a range is split at its middle (keys that stopped ascending could
/// otherwise peel one particle a level).
const MAX_RADIX_DEPTH: u32 = 64;

/// The slots of a leaf's hit buffer in [`LeafTree::within`]: a power of two of at least
/// `LEAF_SIZE + LANES - 1`.
const HITS: usize = (LEAF_SIZE + LANES).next_power_of_two();

/// A block's lanes as a mask (every bit set).
const BLOCK: usize = (1 << LANES) - 1;

#[derive(Clone, Copy, Debug)]
struct Node<V> {
    bounds: Bounds<V>,
    start: u32,
    end: u32,
    /// The second child (the first is the next node); 0 for a leaf.
    second: u32,
    /// The largest support class of a member.
    kmax: u8,
    /// The smallest (a leaf of one class tests its members against one reach).
    kmin: u8,
}

/// The tree (see the module documentation).
#[derive(Clone, Debug)]
pub struct LeafTree<V> {
    /// Depth-first: a node's first child follows it, its second comes after the first's subtree.
    nodes: Vec<Node<V>>,
    /// The positions the tree was built on, by index, rounded to f32, one column a coordinate
    /// (`V::DIM` of them, each padded with NaN by [`LANES`] - 1 so that a leaf's last block of
    /// four can be read whole): the tree only filters candidates (the pair tests are the
    /// caller's, exact, on the current positions), so a rounded copy serves once the caller's
    /// drift bound covers the rounding ([`LeafTree::rounding`]); half the bytes of an f64 copy
    /// (2.1 MB at 56^3 in 3D).
    cols: [Vec<f32>; 3],
    /// The particles' support classes, padded as the columns (class 0).
    class: Vec<u8>,
    /// The largest distance between a position and its rounding (length).
    rounding: f64,
    _dim: std::marker::PhantomData<V>,
}

impl<V: Point> LeafTree<V> {
    /// The tree of `pos`, each particle of support class `class_of[i]`.
    pub fn build(pos: &[V], class_of: &[u8]) -> Self {
        debug_assert_eq!(pos.len(), class_of.len());
        let frame = MortonFrame::of(pos.iter().copied());
        let keys: Vec<u64> = pos.iter().map(|p| frame.key(p)).collect();
        // the exact lengths: a collect that grows by doubling would hold up to twice them
        let padded = pos.len() + LANES - 1;
        let column = |k: usize| -> Vec<f32> {
            if k >= V::DIM {
                return Vec::new();
            }
            let mut c = Vec::with_capacity(padded);
            c.extend(pos.iter().map(|p| p.get(k) as f32));
            c.resize(padded, f32::NAN);
            c
        };
        let mut class = Vec::with_capacity(padded);
        class.extend_from_slice(class_of);
        class.resize(padded, 0);
        let mut tree = LeafTree {
            nodes: Vec::with_capacity(2 * pos.len() / LEAF_SIZE + 2),
            cols: [column(0), column(1), column(2)],
            class,
            rounding: 0.0,
            _dim: std::marker::PhantomData,
        };
        // a maximum: the same whatever the order
        let r2 = pos.iter().enumerate().map(|(j, p)| (*p - tree.position(j)).norm2()).fold(0.0, f64::max);
        // a position beyond f32's range rounds to infinity: the bound is then infinite and every
        // particle a candidate (correct, if slow), never a missed pair
        tree.rounding = if r2.is_nan() { f64::INFINITY } else { r2.sqrt() };
        if !pos.is_empty() {
            tree.node(&keys, class_of, 0..pos.len(), 0);
        }
        tree
    }

    /// The position particle `j` was built on, as the tree holds it (rounded to f32).
    #[inline]
    pub fn position(&self, j: usize) -> V {
        let mut c = [0.0f64; 3];
        for (x, col) in c.iter_mut().zip(&self.cols).take(V::DIM) {
            *x = f64::from(col[j]);
        }
        V::from_slice(&c[..V::DIM])
    }

    /// The largest distance between a build position and the tree's rounding of it (length):
    /// the drift bound of a tree just built.
    pub fn rounding(&self) -> f64 {
        self.rounding
    }

    /// Appends the subtree of `range` and returns its node.
    fn node(&mut self, keys: &[u64], class_of: &[u8], range: Range<usize>, depth: u32) -> usize {
        let id = self.nodes.len();
        let (start, end) = (range.start, range.end);
        self.nodes.push(Node {
            bounds: Bounds::default(),
            start: start as u32,
            end: end as u32,
            second: 0,
            kmax: 0,
            kmin: 0,
        });
        if end - start <= LEAF_SIZE {
            let mut bounds = Bounds::default();
            for j in range {
                bounds.add(self.position(j));
            }
            let node = &mut self.nodes[id];
            node.bounds = bounds;
            node.kmax = class_of[start..end].iter().copied().max().unwrap_or(0);
            node.kmin = class_of[start..end].iter().copied().min().unwrap_or(0);
            return id;
        }
        let mid =
            (depth < MAX_RADIX_DEPTH).then(|| radix_split(keys, start, end)).flatten().unwrap_or((start + end) / 2);
        let first = self.node(keys, class_of, start..mid, depth + 1);
        let second = self.node(keys, class_of, mid..end, depth + 1);
        let (a, b) = (self.nodes[first], self.nodes[second]);
        let node = &mut self.nodes[id];
        node.bounds = a.bounds.union(&b.bounds);
        node.kmax = a.kmax.max(b.kmax);
        node.kmin = a.kmin.min(b.kmin);
        node.second = second as u32;
        id
    }

    /// Appends to `out`, ascending, every particle j whose build position is within squared
    /// distance `r2[class of j]` of `center` (inclusive; at most [`MAX_CLASSES`] classes, every
    /// class of the build below `r2.len()`). `stack` is the caller's buffer.
    pub fn within(&self, center: &V, r2: &[f64], stack: &mut Vec<u32>, out: &mut Vec<u32>) {
        if self.nodes.is_empty() {
            return;
        }
        // each class's own squared reach (the classes above r2.len() hold no particle)
        let mut reach = [f64::NEG_INFINITY; MAX_CLASSES];
        reach[..r2.len()].copy_from_slice(r2);
        // a node holds classes up to its kmax: it is reached if any of them reaches it
        let mut reach2 = [0.0f64; MAX_CLASSES];
        let mut m = 0.0f64;
        for (slot, &r) in reach2.iter_mut().zip(r2) {
            m = m.max(r);
            *slot = m;
        }
        let c = center.to3();
        let (cx, cy, cz) = (f64x4::splat(c[0]), f64x4::splat(c[1]), f64x4::splat(c[2]));
        // the columns a dimension does not use are read as the x column (and not summed)
        let col = |k: usize| if k < V::DIM { &self.cols[k][..] } else { &self.cols[0][..] };
        let (xs, ys, zs) = (col(0), col(1), col(2));
        // a leaf's hits, reused leaf to leaf: a power of two above the most a leaf writes
        // (LEAF_SIZE + LANES - 1), so that masking a slot into range is a no-op and no check
        let mut hit = [0u32; HITS];
        stack.clear();
        let mut at = 0usize;
        loop {
            let node = &self.nodes[at];
            if node.bounds.distance2(center) <= reach2[node.kmax as usize] {
                if node.second != 0 {
                    // the first child next, the second after its subtree (index order)
                    stack.push(node.second);
                    at += 1;
                    continue;
                }
                let (start, end) = (node.start as usize, node.end as usize);
                // whole blocks of four from the leaf's start: the last may reach into the next
                // leaf or the columns' padding (those lanes are dropped below)
                let span = start..start + (end - start).next_multiple_of(LANES);
                let (xb, _) = xs[span.clone()].as_chunks::<LANES>();
                let (yb, _) = ys[span.clone()].as_chunks::<LANES>();
                let (zb, _) = zs[span.clone()].as_chunks::<LANES>();
                let (cb, _) = self.class[span].as_chunks::<LANES>();
                // most leaves hold one class: then its reach serves every lane
                let one = (node.kmin == node.kmax).then(|| f64x4::splat(reach[node.kmax as usize & (MAX_CLASSES - 1)]));
                let wide = |b: &[f32; LANES]| f64x4::from(b.map(f64::from));
                let mut count = 0usize;
                let mut first = start as u32;
                // the lanes of the last block beyond the leaf (none if it is whole; a leaf is
                // never empty): their hits are taken off below, without a branch on data
                let beyond = (BLOCK << ((end - start - 1) % LANES + 1)) & BLOCK;
                let mut mask = 0usize;
                // each lane is the scalar test's f64 operations in its order (member minus
                // centre, the squares summed from x): the same bits
                for (((x, y), z), cl) in xb.iter().zip(yb).zip(zb).zip(cb) {
                    let dx = wide(x) - cx;
                    let mut d = dx * dx;
                    if V::DIM >= 2 {
                        let dy = wide(y) - cy;
                        d += dy * dy;
                    }
                    if V::DIM >= 3 {
                        let dz = wide(z) - cz;
                        d += dz * dz;
                    }
                    // the mask keeps a class below MAX_CLASSES (a power of two): no check
                    let lim = one.unwrap_or_else(|| f64x4::from(cl.map(|k| reach[k as usize & (MAX_CLASSES - 1)])));
                    mask = d.cmp_le(lim).move_mask() as usize;
                    // branch-free: the slot advances only if the member passes
                    for lane in 0..LANES {
                        hit[count & (HITS - 1)] = first + lane as u32;
                        count += (mask >> lane) & 1;
                    }
                    first += LANES as u32;
                }
                // the last block's hits beyond the leaf are the last ones written (ascending)
                count -= (mask & beyond).count_ones() as usize;
                out.extend_from_slice(&hit[..count.min(HITS)]);
            }
            match stack.pop() {
                Some(next) => at = next as usize,
                None => return,
            }
        }
    }
}

/// Where the highest bit in which the keys of `start..end` differ turns from 0 to 1 (keys
/// ascending: the two halves of an octree cell); None if that does not divide the range.
fn radix_split(keys: &[u64], start: usize, end: usize) -> Option<usize> {
    let x = keys[start] ^ keys[end - 1];
    if x == 0 {
        return None;
    }
    let bit = 63 - x.leading_zeros();
    let mid = start + keys[start..end].partition_point(|k| (k >> bit) & 1 == 0);
    (mid > start && mid < end).then_some(mid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::morton_order;
    use crate::space::{DVec2, DVec3, V1};
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    /// Every particle within its class's reach, and only those, ascending; for Morton-sorted,
    /// shuffled and coincident points.
    fn finds_exactly<V: Point>(sorted: bool) {
        let mut rng = Pcg64::seed_from_u64(3);
        let mut pos: Vec<V> = (0..700)
            .map(|i| {
                let scale = if i % 4 == 0 { 0.05 } else { 1.0 };
                let c: Vec<f64> = (0..V::DIM).map(|_| rng.random_range(-1.0..1.0) * scale).collect();
                V::from_slice(&c)
            })
            .collect();
        pos.extend(std::iter::repeat_n(pos[5], 20));
        if sorted {
            let perm = morton_order(pos.iter().copied());
            pos = perm.iter().map(|&k| pos[k]).collect();
        }
        let class_of: Vec<u8> = (0..pos.len()).map(|_| rng.random_range(0..5u8)).collect();
        let tree = LeafTree::build(&pos, &class_of);
        let (mut stack, mut out) = (Vec::new(), Vec::new());
        for q in (0..pos.len()).step_by(9) {
            let r2: Vec<f64> = (0..5).map(|k| (0.02 + 0.08 * ((k + q) % 5) as f64).powi(2)).collect();
            out.clear();
            tree.within(&pos[q], &r2, &mut stack, &mut out);
            let want: Vec<u32> = (0..pos.len())
                .filter(|&j| (pos[j] - pos[q]).norm2() <= r2[class_of[j] as usize])
                .map(|j| j as u32)
                .collect();
            assert_eq!(out, want, "query {q}, sorted {sorted}, dim {}", V::DIM);
        }
        // a reach past every particle: every leaf passes whole, its last block's lanes beyond
        // the leaf (the next leaf's members) must not be taken
        out.clear();
        tree.within(&pos[0], &[100.0; 5], &mut stack, &mut out);
        assert_eq!(out, (0..pos.len() as u32).collect::<Vec<_>>());
    }

    #[test]
    fn the_tree_finds_exactly_the_particles_within_their_class_reach() {
        for sorted in [true, false] {
            finds_exactly::<V1>(sorted);
            finds_exactly::<DVec2>(sorted);
            finds_exactly::<DVec3>(sorted);
        }
    }

    #[test]
    fn an_empty_tree_finds_nothing() {
        let tree = LeafTree::<DVec3>::build(&[], &[]);
        let mut out = Vec::new();
        tree.within(&DVec3::ZERO, &[1.0], &mut Vec::new(), &mut out);
        assert!(out.is_empty());
    }
}
