//! The pair loops, generic over the scheme: in parallel over groups of Morton-adjacent particles
//! (one candidate query a group, [`Search`]), each active particle sums its own neighbours
//! (gather form: no write conflicts, and the sums, in index order, do not depend on the thread
//! count or the search), the density pass over the particles inside its support (r < support
//! h_i) and the force pass over every pair within either support (r < support max(h_i, h_j)). The loops call the scheme's pair
//! functions and per-particle hooks and never name a physical term; [`Runner`] holds a scheme and
//! its per-particle fields behind the object-safe [`Passes`], so that the rest of the solver is
//! compiled once per dimension, and each scheme's loops once per (dimension, kernel, scheme).

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::distributed;
use crate::domain::Domain;
use crate::frame::Column;
use crate::kernel::{Kernel, Scale};
use crate::neighbours::columns::{self, Columns};
use crate::neighbours::groups::{active_groups, split_groups};
use crate::neighbours::runs::Runs;
use crate::neighbours::search::{Scratch, Search};
use crate::neighbours::{NeighbourMethod, Point};
use crate::neighbours::{transpose, varint};
use crate::particles::{Particle, permute};
use crate::physics::scheme::{DensitySum, Scheme, SchemeVisitor, Smoothing, TimestepFactors};
use crate::smoothing;

use super::timebins::{Clock, Fine, FineTable};

