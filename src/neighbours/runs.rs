//! Ascending index lists kept as runs of consecutive indices: a group's candidates in Morton
//! order come in short runs (about 4 on a 3D lattice: the 2x2x2 blocks of the curve). Each run
//! is stored as two LEB128 varints, its gap from the end of the run before and its length less
//! one: a short run a little way on (the common case) takes 2 bytes, not the 8 of two u32. A busy
//! pass keeps every group's list (the force pass and the pair exchange reuse the density pass's):
//! sedov-3d at 56^3 peaked at 125.1 MB of heap early in the run (the second twentieth of
//! heaptrack's timeline, probably the set-up's busy passes) with u32 pairs and at 113.1 MB with
//! varints.

use super::varint::{put, take};

/// An ascending list of distinct indices (below `u32::MAX`: particle indices) as runs of
/// consecutive ones: the count of indices, then per run the gap from the previous run's end (from
/// 0 for the first) and its length less one, each a LEB128 varint, in one allocation of the
/// exact length.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Runs(Box<[u8]>);

impl Runs {
    /// The runs of `sorted` (ascending and distinct).
    pub fn encode(sorted: &[u32]) -> Runs {
        debug_assert!(sorted.windows(2).all(|w| w[0] < w[1]), "ascending, distinct indices");
        if sorted.is_empty() {
            return Runs::default();
        }
        // room for the count (5 bytes at most) and 2 bytes a run (a 1-byte gap and length, the
        // common case; a longer varint grows the vector)
        let runs = sorted.windows(2).filter(|w| w[1] != w[0] + 1).count() + 1;
        let mut out = Vec::with_capacity(5 + 2 * runs);
        put(&mut out, sorted.len() as u32);
        let mut end = 0u32;
        let mut rest = sorted;
        while let Some(&first) = rest.first() {
            // the run is as long as the indices stay consecutive
            let len = rest.iter().zip(first..).take_while(|(x, want)| **x == *want).count();
            put(&mut out, first - end);
            put(&mut out, len as u32 - 1);
            end = first + len as u32;
            rest = &rest[len..];
        }
        Runs(out.into_boxed_slice())
    }

    /// The runs as (first, length), ascending, and the count of indices.
    fn runs_iter(&self) -> (usize, impl Iterator<Item = (u32, u32)> + '_) {
        let bytes = &self.0[..];
        let mut at = 0;
        // the empty list holds no bytes, not even its count
        let count = if bytes.is_empty() { 0 } else { take(bytes, &mut at) as usize };
        (count, Decoder { bytes, at, end: 0 })
    }

    /// The indices, ascending, into `out` (replacing what it held).
    pub fn decode_into(&self, out: &mut Vec<u32>) {
        out.clear();
        let (count, runs) = self.runs_iter();
        out.reserve(count);
        // a run at a time: a range's length is known, so it is written without a capacity
        // check an index, as the flattened iterator of `iter` would need
        for (first, len) in runs {
            out.extend(first..first + len);
        }
    }

    /// The indices, ascending.
    pub fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.runs_iter().1.flat_map(|(first, len)| first..first + len)
    }

    /// Whether the list is empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The number of runs.
    pub fn runs(&self) -> usize {
        self.runs_iter().1.count()
    }

    /// The bytes it holds (its allocation).
    pub fn bytes(&self) -> usize {
        self.0.len()
    }
}

/// The runs of a [`Runs`] from its first run on.
struct Decoder<'a> {
    bytes: &'a [u8],
    at: usize,
    /// The end of the run before (one past its last index).
    end: u32,
}

impl Iterator for Decoder<'_> {
    type Item = (u32, u32);
    #[inline]
    fn next(&mut self) -> Option<(u32, u32)> {
        if self.at >= self.bytes.len() {
            return None;
        }
        let first = self.end + take(self.bytes, &mut self.at);
        let len = take(self.bytes, &mut self.at) + 1;
        self.end = first + len;
        Some((first, len))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn runs_of_a_list() {
        let r = Runs::encode(&[3, 4, 5, 9, 11, 12]);
        assert_eq!(r.runs(), 3);
        assert_eq!(r.iter().collect::<Vec<_>>(), vec![3, 4, 5, 9, 11, 12]);
        assert!(Runs::encode(&[]).is_empty());
        assert_eq!(Runs::encode(&[]).iter().count(), 0);
        // varints of 1 to 5 bytes: gaps and lengths across the 7-bit boundaries, up to the top
        let v: Vec<u32> = [0, 127, 128, 129, 16_383, 16_384, 2_097_151, 2_097_152, 268_435_455, 268_435_456]
            .into_iter()
            .chain(300..300 + 200)
            .chain(u32::MAX - 20..u32::MAX)
            .collect::<std::collections::BTreeSet<u32>>()
            .into_iter()
            .collect();
        let r = Runs::encode(&v);
        let mut out = Vec::new();
        r.decode_into(&mut out);
        assert_eq!(out, v);
        assert_eq!(r.iter().collect::<Vec<_>>(), v);
        // a lattice-like list (runs of 4 a little way apart) takes 2 bytes a run and the count
        let v: Vec<u32> = (0..100u32).flat_map(|k| 40 * k..40 * k + 4).collect();
        assert_eq!(Runs::encode(&v).bytes(), 2 + 2 * 100);
    }

    proptest! {
        #[test]
        fn sparse_wide_lists_round_trip(mut v in proptest::collection::vec(0u32..u32::MAX, 0..100)) {
            v.sort_unstable();
            v.dedup();
            let r = Runs::encode(&v);
            let mut out = Vec::new();
            r.decode_into(&mut out);
            prop_assert_eq!(&out, &v);
            prop_assert_eq!(r.iter().collect::<Vec<_>>(), v);
        }

        #[test]
        fn decoding_gives_the_list_back(mut v in proptest::collection::vec(0u32..2000, 0..300)) {
            v.sort_unstable();
            v.dedup();
            let r = Runs::encode(&v);
            let mut out = vec![7];
            r.decode_into(&mut out);
            prop_assert_eq!(&out, &v);
            prop_assert_eq!(r.iter().collect::<Vec<_>>(), v.clone());
            let breaks = v.windows(2).filter(|w| w[1] != w[0] + 1).count();
            prop_assert_eq!(r.runs(), if v.is_empty() { 0 } else { breaks + 1 });
        }
    }
}
