//! One scene over several processes (MPI ranks, the cargo feature `mpi`): the machinery that
//! splits each pass's groups between the ranks and gives every rank what the others computed.
//!
//! The first slice of distribution, replicated state: every rank holds every particle and makes
//! the same calls in the same order (the step's control flow depends only on the state, which
//! is the same bits everywhere). The density and force passes, most of a step's work, are cut
//! into one contiguous range of groups a rank ([`shares`], balanced by active particles, the
//! particle updates); each rank evaluates its range exactly as one process would and the ranks
//! then exchange their ranges ([`Ranks::all_gather`]). Every sum is the one-process sum in the
//! one-process order, so a run on R ranks gives the bits of one. Individual stepping's pair
//! exchange and the set-up's h iteration are cut the same way. The rest of a step (drift,
//! prediction, kicks, clocks, the neighbour index) runs on every rank; memory per rank does not
//! shrink.
//!
//! Without the feature, or on one rank, [`ranks`] is the single process and nothing is sent.

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::Signal;

/// The ranks of a run as the passes use them. Every method is collective: each rank calls it at
/// the same point of the same step.
pub trait Ranks: Send + Sync {
    /// This process's rank (0 is the lead: it prints, records and writes).
    fn rank(&self) -> usize;
    /// How many ranks.
    fn size(&self) -> usize;
    /// Every rank's `mine`, in rank order (this rank's included).
    fn all_gather(&self, mine: &[u8]) -> Vec<Vec<u8>>;
    /// Each element the largest over the ranks.
    fn max_u8(&self, v: &mut [u8]);
    /// Each element the smallest over the ranks.
    fn min_u8(&self, v: &mut [u8]);
    /// The largest `x` over the ranks.
    fn max_u64(&self, x: u64) -> u64;
}

/// One process.
struct Alone;

impl Ranks for Alone {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        vec![mine.to_vec()]
    }
    fn max_u8(&self, _: &mut [u8]) {}
    fn min_u8(&self, _: &mut [u8]) {}
    fn max_u64(&self, x: u64) -> u64 {
        x
    }
}

static RANKS: OnceLock<Box<dyn Ranks>> = OnceLock::new();

/// The ranks of this process's run (one process unless [`join`] was called).
pub fn ranks() -> &'static dyn Ranks {
    RANKS.get().map_or(&Alone, |r| r.as_ref())
}

/// Makes `r` the ranks of every later pass (once per process, before any scene is built;
/// `false` if ranks were already joined).
pub fn join(r: Box<dyn Ranks>) -> bool {
    RANKS.set(r).is_ok()
}

/// Whether this process is the lead (rank 0, or the only one).
pub fn is_lead() -> bool {
    ranks().rank() == 0
}

/// The signal any rank has received, the same on every rank (the largest number): the ranks
/// stop at the same step.
pub fn agree(signal: Option<Signal>) -> Option<Signal> {
    let r = ranks();
    if r.size() == 1 {
        return signal;
    }
    let n = r.max_u64(signal.map_or(0, |s| s.number() as u64));
    Signal::from_number(n as i32)
}

/// `groups` cut into `size` contiguous ranges (rank r's is `[r]`) of about equal `weight` (a
/// group's active particles): range r takes each next group whose middle lies within (r + 1) /
/// size of the total weight, so no range is more than half a group from its fair part. Integer
/// arithmetic only, so every rank cuts alike.
pub fn shares(groups: usize, weight: impl Fn(usize) -> usize, size: usize) -> Vec<Range<usize>> {
    let w: Vec<u64> = (0..groups).map(|g| weight(g) as u64).collect();
    let total: u64 = w.iter().sum();
    let mut out = Vec::with_capacity(size);
    let (mut start, mut g, mut cum) = (0usize, 0usize, 0u64);
    for r in 0..size {
        // the last range takes whatever is left
        let goal = (r as u64 + 1) * total;
        while g < groups && (r + 1 == size || (2 * cum + w[g]) * size as u64 <= 2 * goal) {
            cum += w[g];
            g += 1;
        }
        out.push(start..g);
        start = g;
    }
    out
}

/// Gives every rank the items of every other: rank r has computed `items[ranges[r]]` (the
/// ranges are disjoint); afterwards each rank holds them all, with their bits.
pub fn share<T: Serialize + DeserializeOwned>(items: &mut [T], ranges: &[Range<usize>]) {
    share_where(items, ranges, |_| true);
}

