//! LEB128 varints, and ascending index lists stored as the varint gaps between their members:
//! a neighbour list in Morton order is mostly short steps, which take a byte each instead of
//! the four of a u32 (the pairs a sparse force pass records were ~19 MB of sedov-3d's peak heap
//! at 56^3 as u32; as gaps the peak went from 127.3 to 113.7 MB, heaptrack).

/// Appends `x` to `out` as a LEB128 varint (7 bits a byte, low first; a set high bit says
/// another byte follows): 1 byte below 128, 5 at most.
#[inline]
pub fn put(out: &mut Vec<u8>, mut x: u32) {
    while x >= 0x80 {
        out.push((x as u8) | 0x80);
        x >>= 7;
    }
    out.push(x as u8);
}

/// The varint at `bytes[*at..]` (written by [`put`]), moving `at` past it.
#[inline]
pub fn take(bytes: &[u8], at: &mut usize) -> u32 {
    let mut x = 0u32;
    let mut shift = 0;
    loop {
        let b = bytes[*at];
        *at += 1;
        x |= u32::from(b & 0x7f) << shift;
        if b < 0x80 {
            return x;
        }
        shift += 7;
    }
}

/// Appends index `j` to an ascending list being written to `out`: its gap from `*next` (0 for
/// the list's first, then one past the index before), which it then moves past `j`. The
/// indices must be ascending, distinct and below `u32::MAX`.
#[inline]
pub fn put_ascending(out: &mut Vec<u8>, next: &mut u32, j: u32) {
    debug_assert!(j >= *next, "ascending, distinct indices");
    put(out, j - *next);
    *next = j + 1;
}

/// The indices of an ascending list that [`put_ascending`] wrote (from `next` = 0) to exactly
/// `bytes`.
pub fn ascending(bytes: &[u8]) -> Ascending<'_> {
    Ascending { bytes, at: 0, next: 0 }
}

/// See [`ascending`].
#[derive(Clone, Debug)]
pub struct Ascending<'a> {
    bytes: &'a [u8],
    at: usize,
    next: u32,
}

impl Iterator for Ascending<'_> {
    type Item = u32;
    #[inline]
    fn next(&mut self) -> Option<u32> {
        if self.at >= self.bytes.len() {
            return None;
        }
        let j = self.next + take(self.bytes, &mut self.at);
        self.next = j + 1;
        Some(j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn varints_across_the_byte_boundaries() {
        let values = [0, 1, 127, 128, 16_383, 16_384, 2_097_151, 2_097_152, 268_435_455, 268_435_456, u32::MAX];
        let mut out = Vec::new();
        for &x in &values {
            put(&mut out, x);
        }
        // 1, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5 bytes
        assert_eq!(out.len(), 31);
        let mut at = 0;
        for &x in &values {
            assert_eq!(take(&out, &mut at), x);
        }
        assert_eq!(at, out.len());
    }

    #[test]
    fn a_row_of_short_steps_takes_a_byte_an_index() {
        let row: Vec<u32> = (1000..1100).step_by(3).collect();
        let (mut out, mut next) = (Vec::new(), 0);
        for &j in &row {
            put_ascending(&mut out, &mut next, j);
        }
        // the first gap (1000) takes 2 bytes, each later one (2) a byte
        assert_eq!(out.len(), 2 + row.len() - 1);
        assert_eq!(ascending(&out).collect::<Vec<_>>(), row);
        assert_eq!(ascending(&[]).count(), 0);
    }

    proptest! {
        #[test]
        fn ascending_lists_round_trip(mut v in proptest::collection::vec(0u32..u32::MAX, 0..200)) {
            v.sort_unstable();
            v.dedup();
            let (mut out, mut next) = (Vec::new(), 0);
            for &j in &v {
                put_ascending(&mut out, &mut next, j);
            }
            prop_assert_eq!(ascending(&out).collect::<Vec<_>>(), v);
        }
    }
}
