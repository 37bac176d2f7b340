//! Groups of particles that search their neighbours together: contiguous index ranges of
//! Morton-sorted particles, each the members of one octree leaf (at most `max` of them), so
//! that a group is spatially compact and one query serves all its members (as Phantom caches
//! neighbours per leaf).

use std::ops::Range;

use crate::domain::Domain;
use crate::space::{Bounds, Vector};

/// The octree leaves of particles with sorted Morton `keys` (`bits` bits a dimension in `dim`
/// dimensions): maximal index ranges whose keys share a prefix and that hold at most `max`
/// particles, in index order and covering every index.
pub fn leaf_groups(keys: &[u64], dim: usize, bits: u32, max: usize) -> Vec<Range<usize>> {
    let mut out = Vec::with_capacity(keys.len() / max.max(1) * 2 + 1);
    split(keys, 0, keys.len(), dim, bits, 0, max.max(1), &mut out);
    out
}

#[allow(clippy::too_many_arguments)]
fn split(
    keys: &[u64],
    lo: usize,
    hi: usize,
    dim: usize,
    bits: u32,
    level: u32,
    max: usize,
    out: &mut Vec<Range<usize>>,
) {
    if hi <= lo {
        return;
    }
    if hi - lo <= max || level >= bits {
        out.push(lo..hi);
        return;
    }
    // the children differ in the `dim` bits below the first `level` levels
    let shift = dim as u32 * (bits - level - 1);
    let child = |k: u64| (k >> shift) & ((1u64 << dim) - 1);
    let mut start = lo;
    while start < hi {
        let c = child(keys[start]);
        let end = start + keys[start..hi].partition_point(|&k| child(k) == c);
        split(keys, start, end, dim, bits, level + 1, max, out);
        start = end;
    }
}

/// Groups of the active particles of one pass (`active(i)`; every particle under global
/// stepping): consecutive `leaves` (in index order, covering every index) merged while the
/// merged group's active members number at most `max` and their bounding box's half-diagonal
/// stays within `spread` times the largest `reach` among them. A leaf with one active member out
/// of eight would otherwise pay a whole candidate query for it, and the octree leaves of a
/// lattice hold ~3 particles however large `max` is (the lattice does not align with the
/// octree's cells: 16,252 leaves for 51,104 particles of a ball, counted in a Python model);
/// inactive leaves join the group before them (the loops skip their members). The ranges cover
/// every index in order. No result depends on the grouping in free space (every pair test is
/// exact and the candidates are sorted), only the number of queries; in a periodic box a
/// group's frame (its centre's copies) rounds the separations.
pub fn active_groups<V: Vector>(
    leaves: &[Range<usize>],
    active: impl Fn(usize) -> bool,
    pos: &[V],
    reach: &[f64],
    max: usize,
    spread: f64,
) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    // the open group: its start, active count, box and largest reach
    let mut start = 0usize;
    let mut count = 0usize;
    let mut bounds = Bounds::default();
    let mut r_max = 0.0f64;
    for leaf in leaves {
        let mut lb = Bounds::default();
        let (mut lcount, mut lr) = (0usize, 0.0f64);
        for i in leaf.clone() {
            if !active(i) {
                continue;
            }
            lcount += 1;
            lr = lr.max(reach[i]);
            lb.add(pos[i]);
        }
        if lcount == 0 {
            continue;
        }
        if count > 0 {
            let merged = bounds.union(&lb);
            let mr = r_max.max(lr);
            if count + lcount <= max && merged.half_diagonal2() <= (spread * mr).powi(2) {
                count += lcount;
                (bounds, r_max) = (merged, mr);
                continue;
            }
            out.push(start..leaf.start);
            start = leaf.start;
        }
        count = lcount;
        (bounds, r_max) = (lb, lr);
    }
    let n = pos.len();
    if n > 0 {
        out.push(start..n);
    }
    out
}

/// Disjoint mutable slices of `v`, one a group (`groups` cover `v`'s indices in order).
pub fn split_groups<'a, T>(mut v: &'a mut [T], groups: &[Range<usize>]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(groups.len());
    for g in groups {
        let (head, tail) = v.split_at_mut(g.len());
        out.push(head);
        v = tail;
    }
    out
}

/// In a periodic box, the fraction of the shortest edge beyond which a group's bounding radius
/// (its members as their copies nearest the first) makes it search alone, one group a member:
/// the loops gather a group's neighbours as their copies nearest its centre, right only while
/// the radius plus a search reach (up to 1.25 supports, a support at most a quarter of the box)
/// stays below half the box. Octree leaves of a lattice are far smaller; groups of consecutive
/// indices (no Morton order) or leaves a long drift has spread are not.
pub const PERIODIC_GROUP_FRACTION: f64 = 1.0 / 6.0;