/// [`share`] of the items `keep` names (the active particles of a pass: the others have not
/// changed), the same on every rank.
pub fn share_where<T: Serialize + DeserializeOwned>(
    items: &mut [T],
    ranges: &[Range<usize>],
    keep: impl Fn(usize) -> bool,
) {
    let r = ranks();
    if r.size() == 1 {
        return;
    }
    let started = Instant::now();
    let mine: Vec<&T> = ranges[r.rank()].clone().filter(|&i| keep(i)).map(|i| &items[i]).collect();
    // ahead of the items, the time of this rank's share of the pass just ended (0 after the
    // first share of a pass): every rank learns each pass's slowest rank
    let mut bytes = PENDING_NS.swap(0, Ordering::Relaxed).to_le_bytes().to_vec();
    crate::codec::encode_into(&mine, &mut bytes).unwrap_or_else(|e| panic!("sharing a pass's results: {e}"));
    drop(mine);
    let all = r.all_gather(&bytes);
    note_traffic(all.iter().map(Vec::len).sum::<usize>() - bytes.len());
    let times: Vec<u64> = all.iter().map(|b| b.first_chunk::<8>().map_or(0, |h| u64::from_le_bytes(*h))).collect();
    if times.iter().any(|&t| t > 0) {
        PASS_MAX_NS.fetch_add(times.iter().copied().max().unwrap_or(0), Ordering::Relaxed);
        PASS_SUM_NS.fetch_add(times.iter().sum(), Ordering::Relaxed);
        let mut by_rank = BUSY_NS.lock().unwrap_or_else(|e| e.into_inner());
        by_rank.resize(times.len(), 0);
        by_rank.iter_mut().zip(&times).for_each(|(b, t)| *b += t);
    }
    for (k, (got, range)) in all.iter().zip(ranges).enumerate() {
        if k == r.rank() {
            continue;
        }
        let theirs: Vec<T> = crate::codec::decode(got.get(8..).unwrap_or_default(), "a rank's results")
            .unwrap_or_else(|e| panic!("rank {k} sent: {e}"));
        let slots: Vec<usize> = range.clone().filter(|&i| keep(i)).collect();
        assert_eq!(theirs.len(), slots.len(), "rank {k} sent {} items for {} in {range:?}", theirs.len(), slots.len());
        ITEMS.fetch_add(theirs.len() as u64, Ordering::Relaxed);
        for (i, v) in slots.into_iter().zip(theirs) {
            items[i] = v;
        }
    }
    note_exchange(started);
}

/// What this process has received from the other ranks and the balance of its passes: for
/// the README's figures and the end-of-run line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Traffic {
    /// Bytes received from the other ranks.
    pub received: u64,
    /// Passes cut between the ranks.
    pub passes: u64,
    /// Sum over those passes of the largest rank's active particles.
    pub busiest: u64,
    /// Sum over those passes of all active particles.
    pub updates: u64,
    /// Items (particles' results, pairs, lists) received from the other ranks.
    pub items: u64,
    /// Seconds spent exchanging: encoding, MPI calls (waiting for the slowest rank included)
    /// and decoding.
    pub exchange_s: f64,
    /// Sums over the cut passes of the slowest rank's seconds in its share, and of every
    /// rank's: their ratio times the ranks is the balance in time pass by pass (the waits).
    pub slowest_s: f64,
    /// See `slowest_s`.
    pub shares_s: f64,
    /// Seconds in each [`Phase`], in its order.
    pub phase_s: [f64; 3],
}

impl Traffic {
    /// The busiest rank's updates over the mean rank's (1: perfect balance).
    pub fn imbalance(&self, size: usize) -> f64 {
        if self.updates == 0 { 1.0 } else { self.busiest as f64 * size as f64 / self.updates as f64 }
    }

    /// Pass by pass, the slowest rank's time in its share over the mean rank's, weighted by the
    /// passes' times (1: no rank ever waited for another's share).
    pub fn time_imbalance(&self, size: usize) -> f64 {
        if self.shares_s > 0.0 { self.slowest_s * size as f64 / self.shares_s } else { 1.0 }
    }
}

static RECEIVED: AtomicU64 = AtomicU64::new(0);
static PASSES: AtomicU64 = AtomicU64::new(0);
static BUSIEST: AtomicU64 = AtomicU64::new(0);
static UPDATES: AtomicU64 = AtomicU64::new(0);
static ITEMS: AtomicU64 = AtomicU64::new(0);
static EXCHANGE_NS: AtomicU64 = AtomicU64::new(0);
/// Every rank's time in its own shares of the cut passes, summed from the passes' headers.
static BUSY_NS: Mutex<Vec<u64>> = Mutex::new(Vec::new());
/// This rank's time in its share of the pass that has just ended, not yet sent.
static PENDING_NS: AtomicU64 = AtomicU64::new(0);
/// Sums over the cut passes of the slowest rank's time in its share, and of all ranks'.
static PASS_MAX_NS: AtomicU64 = AtomicU64::new(0);
static PASS_SUM_NS: AtomicU64 = AtomicU64::new(0);