/// What the solver asks of a scheme, whatever its type.
pub(crate) trait Passes<V: Point>: Send {
    /// The scheme's name.
    fn name(&self) -> &'static str;
    /// Whether u is evolved.
    fn has_energy(&self) -> bool;
    /// How h is found.
    fn smoothing(&self) -> Smoothing;
    /// hfact (dimensionless).
    fn hfact(&self) -> f64;
    /// W(r, h) of the scheme's kernel.
    fn kernel_w(&self, r: f64, h: f64) -> f64;
    /// The scheme's fields of new particles, and h iterated to consistency (one candidate query
    /// a group of `groups`).
    fn initialise(&mut self, parts: &mut [Particle<V>], method: NeighbourMethod, groups: &[Range<usize>]);
    /// The particles were replaced by those of a grown box in `domain` (`solver/growth.rs`):
    /// as [`Passes::initialise`], and then each particle takes the scheme's fields of the old
    /// particle `carry[i]` names (its fresh ones where `None`).
    fn regrow(
        &mut self,
        domain: Domain<V>,
        parts: &mut [Particle<V>],
        carry: &[Option<usize>],
        method: NeighbourMethod,
        groups: &[Range<usize>],
    );
    /// Every derivative of the active particles of `work` at the current positions: h
    /// (Newton–Raphson schemes), density, forces.
    fn evaluate(&mut self, parts: &mut [Particle<V>], method: NeighbourMethod, work: &Work<'_>);
    /// The end of a step of `dt` (time-dependent switches).
    fn end_step(&mut self, parts: &[Particle<V>], dt: f64);
    /// The end of each particle's own step, in one sweep: `kick(i, particle i, clock i)` gives
    /// its closing kick and returns the step's length dt (0 for a particle whose step goes
    /// on); where dt > 0 the scheme's end of a step of dt follows, and the timestep its
    /// criteria allow for the next goes to `crit[i]` (infinite where dt = 0).
    fn close_steps(
        &mut self,
        parts: &mut [Particle<V>],
        clocks: &mut [Clock<V>],
        kick: &Kick<'_, V>,
        c: &TimestepFactors,
        crit: &mut [f64],
    );
    /// Drifts every particle (`drift(particle i, clock i)`) and brings the inactive ones'
    /// derived quantities up to their predicted state, in one sweep.
    fn drift_predict(&mut self, parts: &mut [Particle<V>], clocks: &[Clock<V>], active: &[bool], drift: &Drift<'_, V>);
    /// The timestep each active particle allows (infinite for the inactive), into `out`.
    fn timesteps(&self, parts: &[Particle<V>], active: &[bool], c: &TimestepFactors, out: &mut [f64]);
    /// The smallest timestep any particle allows, and that particle's index.
    fn timestep(&self, parts: &[Particle<V>], c: &TimestepFactors) -> (f64, usize);
    /// Individual stepping's pair exchange after the last force pass and the new steps
    /// (see [`Exchange`]): for each particle x that is active or touched, `(booked[x], new) =
    /// apply(x, particle x, clock x, its exchange, its state in `fine`)`; the others are left
    /// as they are. Returns, by group of the pass (so ascending by x), the new states that the
    /// table must take ([`FineTable::apply`]): one process rewrites a held slot in place
    /// ([`FineTable::settle`]) and returns only the states that take or free a slot; a
    /// distributed run returns every state of a particle that holds a slot or needs one,
    /// shared by group, so that every rank applies the same.
    fn exchange(
        &mut self,
        clocks: &PairClocks<'_>,
        parts: &mut [Particle<V>],
        state: &mut [Clock<V>],
        fine: &FineTable<V>,
        apply: &Apply<'_, V>,
        booked: &mut [f64],
    ) -> Vec<Vec<(u32, Fine<V>)>>;
    /// Reorders the scheme's fields as the particles were (new k = old `perm[k]`).
    fn permute(&mut self, perm: &[usize]);
    /// Sets the active fraction up to which a force pass records its pairs (tests: 0 never
    /// records, 1 always does).
    #[cfg(test)]
    fn set_record_fraction(&mut self, fraction: f64);
    /// Sets the most active particles a merged group holds and how far it may spread (tests:
    /// a max of 1 keeps the octree leaves).
    #[cfg(test)]
    fn set_grouping(&mut self, max: usize, spread: f64);
    /// The scheme's own fields, for a frame.
    fn columns(&self) -> Vec<Column>;
    /// The scheme's per-particle fields, encoded (for a checkpoint).
    fn save_extra(&self) -> crate::Result<Vec<u8>>;
    /// Restores the fields of `n` particles that [`Passes::save_extra`] encoded; no kept
    /// neighbour index survives.
    fn restore_extra(&mut self, bytes: &[u8], n: usize) -> crate::Result<()>;
    /// In a periodic box: the widest search about a group's centre (its radius plus the
    /// support or search radius asked) since the last call, which resets it (length; 0 in
    /// free space, where nothing is recorded). The nearest copies are the right ones only
    /// while it stays below half the box.
    fn take_widest_reach(&self) -> f64;
}

/// A scheme and its per-particle fields, with the loops that run it.
pub(crate) struct Runner<V: Point, S: Scheme<V>> {
    scheme: S,
    /// Free space or a periodic box.
    domain: Domain<V>,
    /// The widest reach of a group's search in a periodic box (the bits of an f64 >= 0, whose
    /// order is that of the values): see [`Passes::take_widest_reach`].
    widest: AtomicU64,
    extra: Vec<S::Extra>,
    cache: Option<Cached<V>>,
    /// Individual stepping: what the last force pass saw, for the pair exchange that follows it.
    last: Option<ForceView<V, S::ForceNbr>>,
    /// Individual stepping: each group's pairs that the last force pass found (see [`Pairs`]),
    /// kept allocated between passes.
    pairs: Vec<GroupPairs>,
    /// The groups of the last pass (the active particles' groups under individual stepping),
    /// which the recorded pairs follow.
    pass_groups: Vec<Range<usize>>,
    /// The pair candidates the density pass found for the force pass after it.
    shared: SharedCandidates,
    /// [`RECORD_ACTIVE_FRACTION`] (a field, so that a test can move it).
    record_fraction: f64,
    /// [`GROUP_ACTIVE_MAX`] and [`GROUP_SPREAD`] (a field, so that a test can move them).
    grouping: (usize, f64),
    _dim: std::marker::PhantomData<V>,
}

/// The pair candidates of each group of a pass, found once by its density pass and used again
/// by its force pass: the density pass asks for the pair candidates (every j within either
/// support, [`Search::pairs_within_supports`]) with each class's largest support widened by
/// [`SHARE_SLACK`], a superset of its own gather. The force pass that follows (the same groups,
/// positions and index) uses a group's list while the group's largest support is within the
/// density pass's search radius and every class's within the widened one; otherwise it searches
/// again. Its pair tests are exact and the lists sorted, so no result depends on which.
/// Measured in the commit that added this.
#[derive(Debug, Default)]
struct SharedCandidates {
    /// Each group's candidates, ascending, as runs of consecutive indices: one allocation of
    /// the exact length a group, freed after the force pass or its exchange (growing vectors
    /// kept between passes held +90 MB at 56^3 in 3D, and freed ones +70 MB of glibc's
    /// arenas, measured).
    lists: Vec<Runs>,
    /// Each group's largest search radius in the density pass (length; -1 for a group
    /// with no active member).
    reach: Vec<f64>,
    /// Each class's largest support asked (length).
    smax: Vec<f64>,
}

/// The density pass asks each class's largest support times this, so that the force pass after
/// it can use its candidates though the active particles' h have changed (it searches again
/// where one has grown more).
const SHARE_SLACK: f64 = 1.05;

/// The pairs of one group's active particles that a force pass evaluated: for each active
/// member in order, its partners j (ascending) as varint gaps ([`varint::put_ascending`]) in
/// `bytes`, its row ending at `ends[k]`. The pair exchange that follows walks these instead of
/// searching again (measured in its commit).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
struct GroupPairs {
    ends: Vec<u32>,
    bytes: Vec<u8>,
}

/// The pairs are recorded only when at most this fraction of the particles is active: a pass
/// with every particle active would hold every pair (tens of MB at 10^5 particles); the
/// exchange tests the pass's candidates again then ([`Partners::Candidates`]; searching again
/// instead measured ~4% slower on sedov-3d at 32^3 and 56^3 in one noisy session, 2 threads).
const RECORD_ACTIVE_FRACTION: f64 = 0.25;

/// Every particle as a force pass saw it: the pair exchange after it evaluates the same pairs
/// from the same state, so that both particles of a pair get exactly opposite kicks.
struct ForceView<V, N> {
    pos: Vec<V>,
    nbr: Vec<N>,
    /// Where the exchange finds the pass's pairs.
    partners: Partners,
}

/// How the pair exchange after a force pass finds that pass's pairs.
enum Partners {
    /// The pass recorded them ([`GroupPairs`], in `Runner::pairs`): a sparse pass.
    Recorded,
    /// Each pass group's candidates, as the pass tested them (ascending), and every particle's
    /// support (length; the squares are recomputed, the same bits as the pass's): a busy pass.
    /// The exchange tests them again, bit for bit as the pass did. The pass had these lists
    /// anyway (16 MB of runs at the busiest pass of sedov-3d at 56^3 as u32 pairs, ~4 MB as
    /// varints, heaptrack): recording its pairs too would add every pair to that peak. A sparse
    /// pass's exchange needs no supports, so only this one keeps them (1.4 MB at 56^3).
    Candidates { lists: Vec<Runs>, support: Vec<f64> },
}

/// What the solver does with a particle's [`Exchange`] (its kicks, on its clock and its
/// [`Fine`] state), returning its new state and the
/// energy booked ([`Passes::exchange`]).
pub(crate) type Apply<'a, V> =
    dyn Fn(usize, &mut Particle<V>, &mut Clock<V>, &Exchange<V>, &Fine<V>) -> (f64, Fine<V>) + Sync + 'a;
/// A particle's closing kick in [`Passes::close_steps`]: (index, particle, clock) -> the step's
/// length dt (time), 0 where its step goes on.
pub(crate) type Kick<'a, V> = dyn Fn(usize, &mut Particle<V>, &mut Clock<V>) -> f64 + Sync + 'a;
/// A particle's drift in [`Passes::drift_predict`].
pub(crate) type Drift<'a, V> = dyn Fn(&mut Particle<V>, &Clock<V>) + Sync + 'a;

/// Builds the [`Runner`] of whatever scheme it is handed, in `.0`, the domain.
pub(crate) struct MakeRunner<V>(pub Domain<V>);

impl<V: Point> SchemeVisitor<V> for MakeRunner<V> {
    type Out = Box<dyn Passes<V>>;
    fn visit<S: Scheme<V>>(self, scheme: S) -> Box<dyn Passes<V>> {
        Box::new(Runner {
            scheme,
            domain: self.0,
            widest: AtomicU64::new(0),
            extra: Vec::new(),
            cache: None,
            last: None,
            pairs: Vec::new(),
            pass_groups: Vec::new(),
            shared: SharedCandidates::default(),
            record_fraction: RECORD_ACTIVE_FRACTION,
            grouping: (GROUP_ACTIVE_MAX, GROUP_SPREAD),
            _dim: std::marker::PhantomData,
        })
    }
}

/// The particles a pass works on: the groups (contiguous index ranges, spatially compact) and
/// which particles are active.
pub(crate) struct Work<'a> {
    /// The groups, covering every index in order.
    pub groups: &'a [Range<usize>],
    /// Whether each particle is active (all are under global stepping).
    pub active: Option<&'a [bool]>,
    /// The timestep limiter of individual stepping, filled by the force pass.
    pub limiter: Option<Limiter<'a>>,
    /// Whether the neighbour index of an earlier pass may serve (individual stepping: the index
    /// is rebuilt only when the particles have moved or worked enough since it was built).
    pub reuse_search: bool,
}

/// What the force pass learns for the Saitoh & Makino (2009) limiter: each active particle's
/// fastest neighbour, and the inactive particles that must wake.
#[derive(Clone, Copy)]
pub(crate) struct Limiter<'a> {
    /// Each particle's current time bin (a larger bin is a longer step).
    pub bins: &'a [u8],
    /// Out: the smallest bin among each active particle's neighbours (itself included).
    pub fastest: &'a [AtomicU8],
    /// Out: for an inactive particle with an active neighbour more than [`LIMIT_BINS`] bins
    /// faster, the bin it must wake to: the fastest such neighbour's + [`LIMIT_BINS`] (as in
    /// SWIFT: waking it to the neighbour's own bin would spread the fastest bin through the
    /// whole gas, a kernel radius a step) ([`u8::MAX`]: none).
    pub wake: &'a [AtomicU8],
    /// Out: whether an inactive particle has an active neighbour (it takes part in the pair
    /// exchange).
    pub touched: &'a [AtomicBool],
}

/// Where each particle's steps lie for individual stepping's pair exchange (ticks): for an
/// active particle the step that has just ended began at `begin` and the one just opened ends
/// at `end`; for an inactive one, its current step (after any wake-up).
pub(crate) struct PairClocks<'a> {
    pub active: &'a [bool],
    pub touched: &'a [AtomicBool],
    pub begin: &'a [u64],
    pub end: &'a [u64],
    /// The current tick.
    pub now: u64,
    /// The length of a tick (time).
    pub tick: f64,
}

