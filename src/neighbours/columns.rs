//! A group's candidates as coordinate columns, and the exact distance tests over them.
//!
//! Every member of a group tests every candidate of its group (a few hundred in 3D, a quarter
//! of them kept). The candidates' positions are gathered once a group as one column a
//! coordinate (struct of arrays, with one value a candidate beside them), so that a member's
//! squared distances are computed four candidates at a time (`wide`'s f64x4: two SSE2 operations
//! on the baseline x86-64), and which of the four pass is a 4-bit mask, by which [`pack`]
//! moves the passing ones to the head of the caller's buffers. Each squared distance is the same
//! expression, in the same order, as [`Vector::norm2`] of the difference (member minus
//! candidate, component by component, the squares summed from x), each lane an IEEE operation
//! of its own, so every test and every r^2 handed on has the bits of the scalar code.

use wide::{CmpLt, f64x4};

use crate::space::Vector;

/// Candidates a block (the lanes of an f64x4).
pub const LANES: usize = 4;

/// Writes a block's entries to the slots from `kept` on, each entry's place (`first + lane`)
/// in `places` and its squared distance in `dist`, advancing `kept` past those whose bit of
/// `mask` is set: the passing ones land at the head, in order, and the others are overwritten
/// (or lie beyond the head). Branch-free, since which candidates pass follows no pattern a
/// branch predictor learns (a branch a passing entry, tried, ran ~14% slower on cloud-3d for
/// 17% fewer instructions). The buffers hold at least the scanned length rounded up to a whole
/// block: `kept` never passes the place of the entry being written.
#[inline]
pub fn pack(places: &mut [u32], dist: &mut [f64], kept: &mut usize, first: usize, mask: usize, d: [f64; LANES]) {
    let n = places.len().min(dist.len());
    let Some(last) = n.checked_sub(1) else { return };
    for (lane, &dl) in d.iter().enumerate() {
        // kept <= first + lane < n: the clamp changes nothing but drops the bounds checks
        let at = (*kept).min(last);
        places[at] = (first + lane) as u32;
        dist[at] = dl;
        *kept += (mask >> lane) & 1;
    }
}

/// Positions as columns, and one value an entry: `xyz[k][c]` is coordinate k of entry c (the
/// first `V::DIM` columns are used) and `val[c]` its value. Every column is padded with NaN to
/// a whole block, so no test of a padding entry passes (a NaN compares false). Buffers that are
/// rewritten, not freed, between groups.
#[derive(Clone, Debug, Default)]
pub struct Columns {
    xyz: [Vec<f64>; 3],
    val: Vec<f64>,
    len: usize,
}

