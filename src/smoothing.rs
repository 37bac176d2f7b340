//! The smoothing length, in one place: the target h = hfact (m / rho)^(1/d), the initial
//! iteration to consistency, the original method's relaxation of the evolved h, and the modern
//! Newton–Raphson solve of rho_i(h_i) h_i^d = m_i hfact^d (Price 2012, section 2.3).
//!
//! The Newton–Raphson solve over all particles uses one neighbour search with a margin for every
//! iteration of every particle; the few particles whose h leaves the searched range are searched
//! again, wider, and solved again.

use std::ops::Range;

use rayon::prelude::*;

use crate::domain::Domain;
use crate::kernel::{Kernel, Scale};
use crate::neighbours::columns;
use crate::neighbours::groups::split_groups;
use crate::neighbours::search::Search;
use crate::neighbours::{self, NeighbourList, NeighbourMethod, Point};
use crate::physics::DensitySum;
use crate::space::Vector;

/// Iterations allowed for the initial smoothing lengths.
const INITIAL_H_ITERATIONS: usize = 60;
/// Convergence of the initial smoothing lengths, max |dh / h|.
const INITIAL_H_TOLERANCE: f64 = 1e-4;
/// The initial iteration changes h per iteration by a factor between this and [`INITIAL_H_GROW`], so that an
/// isolated particle (whose h has no fixed point) stays bounded.
pub const INITIAL_H_SHRINK: f64 = 0.7;
/// The largest factor of the initial iteration (see [`INITIAL_H_SHRINK`]).
pub const INITIAL_H_GROW: f64 = 1.3;

/// The smoothing length h = hfact (m / rho)^(1/d) of a particle of mass `m` at density `rho`.
#[inline]
pub fn target(hfact: f64, m: f64, rho: f64, dim: usize) -> f64 {
    hfact * (m / rho).powf(1.0 / dim as f64)
}

/// The density estimate of particle i at smoothing length `h` over `neighbours` (any superset of
/// the particles inside its support, sorted by index): rho, d rho / dh and the count.
#[inline]
pub fn density_sum<V: Vector, K: Kernel>(i: usize, h: f64, pos: &[V], mass: &[f64], neighbours: &[u32]) -> DensitySum {
    density_sum_in::<V, K>(&Domain::Free, i, h, pos, mass, neighbours)
}

/// [`density_sum`] in `domain` (the minimum-image separations of a periodic box).
#[inline]
pub fn density_sum_in<V: Vector, K: Kernel>(
    domain: &Domain<V>,
    i: usize,
    h: f64,
    pos: &[V],
    mass: &[f64],
    neighbours: &[u32],
) -> DensitySum {
    let d = V::DIM;
    let pi = pos[i];
    let support2 = (K::SUPPORT * h) * (K::SUPPORT * h);
    let scale = Scale::new::<K>(h, d);
    let mut s = DensitySum::default();
    for &j in neighbours {
        let j = j as usize;
        let r2 = domain.delta(pi, pos[j]).norm2();
        if r2 >= support2 {
            continue;
        }
        let r = r2.sqrt();
        s.rho += mass[j] * K::w_with(r, h, &scale, d);
        s.drho_dh += mass[j] * K::dw_dh_with(r, h, &scale, d);
        s.count += 1;
    }
    s
}

/// The candidates of one particle within a radius, with their squared distances and masses
/// side by side: the Newton–Raphson solve sums over them several times, and reading two
/// contiguous arrays costs less than gathering positions by index each time (measured below in
/// the loops' commit). The sums over it are the same bits as [`density_sum`] over `idx`. The
/// solve searches [`MARGIN`] supports at the h a particle starts from, and a wider search when
/// its h leaves them.
///
/// The entries are indices (ascending), |r_i - r_j|^2 (length^2) and m_j (mass), in the first
/// `len` slots of buffers that only grow. A list is rewritten in place each particle, so its
/// buffers are not cut and zeroed again each time (that was a memset of up to ~8 KB a particle:
/// ~425 candidates of 20 B each in sedov-3d).
#[derive(Clone, Debug, Default)]
pub struct Near {
    idx: Vec<u32>,
    r2: Vec<f64>,
    m: Vec<f64>,
    len: usize,
}