/// Individual stepping's pair exchange (the kick of each pair on the shorter of its two
/// particles' clocks). Kick–drift–kick on per-particle steps kicks particle i by its whole
/// acceleration over its own step, so a pair (i, j) on different steps gives i and j different
/// impulses and exchanges energy that neither receives: measured on sedov-2d, +9e-3 of the
/// total energy against -3e-6 with every neighbour on one step. Here every pair is kicked, on
/// both particles, at the times either particle is active, for the time since the pair's last
/// kick and until its next, halved (closing and opening half kicks): the interval of pair (i, j)
/// is [max(begin_i, begin_j), min(end_i, end_j)]. The force pass already kicked each active
/// particle by its whole acceleration over its own step; this adds, for each pair whose
/// interval differs, the difference — on the active particle the (negative) part its pairs
/// with faster or later-started neighbours should not have had, on an inactive particle the
/// pairs with its active neighbours. (The pairwise idea of block steps: Pelupessy, Jänes &
/// Portegies Zwart 2012, New Astron. 17, 711; in SPH the energy equation pairs the same way.)
#[derive(Clone, Copy, Debug)]
pub(crate) struct Exchange<V> {
    /// Velocity change of the closing half kicks (length / time).
    pub dv_close: V,
    /// Velocity change of the opening half kicks.
    pub dv_open: V,
    /// Internal-energy change of the closing half kicks (energy / mass).
    pub du_close: f64,
    /// Internal-energy change of the opening half kicks.
    pub du_open: f64,
    /// The acceleration from the pairs whose next kick comes before the particle's own step
    /// ends (every pair kicked now, for an inactive particle).
    pub acc_fine: V,
    /// Their du/dt.
    pub dudt_fine: f64,
    /// The particle's velocity as the force pass saw it (its predicted velocity; length /
    /// time): what the kinetic-work booking weighs an active particle's kicks with.
    pub seen: V,
}

impl<V: Point> Default for Exchange<V> {
    fn default() -> Self {
        Exchange {
            dv_close: V::ZERO,
            dv_open: V::ZERO,
            du_close: 0.0,
            du_open: 0.0,
            acc_fine: V::ZERO,
            dudt_fine: 0.0,
            seen: V::ZERO,
        }
    }
}

/// The most active particles a merged group holds ([`active_groups`]; every particle is active
/// under global stepping and in the set-up's h iteration).
const GROUP_ACTIVE_MAX: usize = 16;

/// How far a merged group may spread: its active members' bounding half-diagonal at most this
/// fraction of their largest search radius (an octree leaf of eight lattice particles spreads
/// about 0.36 of a support at hfact 1.2). Measured on sedov-3d with one binary and the sizes
/// set by hand (2 threads, CPU s of the whole run (task-clock; wall not recorded), one run each,
/// one session): at 32^3 leaves alone (size 1) 13.75, (16, 0.5) 13.26, (16, 0.7) 14.3, (32,
/// 0.7) 14.7; at 56^3 (16, 0.5) 93.7, (16, 0.35) 93.9, (32, 0.5) 97.5.
const GROUP_SPREAD: f64 = 0.5;

/// A particle's timestep may be at most 2^LIMIT_BINS = 4 times any neighbour's.
pub(crate) const LIMIT_BINS: u8 = 2;

impl Work<'_> {
    fn is_active(&self, i: usize) -> bool {
        self.active.is_none_or(|a| a[i])
    }
}

/// A pass's groups cut between the ranks of a distributed run ([`crate::distributed`]): each
/// rank evaluates its own range, exactly as one process would, and the ranks then share what
/// they computed (one process: one range, nothing shared).
struct Cut {
    /// Every rank's range of the pass's groups, in rank order.
    ranges: Vec<Range<usize>>,
    rank: usize,
}

impl Cut {
    /// The cut of a pass's `groups` (which tile the indices in order), balanced by active
    /// particles and booked in the traffic's balance.
    fn of(groups: &[Range<usize>], work: &Work<'_>) -> Cut {
        Cut::by(groups, |i| work.is_active(i), true)
    }

    /// The cut of `groups` balanced by the particles `counts` names; `note`: book it as a pass.
    fn by(groups: &[Range<usize>], counts: impl Fn(usize) -> bool, note: bool) -> Cut {
        let ranks = distributed::ranks();
        if ranks.size() == 1 {
            return Cut { ranges: std::iter::once(0..groups.len()).collect(), rank: 0 };
        }
        // each group's weight counted once, for the cut and for the balance it books
        let weight: Vec<usize> = groups.iter().map(|g| g.clone().filter(|&i| counts(i)).count()).collect();
        let ranges = distributed::shares(groups.len(), |g| weight[g], ranks.size());
        if note {
            distributed::note_pass(ranges.iter().map(|r| weight[r.clone()].iter().sum()));
        }
        Cut { ranges, rank: ranks.rank() }
    }

    fn alone(&self) -> bool {
        self.ranges.len() == 1
    }

    /// Whether group `g` is this rank's to evaluate.
    fn mine(&self, g: usize) -> bool {
        self.ranges[self.rank].contains(&g)
    }

    /// Every rank's particles (its groups' members: contiguous, as the groups tile the
    /// indices in order).
    fn particles(&self, groups: &[Range<usize>], n: usize) -> Vec<Range<usize>> {
        let at = |k: usize| groups.get(k).map_or(n, |g| g.start);
        self.ranges.iter().map(|r| at(r.start)..at(r.end)).collect()
    }
}

/// Gives every rank the limiter's findings of the others: the fastest neighbour of each rank's
/// own active particles, and the wake-ups and touches its pairs made anywhere.
fn share_limiter(l: &Limiter<'_>) {
    let ranks = distributed::ranks();
    let load = |a: &[AtomicU8]| a.iter().map(|x| x.load(Ordering::Relaxed)).collect::<Vec<u8>>();
    let store = |a: &[AtomicU8], v: &[u8]| a.iter().zip(v).for_each(|(x, &v)| x.store(v, Ordering::Relaxed));
    // every rank starts them at u8::MAX and lowers only its own findings
    for a in [l.fastest, l.wake] {
        let mut v = load(a);
        ranks.min_u8(&mut v);
        store(a, &v);
    }
    let mut touched: Vec<u8> = l.touched.iter().map(|t| u8::from(t.load(Ordering::Relaxed))).collect();
    ranks.max_u8(&mut touched);
    l.touched.iter().zip(&touched).for_each(|(t, &v)| t.store(v != 0, Ordering::Relaxed));
}

/// A neighbour index kept between passes, with the positions it was built on.
struct Cached<V: Point> {
    /// The index; it keeps its build positions for the drift check ([`Search::update_drift`]).
    search: Search<V>,
    /// The smallest support at the build (length): the index is rebuilt once the particles have
    /// drifted a fraction [`REBUILD_DRIFT`] of it.
    support_min: f64,
    /// Active particles served since the build.
    served: usize,
}

/// Drift (as a fraction of the smallest support) after which a kept index is rebuilt: each
/// query widens by the drift, so the candidates grow with it.
const REBUILD_DRIFT: f64 = 0.25;

/// Active particles served (as a multiple of all particles) after which a kept index is
/// rebuilt even if little has moved, so that the build cost stays a small part of the work.
const REBUILD_SERVED: usize = 2;

/// The bounding sphere (centre, radius) of the active members of a group, and the largest of
/// their `reach` values; `None` if none is active. In a periodic box each member counts as its
/// copy nearest the first member, so that a group straddling a face (a particle that wrapped
/// since the last Morton sort) stays compact; the centre may then lie outside the box.
fn sphere<V: Point>(
    domain: &Domain<V>,
    pos: &[V],
    g: &Range<usize>,
    member: impl Fn(usize) -> bool,
    reach: impl Fn(usize) -> f64,
) -> Option<(V, f64, f64)> {
    let mut bounds = domain.bounds();
    let mut r_max = 0.0f64;
    for i in g.clone() {
        if !member(i) {
            continue;
        }
        bounds.add(pos[i]);
        r_max = r_max.max(reach(i));
    }
    bounds.get().map(|b| {
        let (c, r) = b.sphere();
        (c, r, r_max)
    })
}