impl Columns {
    /// Sets entry c to `entry(items[c])` (its position and value) for every c: the columns then
    /// hold `items.len()` entries.
    #[inline]
    pub fn gather<V: Vector>(&mut self, items: &[u32], entry: impl Fn(u32) -> (V, f64)) {
        let n = items.len();
        let padded = n.next_multiple_of(LANES);
        for c in self.xyz[..V::DIM].iter_mut().chain([&mut self.val]) {
            c.resize(padded, f64::NAN);
            c[n..].fill(f64::NAN);
        }
        self.len = n;
        let [x, y, z] = &mut self.xyz;
        let val = &mut self.val;
        match V::DIM {
            1 => {
                for ((a, v), &j) in x.iter_mut().zip(val.iter_mut()).zip(items) {
                    let (p, w) = entry(j);
                    (*a, *v) = (p.get(0), w);
                }
            }
            2 => {
                for (((a, b), v), &j) in x.iter_mut().zip(y.iter_mut()).zip(val.iter_mut()).zip(items) {
                    let (p, w) = entry(j);
                    let p = p.to3();
                    (*a, *b, *v) = (p[0], p[1], w);
                }
            }
            _ => {
                for ((((a, b), c), v), &j) in
                    x.iter_mut().zip(y.iter_mut()).zip(z.iter_mut()).zip(val.iter_mut()).zip(items)
                {
                    let (p, w) = entry(j);
                    let p = p.to3();
                    (*a, *b, *c, *v) = (p[0], p[1], p[2], w);
                }
            }
        }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Number of entries rounded up to a whole block: the least that [`pack`]'s buffers hold.
    pub fn padded_len(&self) -> usize {
        self.len.next_multiple_of(LANES)
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The entries' values, by entry.
    #[inline]
    pub fn values(&self) -> &[f64] {
        &self.val[..self.len]
    }

    /// Entry `c` as a vector.
    #[inline]
    pub fn at<V: Vector>(&self, c: usize) -> V {
        let mut v = [0.0; 3];
        for (k, x) in v.iter_mut().enumerate().take(V::DIM) {
            *x = self.xyz[k][c];
        }
        V::from_slice(&v[..V::DIM])
    }

    /// Every block of four entries, in order: `block(first entry, mask, squared distances)`,
    /// with bit l of the mask set if entry first + l is below `lim` (|p - entry|^2 < lim) or, if
    /// `EITHER`, below its own value (a pair within either particle's support). The last
    /// block's padding never passes.
    #[inline]
    pub fn scan<V: Vector, const EITHER: bool>(
        &self,
        p: V,
        lim: f64,
        mut block: impl FnMut(usize, usize, [f64; LANES]),
    ) {
        let q = p.to3();
        let (qx, qy, qz, l) = (f64x4::splat(q[0]), f64x4::splat(q[1]), f64x4::splat(q[2]), f64x4::splat(lim));
        let padded = self.len.next_multiple_of(LANES);
        let (xs, _) = self.xyz[0][..padded].as_chunks::<LANES>();
        let (vs, _) = self.val[..padded].as_chunks::<LANES>();
        // the columns a dimension does not use are read as the x column (and not summed), so
        // that one loop serves every dimension
        let col = |k: usize| if k < V::DIM { &self.xyz[k][..padded] } else { &self.xyz[0][..padded] };
        let (ys, _) = col(1).as_chunks::<LANES>();
        let (zs, _) = col(2).as_chunks::<LANES>();
        for (b, (((x, y), z), v)) in xs.iter().zip(ys).zip(zs).zip(vs).enumerate() {
            let dx = qx - f64x4::from(*x);
            let mut d = dx * dx;
            if V::DIM >= 2 {
                let dy = qy - f64x4::from(*y);
                d += dy * dy;
            }
            if V::DIM >= 3 {
                let dz = qz - f64x4::from(*z);
                d += dz * dz;
            }
            let pass = if EITHER { d.cmp_lt(l) | d.cmp_lt(f64x4::from(*v)) } else { d.cmp_lt(l) };
            block(b * LANES, pass.move_mask() as usize & 15, d.to_array());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{DVec2, DVec3, V1};
    use rand::{Rng, SeedableRng};

    fn points<V: Vector>(n: usize, seed: u64) -> Vec<V> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        (0..n)
            .map(|_| V::from_slice(&[rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()][..V::DIM]))
            .collect()
    }

    /// The entries a scan passes, with their squared distances, as the solver collects them.
    fn passing<V: Vector, const EITHER: bool>(cols: &Columns, p: V, lim: f64) -> Vec<(usize, u64)> {
        let (mut places, mut dist) = (vec![u32::MAX; cols.padded_len()], vec![f64::NAN; cols.padded_len()]);
        let mut kept = 0;
        cols.scan::<V, EITHER>(p, lim, |first, mask, d| pack(&mut places, &mut dist, &mut kept, first, mask, d));
        places[..kept].iter().zip(&dist[..kept]).map(|(&c, d)| (c as usize, d.to_bits())).collect()
    }

    /// The scans against the scalar code they replace, bit for bit, at lengths around the
    /// block size, after a longer gather (the columns are rewritten, not appended to).
    fn agrees<V: Vector>() {
        let mut cols = Columns::default();
        for n in [9, 0, 1, 3, 4, 5, 63, 64, 65, 130, 301] {
            let pts = points::<V>(n, n as u64);
            let own: Vec<f64> = points::<V1>(n, 7 + n as u64).iter().map(|v| 0.2 * v.0).collect();
            // reversed items: entry c is item n - 1 - c's
            let items: Vec<u32> = (0..n as u32).rev().collect();
            cols.gather(&items, |j| (pts[n - 1 - j as usize], own[n - 1 - j as usize]));
            assert_eq!(cols.len(), n);
            assert_eq!(cols.values(), &own[..]);
            let p = points::<V>(1, 99)[0];
            for (c, q) in pts.iter().enumerate() {
                assert_eq!(cols.at::<V>(c), *q);
            }
            let d2 = |c: usize| (p - pts[c]).norm2();
            let want: Vec<(usize, u64)> = (0..n).filter(|&c| d2(c) < 0.3).map(|c| (c, d2(c).to_bits())).collect();
            assert_eq!(passing::<V, false>(&cols, p, 0.3), want, "n {n}");
            let want: Vec<(usize, u64)> =
                (0..n).filter(|&c| d2(c) < 0.1 || d2(c) < own[c]).map(|c| (c, d2(c).to_bits())).collect();
            assert_eq!(passing::<V, true>(&cols, p, 0.1), want, "n {n}");
        }
    }

    #[test]
    fn scans_agree_with_the_scalar_tests_in_every_dimension() {
        agrees::<V1>();
        agrees::<DVec2>();
        agrees::<DVec3>();
        // some pass and some do not in 3D at 301 points (the test above is not vacuous)
        let pts = points::<DVec3>(301, 301);
        let mut cols = Columns::default();
        let items: Vec<u32> = (0..301).collect();
        cols.gather(&items, |j| (pts[j as usize], 0.0));
        let kept = passing::<DVec3, false>(&cols, DVec3::splat(0.5), 0.3).len();
        assert!(kept > 30 && kept < 270, "{kept} of 301");
    }
}