impl Near {
    /// Buffers of at least `n` slots each, as three slices of exactly `n` (inlined, so that the
    /// loops writing them know their length).
    #[inline]
    fn slots(&mut self, n: usize) -> (&mut [u32], &mut [f64], &mut [f64]) {
        if self.idx.len() < n {
            self.idx.resize(n, 0);
            self.r2.resize(n, 0.0);
            self.m.resize(n, 0.0);
        }
        (&mut self.idx[..n], &mut self.r2[..n], &mut self.m[..n])
    }

    /// Keeps the `candidates` (sorted) within `radius` of particle i: the exact gather test
    /// |r_j - r_i|^2 < radius^2 every search shares (as [`within`]), with the minimum-image
    /// separation in a periodic `domain`.
    #[inline]
    pub fn fill<V: Vector>(
        &mut self,
        domain: &Domain<V>,
        i: usize,
        radius: f64,
        pos: &[V],
        mass: &[f64],
        candidates: &[u32],
    ) {
        let p = pos[i];
        let lim = radius * radius;
        let (idx, r2s, ms) = self.slots(candidates.len());
        let mut kept = 0;
        for &j in candidates {
            let r2 = domain.delta(p, pos[j as usize]).norm2();
            if r2 < lim {
                idx[kept] = j;
                r2s[kept] = r2;
                ms[kept] = mass[j as usize];
                kept += 1;
            }
        }
        self.len = kept;
    }

    /// [`Near::fill`] from candidates whose positions and masses were gathered beside them
    /// (entry c of `cpos`, with its mass as the entry's value, is `candidates[c]`): four
    /// candidates at a time ([`columns`]), the same bits as the scalar test.
    #[inline]
    pub fn fill_from<V: Vector>(&mut self, p: V, radius: f64, candidates: &[u32], cpos: &columns::Columns) {
        let lim = radius * radius;
        self.len = 0;
        // one gathered entry a candidate; cut to one length all the same, which lets the
        // compiler drop the bounds checks of the loop below (0.12 G instructions on cloud-3d)
        debug_assert_eq!(candidates.len(), cpos.len(), "one gathered entry a candidate");
        let n = candidates.len().min(cpos.len());
        let (candidates, cmass) = (&candidates[..n], &cpos.values()[..n]);
        // the places of the kept candidates first, then their indices and masses: the scan's
        // writes are two a candidate, branch-free (see `columns::pack`)
        let (idx, r2s, ms) = self.slots(cpos.padded_len());
        let mut kept = 0usize;
        cpos.scan::<V, false>(p, lim, |first, mask, d2| columns::pack(idx, r2s, &mut kept, first, mask, d2));
        for (j, m) in idx[..kept].iter_mut().zip(&mut ms[..kept]) {
            let c = *j as usize;
            *j = candidates[c];
            *m = cmass[c];
        }
        self.len = kept;
    }

    /// The entries, as (indices, squared distances, masses), in order.
    #[inline]
    pub fn entries(&self) -> (&[u32], &[f64], &[f64]) {
        (&self.idx[..self.len], &self.r2[..self.len], &self.m[..self.len])
    }

    /// Number of candidates kept.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether none is.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The density sum at `h` over these candidates (see [`density_sum`]).
    #[inline]
    pub fn density<K: Kernel>(&self, h: f64, d: usize) -> DensitySum {
        let support2 = (K::SUPPORT * h) * (K::SUPPORT * h);
        let scale = Scale::new::<K>(h, d);
        let mut s = DensitySum::default();
        let (_, r2s, ms) = self.entries();
        for (&r2, &m) in r2s.iter().zip(ms) {
            if r2 >= support2 {
                continue;
            }
            let r = r2.sqrt();
            s.rho += m * K::w_with(r, h, &scale, d);
            s.drho_dh += m * K::dw_dh_with(r, h, &scale, d);
            s.count += 1;
        }
        s
    }
}

/// How [`initial`]'s sums are spread over processes: `mine(g)` says whether group g is this
/// process's to sum, and `share` fills in the others' sums after each iteration (in one
/// process: every group, and nothing). Every process then updates every h alike.
pub struct Spread<'a> {
    /// Whether group g (an index into the groups) is this process's.
    pub mine: &'a (dyn Fn(usize) -> bool + Sync),
    /// Gives this process the sums of every other's groups.
    pub share: &'a dyn Fn(&mut [DensitySum]),
}