/// The positions and `value(j)`s of `candidates`, in their order, into the columns `cpos`; in
/// a periodic box each position is the candidate's copy nearest the group's `center` (so that
/// the members' tests, against their own copies nearest it, are plain subtractions).
#[inline]
fn gather_beside<V: Point>(
    domain: &Domain<V>,
    center: V,
    candidates: &[u32],
    pos: &[V],
    value: impl Fn(usize) -> f64,
    cpos: &mut Columns,
) {
    // the domain is matched once a group, not once a candidate: free space stays a plain copy
    match domain {
        Domain::Free => cpos.gather(candidates, |j| (pos[j as usize], value(j as usize))),
        Domain::Periodic(_) => cpos.gather(candidates, |j| (domain.near(pos[j as usize], center), value(j as usize))),
    }
}

/// Notes a group's search of `reach` about its centre in `widest` (a periodic box only; see
/// [`Passes::take_widest_reach`]).
#[inline]
fn note_reach<V: Point>(domain: &Domain<V>, widest: &AtomicU64, reach: f64) {
    if domain.is_periodic() {
        widest.fetch_max(reach.to_bits(), Ordering::Relaxed);
    }
}

/// The places k of the candidates that form a pair with a particle at `p` of squared support
/// `s2` (|p - cpos[k]|^2 below `s2` or below the candidate's own squared support, its value in
/// `cpos`), ascending, with those squared distances: the heads of `hits` and `d2`, buffers
/// that only grow. Four candidates at a time, as [`smoothing::Near::fill_from`], with the bits
/// of the scalar test.
#[inline]
fn pairs_within<'h, V: Point>(
    p: V,
    s2: f64,
    cpos: &Columns,
    hits: &'h mut Vec<u32>,
    d2: &'h mut Vec<f64>,
) -> (&'h [u32], &'h [f64]) {
    let n = cpos.padded_len();
    // the buffers only grow: they are not cut and zeroed again each member
    if hits.len() < n {
        hits.resize(n, 0);
    }
    if d2.len() < n {
        d2.resize(n, 0.0);
    }
    let (out, dist) = (&mut hits[..n], &mut d2[..n]);
    let mut kept = 0usize;
    cpos.scan::<V, true>(p, s2, |first, mask, d| columns::pack(out, dist, &mut kept, first, mask, d));
    (&hits[..kept], &d2[..kept])
}

/// What the passes read of every particle ([`Runner::prologue`]).
struct Prologue<V> {
    pos: Vec<V>,
    mass: Vec<f64>,
    /// SUPPORT h (length).
    support: Vec<f64>,
    /// The density pass's search radius (length).
    reach: Vec<f64>,
}

/// Per-thread buffers of the loops.
struct Buffers<V: Point> {
    scratch: Scratch,
    candidates: Vec<u32>,
    /// A particle's candidates within its reach, and those of a wider search.
    near: smoothing::Near,
    spare: smoothing::Near,
    wide: Vec<u32>,
    /// The candidates' positions and a per-candidate value (mass, or squared support) gathered
    /// beside them once a group: every member's test then reads contiguous memory.
    cpos: Columns,
    /// The places (in `candidates`) of one particle's pairs among them, and its squared
    /// distances to all of them ([`pairs_within`]).
    hits: Vec<u32>,
    d2: Vec<f64>,
    _dim: std::marker::PhantomData<V>,
}

impl<V: Point> Buffers<V> {
    fn new(search: &Search<V>) -> Self {
        Buffers {
            scratch: search.scratch(),
            candidates: Vec::new(),
            near: smoothing::Near::default(),
            spare: smoothing::Near::default(),
            wide: Vec::new(),
            cpos: Columns::default(),
            hits: Vec::new(),
            d2: Vec::new(),
            _dim: std::marker::PhantomData,
        }
    }
}

impl<V: Point, S: Scheme<V>> Runner<V, S> {
    /// The density pass of the active particles: h (Newton–Raphson schemes) and the density
    /// sums over the particles inside their support, then the scheme's hook. `now`: each
    /// particle's support before the pass, `reach`: the radius it searches.
    #[allow(clippy::too_many_arguments)]
    fn density_pass(
        &mut self,
        parts: &mut [Particle<V>],
        pos: &[V],
        mass: &[f64],
        now: &[f64],
        reach: &[f64],
        work: &Work<'_>,
        search: &mut Search<V>,
        cut: &Cut,
    ) {
        type K<V, S> = <S as Scheme<V>>::Kernel;
        let support = K::<V, S>::SUPPORT;
        // the classes' largest supports before h changes (`now`), widened for the force pass
        search.refresh_supports(now);
        let shared = &mut self.shared;
        shared.smax = search.class_supports().iter().map(|s| s * SHARE_SLACK).collect();
        shared.lists.resize_with(work.groups.len(), Runs::default);
        shared.reach.clear();
        shared.reach.resize(work.groups.len(), -1.0);
        let class_smax = &shared.smax[..];
        let search = &*search;
        let smoothing = self.scheme.smoothing();
        let hfact = self.scheme.hfact();
        let scheme = &self.scheme;
        let nbr: Vec<S::DensityNbr> =
            parts.par_iter().zip(self.extra.par_iter()).map(|(p, x)| scheme.density_nbr(p, x)).collect();
        let d = V::DIM;
        let (domain, widest) = (&self.domain, &self.widest);
        let started = Instant::now();
        split_groups(parts, work.groups)
            .into_par_iter()
            .zip(split_groups(&mut self.extra, work.groups))
            .zip(work.groups.par_iter())
            .zip(shared.lists.par_iter_mut().zip(shared.reach.par_iter_mut()))
            .enumerate()
            .for_each_init(
                || Buffers::new(search),
                |b, (gi, (((gp, gx), g), (list, list_reach)))| {
                    if !cut.mine(gi) {
                        return;
                    }
                    let Some((center, half, r_max)) = sphere(domain, pos, g, |i| work.is_active(i), |i| reach[i])
                    else {
                        return;
                    };
                    note_reach(domain, widest, half + r_max);
                    // the pair candidates: a superset of the gather within half + r_max
                    search.pairs_within_supports(&mut b.scratch, &center, half, r_max, class_smax, &mut b.candidates);
                    *list = Runs::encode(&b.candidates);
                    *list_reach = r_max;
                    gather_beside(domain, center, &b.candidates, pos, |j| mass[j], &mut b.cpos);
                    for (k, i) in g.clone().enumerate() {
                        if !work.is_active(i) {
                            continue;
                        }
                        let p = &mut gp[k];
                        b.near.fill_from(domain.near(pos[i], center), reach[i], &b.candidates, &b.cpos);
                        let mut in_spare = false;
                        if let Smoothing::NewtonRaphson { tolerance } = smoothing {
                            let Buffers { scratch, wide, near, spare, .. } = b;
                            let (h, wider) = smoothing::solve_one::<K<V, S>>(
                                p.h,
                                hfact,
                                tolerance,
                                mass[i],
                                d,
                                near,
                                |r, out| {
                                    note_reach(domain, widest, r);
                                    search.gather(scratch, &pos[i], r, wide);
                                    out.fill(domain, i, r, pos, mass, wide);
                                },
                                spare,
                            );
                            p.h = h;
                            in_spare = wider;
                        }
                        let list = if in_spare { &b.spare } else { &b.near };
                        let h = p.h;
                        let support2 = (support * h) * (support * h);
                        let scale = Scale::new::<K<V, S>>(h, d);
                        let mut base = DensitySum::default();
                        let mut own = S::DensitySum::default();
                        let (idx, r2s, ms) = list.entries();
                        for ((&j, &r2), &m) in idx.iter().zip(r2s).zip(ms) {
                            if r2 >= support2 {
                                continue;
                            }
                            let r = r2.sqrt();
                            let w = K::<V, S>::w_with(r, h, &scale, d);
                            let dw_dh = K::<V, S>::dw_dh_with(r, h, &scale, d);
                            base.rho += m * w;
                            base.drho_dh += m * dw_dh;
                            base.count += 1;
                            scheme.density_pair(&mut own, &nbr[j as usize], w, dw_dh);
                        }
                        scheme.end_density(p, &mut gx[k], &base, &own);
                    }
                },
            );
        if !cut.alone() {
            distributed::note_busy(started);
            // only the active particles have changed
            let mine = cut.particles(work.groups, parts.len());
            distributed::share_where(parts, &mine, |i| work.is_active(i));
            distributed::share_where(&mut self.extra, &mine, |i| work.is_active(i));
        }
    }