/// `groups` with every group wider than [`PERIODIC_GROUP_FRACTION`] of a periodic box split
/// into one group a particle (free space: `groups` unchanged).
pub fn split_wide<V: Vector>(domain: &Domain<V>, pos: &[V], groups: Vec<Range<usize>>) -> Vec<Range<usize>> {
    if !domain.is_periodic() {
        return groups;
    }
    let limit = PERIODIC_GROUP_FRACTION * domain.shortest();
    let mut out = Vec::with_capacity(groups.len());
    for g in groups {
        let wide = domain.bounds_of(pos[g.clone()].iter().copied()).get().is_some_and(|b| b.sphere().1 > limit);
        if g.len() > 1 && wide {
            out.extend(g.map(|i| i..i + 1));
        } else {
            out.push(g);
        }
    }
    out
}

/// Groups of `size` consecutive indices (for particles not in Morton order).
pub fn fixed_groups(n: usize, size: usize) -> Vec<Range<usize>> {
    let size = size.max(1);
    (0..n.div_ceil(size)).map(|g| g * size..((g + 1) * size).min(n)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{morton_bits, morton_sort};
    use crate::space::{DVec3, Vector};

    #[test]
    fn leaves_cover_every_index_once_and_are_small() {
        let pos: Vec<DVec3> =
            (0..2000).map(|i| DVec3::new((i % 13) as f64, ((i / 13) % 11) as f64, (i / 143) as f64)).collect();
        let (_, keys) = morton_sort(pos.iter().copied());
        let g = leaf_groups(&keys, 3, morton_bits(3), 16);
        assert_eq!(g.first().map(|r| r.start), Some(0));
        assert_eq!(g.last().map(|r| r.end), Some(2000));
        for w in g.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
        assert!(g.iter().all(|r| !r.is_empty() && r.len() <= 16));
        // an octree leaf of a unit lattice holds at most 2^3 = 8 points under a limit of 16, and
        // the 13 x 11 x 14 box cuts leaves at its edges: measured 512 groups (250 at best)
        assert!(g.len() >= 2000 / 8 && g.len() < 2000 / 3, "{} groups", g.len());
    }

    #[test]
    fn active_groups_cover_every_index_and_merge_sparse_leaves() {
        let pos: Vec<DVec3> =
            (0..2000).map(|i| DVec3::new((i % 13) as f64, ((i / 13) % 11) as f64, (i / 143) as f64)).collect();
        let (perm, keys) = morton_sort(pos.iter().copied());
        let pos: Vec<DVec3> = perm.iter().map(|&k| pos[k]).collect();
        let leaves = leaf_groups(&keys, 3, morton_bits(3), 16);
        // one particle in seven active, each reaching 3 spacings
        let active: Vec<bool> = (0..2000).map(|i| i % 7 == 0).collect();
        let reach = vec![3.0; 2000];
        let g = active_groups(&leaves, |i| active[i], &pos, &reach, 16, 0.5);
        assert_eq!(g.first().map(|r| r.start), Some(0));
        assert_eq!(g.last().map(|r| r.end), Some(2000));
        for w in g.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
        let leaf_with_active = leaves.iter().filter(|r| (*r).clone().any(|i| active[i])).count();
        assert!(g.len() < leaf_with_active / 2, "{} groups from {leaf_with_active} leaves", g.len());
        for r in &g {
            let members: Vec<usize> = r.clone().filter(|&i| active[i]).collect();
            assert!(!members.is_empty() && members.len() <= 16, "{r:?}: {} active", members.len());
            let mut half2 = 0.0;
            for k in 0..3 {
                let (lo, hi) = members.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
                    (lo.min(pos[i].get(k)), hi.max(pos[i].get(k)))
                });
                half2 += (0.5 * (hi - lo)) * (0.5 * (hi - lo));
            }
            // a merged group stays within the spread; a single leaf may be wider
            let one_leaf = leaves.iter().any(|l| l.start <= members[0] && members[members.len() - 1] < l.end);
            assert!(one_leaf || half2.sqrt() <= 1.5, "{r:?}: half-diagonal {}", half2.sqrt());
        }
        // none active: one group; all active: the leaves
        assert_eq!(active_groups(&leaves, |_| false, &pos, &reach, 16, 0.5), vec![0..2000]);
        assert_eq!(active_groups(&leaves, |_| true, &pos, &reach, 1, 0.5), leaves);
    }

    #[test]
    fn coincident_keys_stay_in_one_group() {
        let keys = vec![5u64; 40];
        let g = leaf_groups(&keys, 2, morton_bits(2), 8);
        assert_eq!(g, vec![0..40]);
        assert_eq!(fixed_groups(10, 4), vec![0..4, 4..8, 8..10]);
    }
}