/// Iterates h = hfact (m / rho(h))^(1/d) to consistency, each step by a factor between
/// [`INITIAL_H_SHRINK`] and [`INITIAL_H_GROW`]; returns the densities and neighbour counts of the
/// last iteration (at the h before its update). One candidate query serves each group of
/// `groups` (contiguous index ranges covering every index, spatially compact for the query to
/// be small): the sums are the same bits as a query a particle, since each is over a sorted
/// superset with the exact test (the per-particle queries took 7% of a 56^3 sedov-3d run).
pub fn initial<V: Point, K: Kernel>(
    method: NeighbourMethod,
    domain: &Domain<V>,
    pos: &[V],
    mass: &[f64],
    h: &mut [f64],
    hfact: f64,
    groups: &[Range<usize>],
    spread: &Spread<'_>,
) -> Vec<DensitySum> {
    let d = V::DIM;
    let mut sums = vec![DensitySum::default(); pos.len()];
    // the positions stay: one index serves every iteration (each query's candidates are a
    // sorted superset, and density_sum applies the same exact test r < SUPPORT h as a gather)
    let radius: Vec<f64> = h.iter().map(|h| K::SUPPORT * h).collect();
    let search = Search::build(method, pos, &radius).with_domain(*domain);
    for _ in 0..INITIAL_H_ITERATIONS {
        let hs = &*h;
        split_groups(&mut sums, groups).into_par_iter().zip(groups.par_iter()).enumerate().for_each_init(
            || (search.scratch(), Vec::new()),
            |(scratch, out), (gi, (gs, g))| {
                if !(spread.mine)(gi) {
                    return;
                }
                // a group straddling a face counts its members as their copies nearest the first
                let Some(bounds) = domain.bounds_of(pos[g.clone()].iter().copied()).get() else { return };
                let (center, half) = bounds.sphere();
                let reach = g.clone().map(|i| K::SUPPORT * hs[i]).fold(0.0, f64::max);
                search.gather(scratch, &center, half + reach, out);
                for (s, i) in gs.iter_mut().zip(g.clone()) {
                    *s = density_sum_in::<V, K>(domain, i, hs[i], pos, mass, out);
                }
            },
        );
        (spread.share)(&mut sums);
        let worst = h
            .par_iter_mut()
            .zip(sums.par_iter())
            .zip(mass.par_iter())
            .map(|((h, s), m)| {
                let next = target(hfact, *m, s.rho, d).clamp(INITIAL_H_SHRINK * *h, INITIAL_H_GROW * *h);
                let change = ((next - *h) / *h).abs();
                *h = next;
                if s.count > 1 { change } else { 0.0 }
            })
            .reduce(|| 0.0, f64::max);
        if worst < INITIAL_H_TOLERANCE {
            break;
        }
    }
    sums
}

/// The original method's relaxation of an evolved h toward hfact (m / rho)^(1/d), by the fraction
/// `zeta` of the gap (using the last density). A particle with no neighbour has no consistent h:
/// it is left to dh/dt.
#[inline]
pub fn relax(h: f64, hfact: f64, m: f64, rho: f64, neighbours: u32, dim: usize, zeta: f64) -> f64 {
    if neighbours > 1 { h + zeta * (target(hfact, m, rho, dim) - h) } else { h }
}

/// Outcome of the smoothing-length solve of one particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HOutcome {
    /// |dh/h| reached the tolerance inside the bracket.
    Converged,
    /// The root lies above the search limit: widen the search and retry.
    NeedsLarger,
    /// The root lies below half the starting h: retry from there.
    NeedsSmaller,
}

/// Iterations allowed per particle (bisection alone halves the bracket 50 times).
const H_ITERATIONS: usize = 60;

/// Solves rho(h) h^d = m hfact^d for particle i over `candidates` (a superset of its
/// neighbours, all within `h_limit * SUPPORT`), by Newton–Raphson on
/// f(h) = rho_sum(h) - m (hfact / h)^d with bisection when a step leaves the bracket
/// (Price 2012, eqs. 10–11). The bracket is [h_start / 2, h_limit].
pub fn solve_h<V: Vector, K: Kernel>(
    i: usize,
    h_start: f64,
    h_limit: f64,
    hfact: f64,
    tolerance: f64,
    pos: &[V],
    mass: &[f64],
    candidates: &[u32],
) -> (f64, HOutcome) {
    let mut near = Near::default();
    near.fill(&Domain::Free, i, f64::INFINITY, pos, mass, candidates);
    solve_near::<K>(h_start, h_limit, hfact, tolerance, mass[i], V::DIM, &near)
}

