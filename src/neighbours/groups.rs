//! Groups of particles that search their neighbours together: contiguous index ranges of
//! Morton-sorted particles, each the members of one octree leaf (at most `max` of them), so
//! that a group is spatially compact and one query serves all its members (as Phantom caches
//! neighbours per leaf).

use std::ops::Range;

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

/// Groups of `size` consecutive indices (for particles not in Morton order).
pub fn fixed_groups(n: usize, size: usize) -> Vec<Range<usize>> {
    let size = size.max(1);
    (0..n.div_ceil(size)).map(|g| g * size..((g + 1) * size).min(n)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{morton_bits, morton_sort};
    use crate::space::DVec3;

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
    fn coincident_keys_stay_in_one_group() {
        let keys = vec![5u64; 40];
        let g = leaf_groups(&keys, 2, morton_bits(2), 8);
        assert_eq!(g, vec![0..40]);
        assert_eq!(fixed_groups(10, 4), vec![0..4, 4..8, 8..10]);
    }
}