/// Books the time since `started` as exchange time.
fn note_exchange(started: Instant) {
    EXCHANGE_NS.fetch_add(started.elapsed().as_nanos() as u64, Ordering::Relaxed);
}

/// The parts of a step timed for the lead's account of where a distributed run's time goes
/// (each rank's own shares are inside them, see [`note_busy`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The h iteration of the set-up (and of each regrowth of the box).
    Smoothing,
    /// The density and force passes, with what every rank prepares for them (views, supports,
    /// the neighbour index) and the exchange of their results.
    Passes,
    /// Individual stepping's pair exchange, with its transposition and shares.
    PairExchange,
}

static PHASE_NS: [AtomicU64; 3] = [AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0)];

/// Times a phase until dropped.
pub struct PhaseTimer {
    phase: Phase,
    started: Instant,
}

impl Drop for PhaseTimer {
    fn drop(&mut self) {
        PHASE_NS[self.phase as usize].fetch_add(self.started.elapsed().as_nanos() as u64, Ordering::Relaxed);
    }
}

/// Starts timing `phase` (booked when the timer is dropped).
pub fn time(phase: Phase) -> PhaseTimer {
    PhaseTimer { phase, started: Instant::now() }
}

/// Books the time since `started` as this rank's own work in a cut pass, sent ahead of the
/// pass's first results: what the ranks' balance in time is measured by (see [`busy_seconds`]).
pub fn note_busy(started: Instant) {
    // at least 1 ns: a zero says "no pass" to the ranks it is sent to
    PENDING_NS.store((started.elapsed().as_nanos() as u64).max(1), Ordering::Relaxed);
}

/// Every rank's seconds of own work in the cut passes so far, in rank order (as every rank
/// learnt them with the passes' results; empty in one process): the balance the cut achieved
/// in time, which its count of active particles only predicts.
pub fn busy_seconds() -> Vec<f64> {
    BUSY_NS.lock().unwrap_or_else(|e| e.into_inner()).iter().map(|&ns| ns as f64 * 1e-9).collect()
}

fn note_traffic(bytes: usize) {
    RECEIVED.fetch_add(bytes as u64, Ordering::Relaxed);
}

/// Books one cut pass: the active particles of each rank's range.
pub fn note_pass(per_rank: impl Iterator<Item = usize>) {
    let (mut max, mut sum) = (0u64, 0u64);
    for w in per_rank {
        max = max.max(w as u64);
        sum += w as u64;
    }
    PASSES.fetch_add(1, Ordering::Relaxed);
    BUSIEST.fetch_add(max, Ordering::Relaxed);
    UPDATES.fetch_add(sum, Ordering::Relaxed);
}

/// The traffic so far.
pub fn traffic() -> Traffic {
    Traffic {
        received: RECEIVED.load(Ordering::Relaxed),
        passes: PASSES.load(Ordering::Relaxed),
        busiest: BUSIEST.load(Ordering::Relaxed),
        updates: UPDATES.load(Ordering::Relaxed),
        items: ITEMS.load(Ordering::Relaxed),
        exchange_s: EXCHANGE_NS.load(Ordering::Relaxed) as f64 * 1e-9,
        slowest_s: PASS_MAX_NS.load(Ordering::Relaxed) as f64 * 1e-9,
        shares_s: PASS_SUM_NS.load(Ordering::Relaxed) as f64 * 1e-9,
        phase_s: PHASE_NS.each_ref().map(|a| a.load(Ordering::Relaxed) as f64 * 1e-9),
    }
}

/// Open MPI's `MPI_COMM_WORLD` as [`Ranks`]. The communicator handle is made afresh at each
/// call (the world's needs no state), so that the value can be shared between threads: only the
/// scene's thread calls, one call at a time (MPI_THREAD_SERIALIZED, asked at initialisation).
#[cfg(feature = "mpi")]
pub struct World {
    rank: usize,
    size: usize,
}

#[cfg(feature = "mpi")]
impl World {
    /// The world of an initialised MPI.
    pub fn new() -> World {
        use mpi::traits::Communicator;
        let w = mpi::topology::SimpleCommunicator::world();
        World { rank: w.rank() as usize, size: w.size() as usize }
    }
}