/// [`solve_h`] over candidates already gathered with their distances ([`Near`]), for a particle
/// of mass `m` in `d` dimensions.
pub fn solve_near<K: Kernel>(
    h_start: f64,
    h_limit: f64,
    hfact: f64,
    tolerance: f64,
    m: f64,
    d: usize,
    near: &Near,
) -> (f64, HOutcome) {
    let di = d as i32;
    let target = m * hfact.powi(di);
    let f = |h: f64| -> (f64, f64) {
        let s = near.density::<K>(h, d);
        let rho_h = target / h.powi(di);
        (s.rho - rho_h, s.drho_dh + d as f64 * rho_h / h)
    };
    // the caller guarantees 0 < h_start < h_limit; keep the bracket ordered regardless
    let (lo0, hi0) = (0.5 * h_start, h_limit.max(h_start));
    let (mut lo, mut hi) = (lo0, hi0);
    let mut h = h_start.clamp(lo, hi);
    for _ in 0..H_ITERATIONS {
        let (fv, dfv) = f(h);
        // f < 0: too little mass inside 2h for this h, so h must grow
        if fv < 0.0 {
            lo = h;
        } else {
            hi = h;
        }
        let mut next = if dfv != 0.0 { h - fv / dfv } else { f64::NAN };
        if !(next.is_finite() && next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let change = ((next - h) / h).abs();
        h = next;
        if change < tolerance || hi - lo < tolerance * h {
            break;
        }
    }
    let outcome = if hi0 - h < tolerance * h {
        HOutcome::NeedsLarger
    } else if h - lo0 < tolerance * h {
        HOutcome::NeedsSmaller
    } else {
        HOutcome::Converged
    };
    (h, outcome)
}

/// Search radius of the first pass, in units of SUPPORT * h (h may grow by this much a step;
/// a particle whose h grows more is solved again over a wider search). Stop 44 measured 1.25,
/// 1.1 and 1.05 on sedov-3d at 32^3 to t = 0.05 (callgrind, 1 thread, with stop 42's core
/// lists still in): 31.43, 29.90 and 29.25 G instructions, and not one particle needed the
/// wider search at any of them (the solve's instructions the same to the last one); the
/// density pass's candidates fall with the group's search radius and its lists with the cube
/// of the margin. At 1.05 the core was the whole list, and without it 28.77 G.
pub const MARGIN: f64 = 1.05;
/// Each retry widens the search by this factor.
pub const WIDEN: f64 = 1.6;
/// Retries before a particle keeps its last h (widening up to 1.6^8 = 43x). A particle alone in
/// vacuum has no consistent h at all: its h grows each evaluation until neighbours come inside.
pub const MAX_ROUNDS: usize = 8;

/// Keeps the indices of `candidates` within `radius` of particle i, in order, into `out`
/// (cleared): the exact gather test |r_j - r_i|^2 < radius^2 every search shares.
#[inline]
pub fn within<V: Vector>(i: usize, radius: f64, pos: &[V], candidates: &[u32], out: &mut Vec<u32>) {
    let p = pos[i];
    let r2 = radius * radius;
    out.clear();
    out.extend(candidates.iter().copied().filter(|&j| (pos[j as usize] - p).norm2() < r2));
}

/// The Newton–Raphson h of particle i (mass `m`, `d` dimensions), exactly as [`solve_all`]
/// finds it, for one particle. `near` holds the particles within SUPPORT * MARGIN * `h_start`
/// of it; `wider(r, out)` fills `out` with those within `r`. Returns the final h and which list
/// covers its support (every particle with r < SUPPORT h, and maybe more): `near`, or `spare`
/// (then `true`), filled by a wider search. `h_start` must be positive and finite.
#[allow(clippy::too_many_arguments)]
pub fn solve_one<K: Kernel>(
    h_start: f64,
    hfact: f64,
    tolerance: f64,
    m: f64,
    d: usize,
    near: &Near,
    mut wider: impl FnMut(f64, &mut Near),
    spare: &mut Near,
) -> (f64, bool) {
    let limit = MARGIN * h_start;
    let (mut h, outcome) = solve_near::<K>(h_start, limit, hfact, tolerance, m, d, near);
    // the retries: (h to start from, new limit), as solve_all's rounds
    let mut next = match outcome {
        HOutcome::Converged => None,
        HOutcome::NeedsLarger => {
            h = h_start;
            Some((limit, limit * WIDEN))
        }
        HOutcome::NeedsSmaller => {
            h = h_start;
            Some((0.5 * h_start, limit))
        }
    };
    let mut alone = false;
    for _ in 0..MAX_ROUNDS {
        let Some((start, l)) = next else { break };
        wider(K::SUPPORT * l, spare);
        alone = spare.len() <= 1;
        let (hn, outcome) = solve_near::<K>(start, l, hfact, tolerance, m, d, spare);
        h = hn;
        next = match outcome {
            HOutcome::Converged => None,
            HOutcome::NeedsLarger => Some((l, l * WIDEN)),
            HOutcome::NeedsSmaller => Some((0.5 * hn, l)),
        };
    }
    // still unsolved after the widest search and alone: keep the h it came with (see solve_all)
    if next.is_some() && alone {
        h = h_start;
    }
    if h > limit {
        wider(K::SUPPORT * h, spare);
        (h, true)
    } else {
        (h, false)
    }
}

/// Solves h_i for every particle and returns the exact gather lists (r < SUPPORT h_i): the
/// reference for the group loops, which solve each particle with [`solve_one`].
pub fn solve_all<V: Point, K: Kernel>(
    method: NeighbourMethod,
    pos: &[V],
    mass: &[f64],
    h: &mut [f64],
    hfact: f64,
    tolerance: f64,
    rho_prev: &[f64],
) -> NeighbourList {
    let n = pos.len();
    // The integrator's predictor h + dt dh/dt can go negative under strong compression: restart
    // such a particle from the last density's hfact (m / rho)^(1/d) instead.
    for i in 0..n {
        if !(h[i].is_finite() && h[i] > 0.0) {
            let guess = target(hfact, mass[i], rho_prev[i], V::DIM);
            h[i] = if guess.is_finite() && guess > 0.0 { guess } else { f64::MIN_POSITIVE.sqrt() };
        }
    }
    let h_start: Vec<f64> = h.to_vec();
    let limit: Vec<f64> = h.iter().map(|h| MARGIN * h).collect();
    let radius: Vec<f64> = limit.iter().map(|l| K::SUPPORT * l).collect();
    let candidates = neighbours::gather(method, pos, &radius);
    let results: Vec<(f64, HOutcome)> = (0..n)
        .into_par_iter()
        .map(|i| solve_h::<V, K>(i, h[i], limit[i], hfact, tolerance, pos, mass, candidates.of(i)))
        .collect();
    // particles to search again: (index, h to start from, new limit)
    let mut retry: Vec<(usize, f64, f64)> = Vec::new();
    for (i, &(hn, outcome)) in results.iter().enumerate() {
        match outcome {
            HOutcome::Converged => h[i] = hn,
            HOutcome::NeedsLarger => retry.push((i, limit[i], limit[i] * WIDEN)),
            HOutcome::NeedsSmaller => retry.push((i, 0.5 * h[i], limit[i])),
        }
    }
    let mut alone = vec![false; n];
    for _ in 0..MAX_ROUNDS {
        if retry.is_empty() {
            break;
        }
        let subset: Vec<(usize, f64)> = retry.iter().map(|&(i, _, l)| (i, K::SUPPORT * l)).collect();
        let lists = neighbours::gather_subset(pos, &subset);
        let solved: Vec<(f64, HOutcome)> = retry
            .par_iter()
            .zip(lists.par_iter())
            .map(|(&(i, start, l), cand)| solve_h::<V, K>(i, start, l, hfact, tolerance, pos, mass, cand))
            .collect();
        let mut next = Vec::new();
        for ((&(i, _, l), (hn, outcome)), cand) in retry.iter().zip(solved).zip(&lists) {
            alone[i] = cand.len() <= 1;
            match outcome {
                HOutcome::Converged => h[i] = hn,
                HOutcome::NeedsLarger => {
                    h[i] = hn;
                    next.push((i, l, l * WIDEN));
                }
                HOutcome::NeedsSmaller => {
                    h[i] = hn;
                    next.push((i, 0.5 * hn, l));
                }
            }
        }
        retry = next;
    }
    // Still alone after the widest search: no neighbour within 43x its h, so no consistent h
    // exists; keep the h it came with rather than inflate it (which would drain a barotropic
    // particle's energy K rho^(gamma-1)/(gamma-1) to nothing: one particle lost 93-99.97%).
    for &(i, _, _) in &retry {
        if alone[i] {
            h[i] = h_start[i];
        }
    }
    // exact gather lists at the final h: filter the first search where it still covers 2h
    let radius: Vec<f64> = h.iter().map(|h| K::SUPPORT * h).collect();
    // rows whose final h outgrew the first search are searched again at exactly 2h
    let wider: Vec<(usize, f64)> = (0..n).filter(|&i| h[i] > limit[i]).map(|i| (i, radius[i])).collect();
    let mut row_of: Vec<Option<Vec<u32>>> = vec![None; n];
    for (&(i, _), row) in wider.iter().zip(neighbours::gather_subset(pos, &wider)) {
        row_of[i] = Some(row);
    }
    neighbours::build_rows(n, |i, out| {
        if let Some(row) = &row_of[i] {
            out.extend_from_slice(row);
            return;
        }
        let p = pos[i];
        let r2 = radius[i] * radius[i];
        out.extend(candidates.of(i).iter().copied().filter(|&j| (pos[j as usize] - p).norm2() < r2));
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, WendlandC2};
    use crate::space::{DVec2, DVec3};
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    /// A dense clump inside a thin cloud: h spans more than 10x.
    fn multiscale<V: Point>(n: usize, seed: u64) -> (Vec<V>, Vec<f64>) {
        let mut rng = Pcg64::seed_from_u64(seed);
        let pos = (0..n)
            .map(|i| {
                let scale = if i % 2 == 0 { 0.05 } else { 1.0 };
                let c: Vec<f64> = (0..V::DIM).map(|_| rng.random_range(-1.0..1.0) * scale).collect();
                V::from_slice(&c)
            })
            .collect();
        (pos, vec![1.0 / n as f64; n])
    }

    fn check<V: Point, K: Kernel>(hfact: f64) {
        let tol = 1e-4;
        let (pos, mass) = multiscale::<V>(1500, 3);
        // a poor first guess, uniform: the solver must move h both ways by large factors
        let mut h = vec![0.1; pos.len()];
        let rho = vec![1.0; pos.len()];
        for _ in 0..6 {
            solve_all::<V, K>(NeighbourMethod::Kdtree, &pos, &mass, &mut h, hfact, tol, &rho);
        }
        let gather = solve_all::<V, K>(NeighbourMethod::Kdtree, &pos, &mass, &mut h, hfact, tol, &rho);
        let (hmin, hmax) = h.iter().fold((f64::INFINITY, 0.0f64), |a, &x| (a.0.min(x), a.1.max(x)));
        assert!(hmax / hmin > 10.0, "multi-scale: h from {hmin} to {hmax}");
        let d = V::DIM as i32;
        let mut worst: f64 = 0.0;
        for i in 0..pos.len() {
            let s = density_sum::<V, K>(i, h[i], &pos, &mass, gather.of(i));
            let want = mass[i] * hfact.powi(d);
            let got = s.rho * h[i].powi(d);
            // d ln(rho h^d) / d ln h = d Omega: the constraint error as an error in h
            let omega = 1.0 + h[i] / (d as f64 * s.rho) * s.drho_dh;
            worst = worst.max(((got - want) / want).abs() / (d as f64 * omega));
        }
        assert!(worst < tol, "{}D {}: h off its constraint by {worst:e} (relative)", V::DIM, K::NAME);
    }

    #[test]
    fn newton_raphson_h_satisfies_its_constraint_2d() {
        check::<DVec2, CubicSpline>(1.2);
        check::<DVec2, WendlandC2>(1.3);
    }

    #[test]
    fn newton_raphson_h_satisfies_its_constraint_3d() {
        check::<DVec3, CubicSpline>(1.2);
    }
}