    /// What the passes read of every particle, in one sweep (this was four; a sweep of the
    /// particles is an estimated ~1.3% of sedov-3d's time at 56^3 with individual steps): its
    /// position, mass, support SUPPORT h and the radius it searches in the density pass (its
    /// support, with the margin of the Newton–Raphson solve), after restarting any h the
    /// predictor drove non-positive.
    fn prologue(&self, parts: &mut [Particle<V>]) -> Prologue<V> {
        let support = S::Kernel::SUPPORT;
        let smoothing = self.scheme.smoothing();
        let hfact = self.scheme.hfact();
        let newton = matches!(smoothing, Smoothing::NewtonRaphson { .. });
        let margin = if newton { smoothing::MARGIN } else { 1.0 };
        let n = parts.len();
        let mut out =
            Prologue { pos: vec![V::ZERO; n], mass: vec![0.0; n], support: vec![0.0; n], reach: vec![0.0; n] };
        parts
            .par_iter_mut()
            .zip(out.pos.par_iter_mut())
            .zip(out.mass.par_iter_mut())
            .zip(out.support.par_iter_mut().zip(out.reach.par_iter_mut()))
            .for_each(|(((p, x), m), (s, r))| {
                // The integrator's predictor h + dt dh/dt can go negative under strong
                // compression: restart such a particle from the last density's hfact (m /
                // rho)^(1/d) instead.
                if newton && !(p.h.is_finite() && p.h > 0.0) {
                    let guess = smoothing::target(hfact, p.mass, p.rho, V::DIM);
                    p.h = if guess.is_finite() && guess > 0.0 { guess } else { f64::MIN_POSITIVE.sqrt() };
                }
                *x = p.pos;
                *m = p.mass;
                *s = support * p.h;
                *r = support * (margin * p.h);
            });
        out
    }

    /// The neighbour index for a pass over `pos`: the kept one if `work` allows and it is still
    /// good enough (its drift bound updated), else a new one.
    fn search(&mut self, method: NeighbourMethod, pos: &[V], reach: &[f64], work: &Work<'_>) -> Cached<V> {
        let n = pos.len();
        let active = work.active.map_or(n, |a| a.iter().filter(|&&x| x).count());
        let kept = self.cache.take().filter(|_| work.reuse_search).and_then(|mut c| {
            let drift = c.search.update_drift(pos);
            (drift <= REBUILD_DRIFT * c.support_min && c.served + active <= REBUILD_SERVED * n).then_some(c)
        });
        let mut c = kept.unwrap_or_else(|| {
            let support_min = reach.iter().copied().fold(f64::INFINITY, f64::min);
            let search = Search::build(method, pos, reach).with_domain(self.domain);
            Cached { search, support_min, served: 0 }
        });
        c.served += active;
        c
    }

    /// The force pass of the active particles over every pair within either support: the
    /// scheme's pair function, then its hook.
    /// `pos` is kept (moved, not copied) for the pair exchange when `work` reuses the search.
    fn force_pass(
        &mut self,
        parts: &mut [Particle<V>],
        pos: Vec<V>,
        work: &Work<'_>,
        search: &mut Search<V>,
        cut: &Cut,
    ) {
        type K<V, S> = <S as Scheme<V>>::Kernel;
        let kept_pos = pos;
        let pos = &kept_pos[..];
        let scheme = &self.scheme;
        let support: Vec<f64> = parts.par_iter().map(|p| K::<V, S>::SUPPORT * p.h).collect();
        search.refresh_supports(&support);
        // the density pass's candidates serve while every class's support is within what it
        // asked (the lists move out of `shared` at each force pass, so only a density pass's
        // are here)
        let share = self.shared.lists.len() == work.groups.len()
            && search.class_supports().iter().zip(&self.shared.smax).all(|(s, asked)| s <= asked);
        let mut lists = std::mem::take(&mut self.shared.lists);
        if !share {
            lists.clear();
        }
        lists.resize_with(work.groups.len(), Runs::default);
        let shared = &self.shared;
        let search = &*search;
        let (domain, widest) = (&self.domain, &self.widest);
        let class_smax = search.largest_support();
        let limiter = work.limiter.as_ref();
        let n = parts.len();
        let active = work.active.map_or(n, |a| a.iter().filter(|&&x| x).count());
        let record = limiter.is_some() && active as f64 <= self.record_fraction * n as f64;
        // a busy pass of individual stepping keeps every group's candidates for its exchange
        let keep = work.reuse_search && !record;
        // a sparse pass (one process) finds every group's candidates first and builds the views
        // of those particles only: the pass and its exchange read no other
        let lazy = record && cut.alone();
        if lazy {
            lists.par_iter_mut().zip(work.groups.par_iter()).enumerate().for_each_init(
                || (search.scratch(), Vec::new()),
                |(scratch, candidates), (gi, (list, g))| {
                    let Some((center, half, s_max)) = sphere(domain, pos, g, |i| work.is_active(i), |i| support[i])
                    else {
                        *list = Runs::default();
                        return;
                    };
                    if !(share && s_max <= shared.reach[gi]) {
                        search.pairs(scratch, &center, half, s_max, candidates);
                        *list = Runs::encode(candidates);
                    }
                },
            );
        }
        let nbr: Vec<S::ForceNbr> = if lazy {
            let seen: Vec<AtomicBool> = (0..n).into_par_iter().map(|i| AtomicBool::new(work.is_active(i))).collect();
            lists.par_iter().for_each(|l| {
                for j in l.iter() {
                    seen[j as usize].store(true, Ordering::Relaxed);
                }
            });
            // what an unread view holds: the view of a particle with h = 0 (NaN terms), so that
            // a read of one would stop the run at the check after the step, not pass unseen
            let unread = scheme.force_nbr(&Particle::default(), &S::Extra::default());
            parts
                .par_iter()
                .zip(self.extra.par_iter())
                .zip(seen.par_iter())
                .map(|((p, x), k)| if k.load(Ordering::Relaxed) { scheme.force_nbr(p, x) } else { unread })
                .collect()
        } else {
            parts.par_iter().zip(self.extra.par_iter()).map(|(p, x)| scheme.force_nbr(p, x)).collect()
        };
        self.pairs.resize_with(work.groups.len(), GroupPairs::default);
        let started = Instant::now();
        split_groups(parts, work.groups)
            .into_par_iter()
            .zip(split_groups(&mut self.extra, work.groups))
            .zip(work.groups.par_iter())
            .zip(self.pairs.par_iter_mut().zip(lists.par_iter_mut()))
            .enumerate()
            .for_each_init(
                || Buffers::new(search),
                |b, (gi, (((gp, gx), g), (slot, list)))| {
                    if !cut.mine(gi) {
                        return;
                    }
                    if record {
                        slot.ends.clear();
                        slot.bytes.clear();
                    } else {
                        // a busy pass records nothing: free what the last sparse pass grew,
                        // which sat beside this pass's lists (peak heap of sedov-3d at 56^3
                        // 145.86 -> 134.74 MB, heaptrack)
                        *slot = GroupPairs::default();
                    }
                    let mut slot = record.then_some(slot);
                    let Some((center, half, s_max)) = sphere(domain, pos, g, |i| work.is_active(i), |i| support[i])
                    else {
                        return;
                    };
                    note_reach(domain, widest, half + s_max.max(class_smax));
                    if lazy || (share && s_max <= shared.reach[gi]) {
                        list.decode_into(&mut b.candidates);
                    } else {
                        search.pairs(&mut b.scratch, &center, half, s_max, &mut b.candidates);
                        if keep {
                            *list = Runs::encode(&b.candidates);
                        }
                    }
                    let candidates = &b.candidates[..];
                    gather_beside(domain, center, candidates, pos, |j| support[j] * support[j], &mut b.cpos);
                    for (k, i) in g.clone().enumerate() {
                        if !work.is_active(i) {
                            continue;
                        }
                        let me = &nbr[i];
                        let mut s = scheme.begin_force(me);
                        let ri = domain.near(pos[i], center);
                        let s2i = support[i] * support[i];
                        let bin_i = limiter.map_or(0, |l| l.bins[i]);
                        let mut fastest = bin_i;
                        // the gaps of this member's row start from 0
                        let mut next = 0u32;
                        let (hits, d2) = pairs_within(ri, s2i, &b.cpos, &mut b.hits, &mut b.d2);
                        for (&k, &r2) in hits.iter().zip(d2) {
                            let k = k as usize;
                            // r2 has the bits of dx.norm2()
                            let dx = ri - b.cpos.at::<V>(k);
                            let j = candidates[k] as usize;
                            if j == i {
                                continue;
                            }
                            if let Some(l) = limiter {
                                let bin_j = l.bins[j];
                                fastest = fastest.min(bin_j);
                                let allowed = bin_i + LIMIT_BINS;
                                if !work.is_active(j) {
                                    // a load first: once one active neighbour has set it, the others
                                    // need not write (a store takes the line from the other thread)
                                    if !l.touched[j].load(Ordering::Relaxed) {
                                        l.touched[j].store(true, Ordering::Relaxed);
                                    }
                                    if bin_j > allowed {
                                        l.wake[j].fetch_min(allowed, Ordering::Relaxed);
                                    }
                                }
                            }
                            // coincident particles exert no force (grad W(0) = 0)
                            if r2 == 0.0 {
                                continue;
                            }
                            if let Some(r) = slot.as_deref_mut() {
                                varint::put_ascending(&mut r.bytes, &mut next, j as u32);
                            }
                            scheme.force_pair(&mut s, me, &nbr[j], dx, r2);
                        }
                        if let Some(r) = slot.as_deref_mut() {
                            r.ends.push(r.bytes.len() as u32);
                        }
                        if let Some(l) = limiter {
                            l.fastest[i].store(fastest, Ordering::Relaxed);
                        }
                        scheme.end_force(&mut gp[k], &mut gx[k], &s);
                    }
                },
            );
        if !cut.alone() {
            distributed::note_busy(started);
            // the pair exchange after it runs on every rank: it needs every group's pairs
            let mine = cut.particles(work.groups, n);
            distributed::share_where(parts, &mine, |i| work.is_active(i));
            distributed::share_where(&mut self.extra, &mine, |i| work.is_active(i));
            if record {
                distributed::share(&mut self.pairs, &cut.ranges);
            }
            if keep {
                distributed::share(&mut lists, &cut.ranges);
            }
            if let Some(l) = limiter {
                share_limiter(l);
            }
        }
        if !record {
            // a busy pass's slots are empty: free their array too (1.6 MB at sedov-3d 56^3's
            // set-up, whose exchange peaks the heap as high as the late sparse passes)
            self.pairs = Vec::new();
        }
        let partners = if keep {
            Partners::Candidates { lists, support }
        } else {
            drop((lists, support)); // served
            Partners::Recorded
        };
        self.last = work.reuse_search.then_some(ForceView { pos: kept_pos, nbr, partners });
    }
}

