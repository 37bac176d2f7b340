//! Ascending index lists kept as runs of consecutive indices: a group's candidates in Morton
//! order come in short runs (about 4 on a 3D lattice: the 2x2x2 blocks of the curve), so a run
//! (first index, length) in two u32 holds them in about half the memory of the list.

/// An ascending list of distinct indices (below `u32::MAX`: particle indices), as runs `(first, len)` of consecutive ones, in one
/// allocation of the exact length.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Runs(Box<[u32]>);

impl Runs {
    /// The runs of `sorted` (ascending and distinct).
    pub fn encode(sorted: &[u32]) -> Runs {
        debug_assert!(sorted.windows(2).all(|w| w[0] < w[1]), "ascending, distinct indices");
        let count = sorted.windows(2).filter(|w| w[1] != w[0] + 1).count() + usize::from(!sorted.is_empty());
        let mut out = Vec::with_capacity(2 * count);
        let mut rest = sorted;
        while let Some(&first) = rest.first() {
            // the run is as long as the indices stay consecutive
            let len = rest.iter().zip(first..).take_while(|(x, want)| **x == *want).count();
            out.push(first);
            out.push(len as u32);
            rest = &rest[len..];
        }
        Runs(out.into_boxed_slice())
    }

    /// The indices, ascending, into `out` (replacing what it held).
    pub fn decode_into(&self, out: &mut Vec<u32>) {
        out.clear();
        out.reserve(self.0.chunks_exact(2).map(|r| r[1] as usize).sum());
        // a run at a time: a range's length is known, so it is written without a capacity
        // check an index, as the flattened iterator of `iter` would need
        for r in self.0.chunks_exact(2) {
            out.extend(r[0]..r[0] + r[1]);
        }
    }

    /// The indices, ascending.
    pub fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.0.chunks_exact(2).flat_map(|r| r[0]..r[0] + r[1])
    }

    /// Whether the list is empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The number of runs.
    pub fn runs(&self) -> usize {
        self.0.len() / 2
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
    }

    proptest! {
        #[test]
        fn decoding_gives_the_list_back(mut v in proptest::collection::vec(0u32..2000, 0..300)) {
            v.sort_unstable();
            v.dedup();
            let r = Runs::encode(&v);
            let mut out = vec![7];
            r.decode_into(&mut out);
            prop_assert_eq!(&out, &v);
            let breaks = v.windows(2).filter(|w| w[1] != w[0] + 1).count();
            prop_assert_eq!(r.runs(), if v.is_empty() { 0 } else { breaks + 1 });
        }
    }
}
