//! Particle storage: the state every scheme shares, one [`Particle`] a particle (a scheme keeps
//! its own per-particle fields beside it, in the same order), and the Morton (Z-order) re-sort
//! that keeps neighbours close in memory.

use crate::space::{Bounds, Vector};

/// The state of one particle that every scheme shares (units: simulation units). Every field is
/// kept in a checkpoint (serde), so a field added here is restored with the rest.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound = "V: Vector")]
pub struct Particle<V> {
    /// Position (length).
    pub pos: V,
    /// Velocity (length / time).
    pub vel: V,
    /// Acceleration from the last force evaluation (length / time^2).
    pub acc: V,
    /// Mass.
    pub mass: f64,
    /// Smoothing length h (length).
    pub h: f64,
    /// dh/dt from the last force evaluation (length / time).
    pub dhdt: f64,
    /// Density from the last density pass (mass / length^d).
    pub rho: f64,
    /// Pressure.
    pub pressure: f64,
    /// Sound speed (length / time).
    pub sound: f64,
    /// Maximum signal speed over the neighbours, for the Courant condition (length / time).
    pub vsig: f64,
    /// Internal energy per unit mass (velocity^2); 0 and never evolved without an energy equation.
    pub u: f64,
    /// du/dt (velocity^2 / time); 0 without an energy equation.
    pub dudt: f64,
    /// Stable identity: the index at creation, kept through re-sorts.
    pub id: u32,
    /// Neighbours inside the particle's own support, itself included.
    pub neighbours: u32,
}

impl<V: Vector> Particle<V> {
    /// A particle at `pos` with `vel`, `mass`, smoothing length `h` and internal energy `u`;
    /// everything derived is zero.
    pub fn new(id: u32, pos: V, vel: V, mass: f64, h: f64, u: f64) -> Self {
        Particle { pos, vel, mass, h, u, id, ..Default::default() }
    }
}

/// The permutation that sorts `pos` into Morton (Z-order) order over their bounding box: new
/// index k holds old index `perm[k]`. Ties are broken by index, so the order is deterministic.
pub fn morton_order<V: Vector>(pos: impl Iterator<Item = V> + Clone) -> Vec<usize> {
    morton_sort(pos).0
}

/// [`morton_order`] and the sorted Morton keys (`63 / d` bits a dimension, interleaved from the
/// most significant bit), from which the octree leaves of the sorted particles follow.
pub fn morton_sort<V: Vector>(pos: impl Iterator<Item = V> + Clone) -> (Vec<usize>, Vec<u64>) {
    let frame = MortonFrame::of(pos.clone());
    let mut keys: Vec<(u64, u32)> = pos.enumerate().map(|(i, p)| (frame.key(&p), i as u32)).collect();
    keys.sort_unstable();
    (keys.iter().map(|k| k.1 as usize).collect(), keys.iter().map(|k| k.0).collect())
}

/// The box over which Morton keys are taken ([`morton_sort`], and the leaf tree's splits).
#[derive(Clone, Copy, Debug)]
pub struct MortonFrame {
    lo: [f64; 3],
    span: [f64; 3],
    dim: usize,
    /// [`morton_bits`] of `dim`, and the largest coordinate 2^bits - 1.
    bits: u32,
    scale: f64,
}

impl MortonFrame {
    /// The bounding box of `pos`.
    pub fn of<V: Vector>(pos: impl Iterator<Item = V>) -> Self {
        let d = V::DIM;
        let mut bounds = Bounds::<V>::default();
        pos.for_each(|p| bounds.add(p));
        let (lo, hi) = bounds.corners();
        let mut span = [0.0; 3];
        for k in 0..d {
            span[k] = (hi[k] - lo[k]).max(f64::MIN_POSITIVE);
        }
        let bits = morton_bits(d);
        MortonFrame { lo, span, dim: d, bits, scale: ((1u64 << bits) - 1) as f64 }
    }

    /// The Morton key of `p` ([`morton_bits`] bits a dimension, interleaved from the most
    /// significant bit; positions outside the box clamp to its faces).
    #[inline]
    pub fn key<V: Vector>(&self, p: &V) -> u64 {
        let d = self.dim;
        let mut c = [0u64; 3];
        for k in 0..d {
            c[k] = (((p.get(k) - self.lo[k]) / self.span[k]).clamp(0.0, 1.0) * self.scale) as u64;
        }
        let mut key = 0u64;
        for b in (0..self.bits).rev() {
            for ck in c.iter().take(d) {
                key = (key << 1) | ((ck >> b) & 1);
            }
        }
        key
    }
}

/// Bits of a Morton key a dimension, in `d` dimensions.
pub fn morton_bits(dim: usize) -> u32 {
    63 / dim as u32
}

/// Reorders `v` so that new index k holds old index `perm[k]` (a no-op for an empty `v`), in
/// place: one cycle of the permutation at a time, with a bit a particle to mark the cycles done,
/// instead of a second copy of `v` (the clocks of individual stepping are ~220 B a particle).
pub fn permute<T: Copy>(v: &mut [T], perm: &[usize]) {
    if v.is_empty() {
        return;
    }
    assert_eq!(v.len(), perm.len(), "a permutation of {} items applied to {}", perm.len(), v.len());
    let mut done = vec![0u64; v.len().div_ceil(64)];
    for start in 0..v.len() {
        if done[start / 64] >> (start % 64) & 1 == 1 {
            continue;
        }
        let first = v[start];
        let mut k = start;
        loop {
            done[k / 64] |= 1 << (k % 64);
            let next = perm[k];
            if next == start {
                v[k] = first;
                break;
            }
            assert!(done[next / 64] >> (next % 64) & 1 == 0, "not a permutation: {next} appears twice");
            v[k] = v[next];
            k = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::permute;
    use rand::seq::SliceRandom;
    use rand::{Rng, SeedableRng};

    #[test]
    fn permute_in_place_matches_a_gathered_copy() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        for n in [1usize, 2, 3, 63, 64, 65, 1000] {
            for _ in 0..4 {
                let mut perm: Vec<usize> = (0..n).collect();
                perm.shuffle(&mut rng);
                let v: Vec<u64> = (0..n).map(|_| rng.random()).collect();
                let expected: Vec<u64> = perm.iter().map(|&k| v[k]).collect();
                let mut w = v.clone();
                permute(&mut w, &perm);
                assert_eq!(w, expected, "n = {n}");
            }
        }
        // one long cycle and the identity
        let n = 10;
        let cycle: Vec<usize> = (0..n).map(|k| (k + 1) % n).collect();
        let mut w: Vec<usize> = (0..n).collect();
        permute(&mut w, &cycle);
        assert_eq!(w, cycle);
        let id: Vec<usize> = (0..n).collect();
        permute(&mut w, &id);
        assert_eq!(w, cycle);
        let mut empty: Vec<u8> = Vec::new();
        permute(&mut empty, &id);
        assert!(empty.is_empty());
    }

    #[test]
    #[should_panic(expected = "not a permutation")]
    fn permute_refuses_a_repeated_index() {
        let mut w = vec![1, 2, 3];
        permute(&mut w, &[1, 1, 0]);
    }
}