impl<V: Point, S: Scheme<V>> Passes<V> for Runner<V, S> {
    fn name(&self) -> &'static str {
        self.scheme.name()
    }
    fn has_energy(&self) -> bool {
        self.scheme.has_energy()
    }
    fn smoothing(&self) -> Smoothing {
        self.scheme.smoothing()
    }
    fn hfact(&self) -> f64 {
        self.scheme.hfact()
    }
    fn kernel_w(&self, r: f64, h: f64) -> f64 {
        S::Kernel::w(r, h, V::DIM)
    }

    fn initialise(&mut self, parts: &mut [Particle<V>], method: NeighbourMethod, groups: &[Range<usize>]) {
        let _timer = distributed::time(distributed::Phase::Smoothing);
        self.extra = parts.iter().map(|p| self.scheme.init_extra(p)).collect();
        let pos: Vec<V> = parts.iter().map(|p| p.pos).collect();
        let mass: Vec<f64> = parts.iter().map(|p| p.mass).collect();
        let mut h: Vec<f64> = parts.iter().map(|p| p.h).collect();
        // the iteration's sums do not depend on the groups (each pair by its minimum image)
        let reach: Vec<f64> = h.iter().map(|h| S::Kernel::SUPPORT * h).collect();
        let (size, spread) = self.grouping;
        let groups = active_groups(groups, |_| true, &pos, &reach, size, spread);
        drop(reach);
        // a distributed run cuts each iteration's sums by particles (all are summed)
        let cut = Cut::by(&groups, |_| true, false);
        let mine = cut.particles(&groups, pos.len());
        let spread = smoothing::Spread {
            mine: &|g| cut.mine(g),
            share: &|sums| {
                if !cut.alone() {
                    distributed::share(sums, &mine);
                }
            },
        };
        let sums = smoothing::initial::<V, S::Kernel>(
            method,
            &self.domain,
            &pos,
            &mass,
            &mut h,
            self.scheme.hfact(),
            &groups,
            &spread,
        );
        for ((p, h), s) in parts.iter_mut().zip(h).zip(sums) {
            p.h = h;
            p.rho = s.rho;
            p.neighbours = s.count;
        }
    }

    fn regrow(
        &mut self,
        domain: Domain<V>,
        parts: &mut [Particle<V>],
        carry: &[Option<usize>],
        method: NeighbourMethod,
        groups: &[Range<usize>],
    ) {
        let old = std::mem::take(&mut self.extra);
        self.domain = domain;
        self.cache = None;
        self.last = None;
        self.initialise(parts, method, groups);
        for (x, from) in self.extra.iter_mut().zip(carry) {
            if let Some(j) = *from {
                *x = old[j];
            }
        }
    }

    fn evaluate(&mut self, parts: &mut [Particle<V>], method: NeighbourMethod, work: &Work<'_>) {
        let _timer = distributed::time(distributed::Phase::Passes);
        // the exchange drops the view it served; a pass with no exchange after it leaves one
        self.last = None;
        // every drift ends here before its positions are used: bring them back into the box
        if let Domain::Periodic(b) = &self.domain {
            parts.par_iter_mut().for_each(|p| p.pos = b.wrap(p.pos));
        }
        let Prologue { pos, mass, support, reach } = self.prologue(parts);
        let mut c = self.search(method, &pos, &reach, work);
        // the leaves merged around their active members (every particle under global
        // stepping); the first pass of individual stepping (all active) keeps the leaves, as
        // its results in a periodic box follow the groups' frames and were so measured
        let mut groups = std::mem::take(&mut self.pass_groups);
        groups.clear();
        let (size, spread) = self.grouping;
        match work.active {
            Some(a) => groups = active_groups(work.groups, |i| a[i], &pos, &reach, size, spread),
            None if !work.reuse_search => groups = active_groups(work.groups, |_| true, &pos, &reach, size, spread),
            None => groups.extend_from_slice(work.groups),
        }
        let pass = Work { groups: &groups, ..*work };
        let cut = Cut::of(&groups, &pass);
        self.density_pass(parts, &pos, &mass, &support, &reach, &pass, &mut c.search, &cut);
        drop((support, reach, mass));
        self.force_pass(parts, pos, &pass, &mut c.search, &cut);
        self.pass_groups = groups;
        // keep the index only where a later pass may use it
        self.cache = work.reuse_search.then_some(c);
    }

    fn drift_predict(&mut self, parts: &mut [Particle<V>], clocks: &[Clock<V>], active: &[bool], drift: &Drift<'_, V>) {
        let scheme = &self.scheme;
        parts.par_iter_mut().zip(self.extra.par_iter_mut()).zip(clocks.par_iter().zip(active.par_iter())).for_each(
            |((p, x), (c, &a))| {
                drift(p, c);
                if !a {
                    scheme.predict(p, x);
                }
            },
        );
    }

    fn close_steps(
        &mut self,
        parts: &mut [Particle<V>],
        clocks: &mut [Clock<V>],
        kick: &Kick<'_, V>,
        c: &TimestepFactors,
        crit: &mut [f64],
    ) {
        let scheme = &self.scheme;
        parts
            .par_iter_mut()
            .zip(self.extra.par_iter_mut())
            .zip(clocks.par_iter_mut().zip(crit.par_iter_mut()))
            .enumerate()
            .for_each(|(i, ((p, x), (clock, o)))| {
                let dt = kick(i, p, clock);
                *o = if dt > 0.0 {
                    scheme.end_step(p, x, dt);
                    scheme.timestep(p, x, c)
                } else {
                    f64::INFINITY
                };
            });
    }

    fn timesteps(&self, parts: &[Particle<V>], active: &[bool], c: &TimestepFactors, out: &mut [f64]) {
        let scheme = &self.scheme;
        out.par_iter_mut().zip(parts.par_iter().zip(self.extra.par_iter())).zip(active.par_iter()).for_each(
            |((o, (p, x)), &a)| {
                *o = if a { scheme.timestep(p, x, c) } else { f64::INFINITY };
            },
        );
    }

    fn end_step(&mut self, parts: &[Particle<V>], dt: f64) {
        let scheme = &self.scheme;
        parts.par_iter().zip(self.extra.par_iter_mut()).for_each(|(p, x)| scheme.end_step(p, x, dt));
    }

    fn timestep(&self, parts: &[Particle<V>], c: &TimestepFactors) -> (f64, usize) {
        let mut best = (f64::INFINITY, 0);
        for (i, (p, x)) in parts.iter().zip(&self.extra).enumerate() {
            let dt = self.scheme.timestep(p, x, c);
            if dt < best.0 {
                best = (dt, i);
            }
        }
        best
    }

    fn exchange(
        &mut self,
        clocks: &PairClocks<'_>,
        parts: &mut [Particle<V>],
        state: &mut [Clock<V>],
        fine: &FineTable<V>,
        apply: &Apply<'_, V>,
        booked: &mut [f64],
    ) -> Vec<Vec<(u32, Fine<V>)>> {
        let _timer = distributed::time(distributed::Phase::PairExchange);
        // the view serves this exchange only: dropped at its end, so that its lists and copies
        // are not held between steps (where frames and snapshots are made)
        let Some(view) = self.last.take() else {
            unreachable!("the pair exchange follows a force pass of individual stepping")
        };
        let ForceView { pos, nbr, partners } = &view;
        let scheme = &self.scheme;
        let domain = &self.domain;
        let PairClocks { active, touched, begin, end, now, tick } = *clocks;
        let member = |i: usize| active[i] || touched[i].load(Ordering::Relaxed);
        // the kicks of pair (x, y) on x, added to `e` (see `Exchange`)
        // the ticks of x's own closing and opening kicks now (an active particle's; none for an
        // inactive one), taken once a member rather than once a pair
        let own_of = |x: usize| if active[x] { (now - begin[x], end[x] - now) } else { (0, 0) };
        let kick = |e: &mut Exchange<V>, x: usize, y: usize, (own_close, own_open): (u64, u64)| {
            let close = now - begin[x].max(begin[y]);
            let open = end[x].min(end[y]) - now;
            if close == own_close && open == own_open {
                return;
            }
            let dx = domain.delta(pos[x], pos[y]);
            let r2 = dx.norm2();
            let mut s = scheme.begin_force(&nbr[x]);
            scheme.force_pair(&mut s, &nbr[x], &nbr[y], dx, r2);
            let (a, dudt) = scheme.rates(&s);
            let wc = 0.5 * tick * (close as f64 - own_close as f64);
            let wo = 0.5 * tick * (open as f64 - own_open as f64);
            e.dv_close += a * wc;
            e.dv_open += a * wo;
            e.du_close += dudt * wc;
            e.du_open += dudt * wo;
            if !active[x] || open != own_open {
                e.acc_fine += a;
                e.dudt_fine += dudt;
            }
        };
        // the pass's groups, which its pairs follow; each kicked particle is applied in its own
        let groups = &self.pass_groups;
        let n = pos.len();
        // a distributed run cuts the groups by their members: each rank kicks its own range's
        // (every input is the same on every rank) and the ranks then share them
        let cut = Cut::by(groups, member, false);
        let alone = cut.alone();
        // a kicked particle's kicks applied to it and its clock, and its new state settled: one
        // process rewrites a held slot in place, a distributed run hands every state back to share
        let settle = |x: usize,
                      p: &mut Particle<V>,
                      c: &mut Clock<V>,
                      booked: &mut f64,
                      e: &mut Exchange<V>,
                      out: &mut Vec<(u32, Fine<V>)>| {
            e.seen = scheme.velocity(&nbr[x]);
            let (b, new) = apply(x, p, c, e, &fine.of(c));
            *booked = b;
            if let Some(f) = fine.settle(c, new, alone) {
                out.push((x as u32, f));
            }
        };
        let split = |parts, state, booked| {
            split_groups(parts, groups)
                .into_par_iter()
                .zip(split_groups(state, groups))
                .zip(split_groups(booked, groups))
                .zip(groups.par_iter())
        };
        // the rank's own work starts after the transposition, which every rank does whole
        let (started, mut out) = match partners {
            Partners::Recorded => {
                // an active member's partners are its row; an inactive one's, every active y
                // whose row holds it, ascending (the groups cover the indices in order)
                let rows = || {
                    groups.iter().zip(&self.pairs).flat_map(|(g, r)| {
                        let mut at = 0usize;
                        g.clone().filter(|&y| active[y]).zip(r.ends.iter()).map(move |(y, &end)| {
                            let row = varint::ascending(&r.bytes[at..end as usize]);
                            at = end as usize;
                            (y as u32, row)
                        })
                    })
                };
                let (start, from) = transpose(n, rows, |x| !active[x]);
                let started = Instant::now();
                let out: Vec<Vec<(u32, Fine<V>)>> = split(parts, state, booked)
                    .zip(self.pairs.par_iter())
                    .enumerate()
                    .map(|(gi, ((((gp, gc), gb), g), r))| {
                        let mut out = Vec::new();
                        if !cut.mine(gi) {
                            return out;
                        }
                        // where the next active member's row starts in r.bytes, and its index in r.ends
                        let (mut at, mut row) = (0usize, 0usize);
                        for (k, x) in g.clone().enumerate() {
                            if !member(x) {
                                continue; // inactive: it has no row
                            }
                            let mut e = Exchange::default();
                            let own = own_of(x);
                            if active[x] {
                                let end = r.ends[row] as usize;
                                row += 1;
                                for y in varint::ascending(&r.bytes[at..end]) {
                                    kick(&mut e, x, y as usize, own);
                                }
                                at = end;
                            } else {
                                for &y in &from[start[x] as usize..start[x + 1] as usize] {
                                    kick(&mut e, x, y as usize, own);
                                }
                            }
                            settle(x, &mut gp[k], &mut gc[k], &mut gb[k], &mut e, &mut out);
                        }
                        // every group's states are held together until the table takes them
                        out.shrink_to_fit();
                        out
                    })
                    .collect();
                (started, out)
            }
            Partners::Candidates { lists, support } => {
                // each group's centre as the pass took it: every pair test below is the pass's,
                // on the same copies (a periodic box) and in the same order of subtraction, so
                // that a pair is kicked on both of its particles or on neither
                let centers: Vec<Option<V>> = groups
                    .par_iter()
                    .map(|g| sphere(domain, pos, g, |i| active[i], |i| support[i]).map(|(c, ..)| c))
                    .collect();
                // an inactive member's pairs are with the active members of the groups whose
                // candidates hold it: those groups, ascending
                let rows = || lists.iter().enumerate().map(|(gi, l)| (gi as u32, l.iter()));
                let (start, from) = transpose(n, rows, |x| !active[x] && member(x));
                let s2 = |i: usize| support[i] * support[i];
                let started = Instant::now();
                let out: Vec<Vec<(u32, Fine<V>)>> = split(parts, state, booked)
                    .zip(lists.par_iter().zip(centers.par_iter()))
                    .enumerate()
                    .map_init(
                        || (Vec::new(), Columns::default(), Vec::new(), Vec::new()),
                        |(cand, cpos, hits, d2), (gi, ((((gp, gc), gb), g), (list, center)))| {
                            let mut out = Vec::new();
                            if !cut.mine(gi) {
                                return out;
                            }
                            // the latest start and the earliest end among the candidates: an
                            // active member that started no earlier and ends no later than
                            // every candidate has no pair on a shorter clock, so `kick` would
                            // return at each of its pairs (a busy pass's members mostly: the
                            // gas around them shares their clock)
                            let (mut latest, mut earliest) = (0u64, u64::MAX);
                            if let Some(c) = center {
                                list.decode_into(cand);
                                for &y in cand.iter() {
                                    latest = latest.max(begin[y as usize]);
                                    earliest = earliest.min(end[y as usize]);
                                }
                                gather_beside(domain, *c, cand, pos, s2, cpos);
                            }
                            for (k, x) in g.clone().enumerate() {
                                if !member(x) {
                                    continue;
                                }
                                let mut e = Exchange::default();
                                let own = own_of(x);
                                if active[x] && begin[x] >= latest && end[x] <= earliest {
                                    // nothing to kick (see above)
                                } else if let (true, Some(c)) = (active[x], center) {
                                    // the force pass's test of member x against its candidates
                                    let px = domain.near(pos[x], *c);
                                    let (hits, d2) = pairs_within(px, s2(x), cpos, hits, d2);
                                    for (&hit, &r2) in hits.iter().zip(d2) {
                                        let y = cand[hit as usize] as usize;
                                        // r2: the bits of (px - cpos[hit]).norm2()
                                        if y != x && r2 != 0.0 {
                                            kick(&mut e, x, y, own);
                                        }
                                    }
                                } else {
                                    // the force pass's test of each active y of a source group
                                    // against candidate x, in that group's frame
                                    for &gs in &from[start[x] as usize..start[x + 1] as usize] {
                                        let gs = gs as usize;
                                        let Some(c) = centers[gs] else { continue };
                                        let px = domain.near(pos[x], c);
                                        for y in groups[gs].clone().filter(|&y| active[y]) {
                                            let r2 = (domain.near(pos[y], c) - px).norm2();
                                            if ((r2 < s2(y)) | (r2 < s2(x))) && r2 != 0.0 {
                                                kick(&mut e, x, y, own);
                                            }
                                        }
                                    }
                                }
                                settle(x, &mut gp[k], &mut gc[k], &mut gb[k], &mut e, &mut out);
                            }
                            out.shrink_to_fit();
                            out
                        },
                    )
                    .collect();
                (started, out)
            }
        };
        if !cut.alone() {
            distributed::note_busy(started);
            let mine = cut.particles(groups, n);
            distributed::share_where(parts, &mine, member);
            distributed::share_where(state, &mine, member);
            distributed::share_where(booked, &mine, member);
            // each group's new states, by group: the ranks' ranges of the cut
            distributed::share(&mut out, &cut.ranges);
        }
        out
    }

    #[cfg(test)]
    fn set_record_fraction(&mut self, fraction: f64) {
        self.record_fraction = fraction;
    }

    #[cfg(test)]
    fn set_grouping(&mut self, max: usize, spread: f64) {
        self.grouping = (max, spread);
    }

    fn permute(&mut self, perm: &[usize]) {
        permute(&mut self.extra, perm);
        self.cache = None;
        self.last = None;
    }

    fn columns(&self) -> Vec<Column> {
        let s = &self.scheme;
        s.fields()
            .iter()
            .enumerate()
            .map(|(k, field)| Column { field: *field, values: self.extra.iter().map(|x| s.field(x, k)).collect() })
            .collect()
    }

    fn save_extra(&self) -> crate::Result<Vec<u8>> {
        crate::codec::encode(&self.extra)
    }

    fn take_widest_reach(&self) -> f64 {
        // each rank saw its own groups' reach (the bits of an f64 >= 0 order as its values)
        f64::from_bits(distributed::ranks().max_u64(self.widest.swap(0, Ordering::Relaxed)))
    }

    fn restore_extra(&mut self, bytes: &[u8], n: usize) -> crate::Result<()> {
        let extra: Vec<S::Extra> = crate::codec::decode(bytes, "the scheme's fields")?;
        if extra.len() != n {
            return Err(crate::Error::input(format!("the scheme's fields of {} particles, not {n}", extra.len())));
        }
        self.extra = extra;
        self.cache = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::neighbours::groups::active_groups;
    use crate::scene::presets::preset;
    use crate::solver::{RunOptions, Sim, Simulation};
    use crate::space::DVec3;

    /// The state of cloud-3d (global stepping) at 2,000 particles after `steps` steps, the
    /// passes' groups merged up to `max` active members spread up to `spread` (a max of 1: the
    /// octree leaves).
    fn cloud_3d_after(steps: usize, max: usize, spread: f64) -> Vec<[u64; 8]> {
        let scene = preset("cloud-3d").expect("preset").with_particles(2000).expect("rescale");
        let mut sim = Simulation::<DVec3>::new(&scene, &RunOptions::default()).expect("build");
        sim.passes.set_grouping(max, spread);
        if max > 1 {
            // the leaves do merge here (else the comparison shows nothing)
            let pos: Vec<DVec3> = sim.particles.iter().map(|p| p.pos).collect();
            let reach: Vec<f64> = sim.particles.iter().map(|p| 2.0 * p.h).collect();
            let merged = active_groups(&sim.groups, |_| true, &pos, &reach, max, spread);
            assert!(merged.len() < sim.groups.len() / 2, "{} groups from {} leaves", merged.len(), sim.groups.len());
        }
        for _ in 0..steps {
            sim.step().expect("step");
        }
        sim.particles
            .iter()
            .map(|p| [p.pos.x, p.pos.y, p.pos.z, p.vel.x, p.vel.y, p.vel.z, p.rho, p.h].map(f64::to_bits))
            .collect()
    }

    /// Global stepping merges the octree leaves into groups (a lattice's leaves hold ~3
    /// particles): in free space no result may depend on how far (here much further than the
    /// solver's own rule).
    #[test]
    fn merged_groups_and_octree_leaves_give_the_same_bits() {
        let (merged, leaves) = (cloud_3d_after(12, 32, 2.0), cloud_3d_after(12, 1, 0.5));
        let differ = merged.iter().zip(&leaves).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "{differ} particles differ");
    }
}