#[cfg(feature = "mpi")]
impl Default for World {
    fn default() -> Self {
        World::new()
    }
}

/// The most bytes one rank sends in one MPI call (MPI counts are 32-bit): larger messages go in
/// rounds.
#[cfg(feature = "mpi")]
const CHUNK: usize = 1 << 30;

#[cfg(feature = "mpi")]
impl Ranks for World {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn all_gather(&self, mine: &[u8]) -> Vec<Vec<u8>> {
        use mpi::datatype::PartitionMut;
        use mpi::traits::CommunicatorCollectives;
        let w = mpi::topology::SimpleCommunicator::world();
        let mut lens = vec![0u64; self.size];
        w.all_gather_into(&(mine.len() as u64), &mut lens[..]);
        let mut out: Vec<Vec<u8>> = lens.iter().map(|&l| Vec::with_capacity(l as usize)).collect();
        let rounds = lens.iter().map(|&l| (l as usize).div_ceil(CHUNK)).max().unwrap_or(0);
        for round in 0..rounds {
            let piece = |len: usize| (round * CHUNK).min(len)..((round + 1) * CHUNK).min(len);
            let counts: Vec<i32> = lens.iter().map(|&l| piece(l as usize).len() as i32).collect();
            let displs: Vec<i32> = counts
                .iter()
                .scan(0i32, |at, &c| {
                    let d = *at;
                    *at += c;
                    Some(d)
                })
                .collect();
            let mut buf = vec![0u8; counts.iter().map(|&c| c as usize).sum()];
            let send = &mine[piece(mine.len())];
            {
                let mut part = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
                w.all_gather_varcount_into(send, &mut part);
            }
            for (k, o) in out.iter_mut().enumerate() {
                let at = displs[k] as usize;
                o.extend_from_slice(&buf[at..at + counts[k] as usize]);
            }
        }
        out
    }
    fn max_u8(&self, v: &mut [u8]) {
        reduce_u8(v, mpi::collective::SystemOperation::max());
    }
    fn min_u8(&self, v: &mut [u8]) {
        reduce_u8(v, mpi::collective::SystemOperation::min());
    }
    fn max_u64(&self, x: u64) -> u64 {
        use mpi::collective::SystemOperation;
        use mpi::traits::CommunicatorCollectives;
        let started = Instant::now();
        let w = mpi::topology::SimpleCommunicator::world();
        let mut out = 0u64;
        w.all_reduce_into(&x, &mut out, SystemOperation::max());
        note_exchange(started);
        out
    }
}

/// `v` reduced elementwise by `op` over every rank, in place.
#[cfg(feature = "mpi")]
fn reduce_u8(v: &mut [u8], op: mpi::collective::SystemOperation) {
    use mpi::traits::CommunicatorCollectives;
    let started = Instant::now();
    let w = mpi::topology::SimpleCommunicator::world();
    let mine = v.to_vec();
    w.all_reduce_into(&mine[..], v, op);
    note_exchange(started);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_the_groups_in_order_and_balance_the_work() {
        let weight = |g: usize| [3, 0, 5, 1, 1, 8, 0, 2, 4, 4][g];
        for size in 1..=12 {
            let s = shares(10, weight, size);
            assert_eq!(s.len(), size);
            assert_eq!(s[0].start, 0);
            assert_eq!(s[size - 1].end, 10);
            for w in s.windows(2) {
                assert_eq!(w[0].end, w[1].start, "contiguous: {s:?}");
            }
            // no range holds more than its fair part and the largest group (8)
            let total: usize = (0..10).map(weight).sum();
            for r in &s {
                let got: usize = r.clone().map(weight).sum();
                assert!(got * size <= total + 8 * size, "size {size}: {r:?} holds {got} of {total}: {s:?}");
            }
        }
        // the group that straddles the middle (weight 8 from 10 to 18 of 28) goes to the first
        assert_eq!(shares(10, weight, 2), vec![0..6, 6..10]);
        // no work at all: the first rank takes the (empty) groups, the cut still covers them
        assert_eq!(shares(4, |_| 0, 3), vec![0..4, 4..4, 4..4]);
    }

    #[test]
    fn alone_nothing_is_sent_and_signals_pass_through() {
        let mut v = vec![1.5f64, 2.5];
        share(&mut v, std::slice::from_ref(&(0..2)));
        assert_eq!(v, vec![1.5, 2.5]);
        assert_eq!(agree(Some(Signal::Terminate)), Some(Signal::Terminate));
        assert_eq!(agree(None), None);
        assert!(is_lead());
    }
}
