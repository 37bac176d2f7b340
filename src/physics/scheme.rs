//! The seam between the physics and the machinery: a hydro scheme, as SWIFT splits each scheme
//! into the same few small files (its particle fields, its density and force pair interactions,
//! its per-particle hooks and its timestep).
//!
//! A scheme supplies
//! - its own per-particle fields ([`Scheme::Extra`], kept beside the shared [`Particle`]);
//! - the density pass: what a neighbour contributes ([`Scheme::DensityNbr`]) to the scheme's own
//!   sums ([`Scheme::DensitySum`]), given the kernel values the machinery computes for the
//!   density estimate every scheme shares ([`DensitySum`]), and the "end of density" hook
//!   (Omega, EOS, sound speed);
//! - the force pass: what a particle shows its neighbours ([`Scheme::ForceNbr`], built once per
//!   particle per pass so that per-particle terms are not recomputed per pair), the pair
//!   function, and the "end of force" hook;
//! - the hook at the end of a step (time-dependent viscosity switches) and its timestep.
//!
//! The machinery (src/solver/) owns the parallel loops over neighbour lists, the neighbour
//! search, the time integration and the observers, and never names a physical term. Every method
//! here is called from inside those loops and is meant to inline: a scheme is a concrete type
//! per kernel, monomorphised once per scene by [`super::schemes::visit`]; its optional terms are
//! flags of its constants, tested in the pair function (loop-invariant branches: as type
//! parameters they made 162 solver types, a 33 MB text of which a run mapped 11 MB).

use crate::frame::FieldDef;
use crate::kernel::Kernel;
use crate::particles::Particle;
use crate::space::Vector;

/// The density estimate every scheme shares, summed by the machinery over the neighbours inside
/// the support: rho_i = sum_j m_j W(r_ij, h_i), its h-derivative, and the neighbour count.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DensitySum {
    /// Density rho_i (mass / length^d).
    pub rho: f64,
    /// d rho_i / d h_i = sum_j m_j dW_ij(h_i)/dh (mass / length^(d+1)).
    pub drho_dh: f64,
    /// Neighbours strictly inside the support, self included.
    pub count: u32,
}

/// How a scheme finds its smoothing lengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Smoothing {
    /// The original method: dh/dt = -(h / (rho d)) sum_j m_j v_ij . grad_i W_ij, relaxed each step
    /// toward hfact (m / rho)^(1/d) by `relaxation` (0..1), and reset to it every `reset_every`
    /// steps (0: never).
    Evolve {
        /// Fraction of the gap closed each step (dimensionless).
        relaxation: f64,
        /// Hard reset period in steps (0: never).
        reset_every: u64,
    },
    /// rho_i h_i^d = m_i hfact^d solved by Newton–Raphson to |dh/h| < `tolerance` (Price 2012).
    NewtonRaphson {
        /// Convergence of h (dimensionless).
        tolerance: f64,
    },
}

/// The step-wise constants of the timestep criteria (dimensionless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimestepFactors {
    /// C_cfl in dt = C_cfl h / v_sig.
    pub cfl: f64,
    /// C_force in dt = C_force sqrt(h / |a|).
    pub force: f64,
    /// C_u in dt = C_u u / |du/dt| for cooling gas.
    pub energy: f64,
}

/// A hydro scheme in dimension `V::DIM` (see the module documentation).
pub trait Scheme<V: Vector>: Send + Sync + 'static {
    /// The smoothing kernel.
    type Kernel: Kernel;
    /// The scheme's own per-particle fields (kept in a checkpoint: serde).
    type Extra: Copy + Default + Send + Sync + std::fmt::Debug + serde::Serialize + serde::de::DeserializeOwned;
    /// What a neighbour contributes to the scheme's own density sums.
    type DensityNbr: Copy + Send + Sync;
    /// The scheme's own density sums of one particle (`()` if it has none).
    type DensitySum: Copy + Default + Send + Sync;
    /// What a particle shows its neighbours in the force pass.
    type ForceNbr: Copy + Send + Sync;
    /// The force-pass sums of one particle.
    type ForceSum: Copy + Send + Sync;

    /// The scheme's name, as in scene files.
    fn name(&self) -> &'static str;
    /// How h is found.
    fn smoothing(&self) -> Smoothing;
    /// hfact in h = hfact (m / rho)^(1/d) (dimensionless).
    fn hfact(&self) -> f64;
    /// Whether the internal energy u is evolved.
    fn has_energy(&self) -> bool;

    /// The scheme's fields of a new particle.
    fn init_extra(&self, p: &Particle<V>) -> Self::Extra;

    /// What particle `p` contributes to its neighbours' density sums.
    fn density_nbr(&self, p: &Particle<V>, x: &Self::Extra) -> Self::DensityNbr;
    /// Adds neighbour `j` to the sums `s`, given W(r_ij, h_i) and dW/dh.
    fn density_pair(&self, s: &mut Self::DensitySum, j: &Self::DensityNbr, w: f64, dw_dh: f64);
    /// End of the density pass of one particle: density, Omega, pressure, sound speed.
    fn end_density(&self, p: &mut Particle<V>, x: &mut Self::Extra, base: &DensitySum, s: &Self::DensitySum);

    /// What particle `p` shows its neighbours in the force pass.
    fn force_nbr(&self, p: &Particle<V>, x: &Self::Extra) -> Self::ForceNbr;
    /// The sums of particle `i` before any neighbour.
    fn begin_force(&self, i: &Self::ForceNbr) -> Self::ForceSum;
    /// Adds the pair (i, j) to i's sums: `dx` = r_i - r_j, `r2` = |dx|^2 > 0, and j inside
    /// either support.
    fn force_pair(&self, s: &mut Self::ForceSum, i: &Self::ForceNbr, j: &Self::ForceNbr, dx: V, r2: f64);
    /// End of the force pass of one particle: acceleration, du/dt, dh/dt, signal speed.
    fn end_force(&self, p: &mut Particle<V>, x: &mut Self::Extra, s: &Self::ForceSum);
    /// The acceleration and du/dt in the sums `s` (what the kicks integrate; zero du/dt without
    /// an energy equation): individual stepping reads the rates of single pairs from them.
    fn rates(&self, s: &Self::ForceSum) -> (V, f64);
    /// The velocity a particle showed its neighbours in the force pass (length / time): what its
    /// pair terms' du/dt were computed with. Individual stepping's kinetic-work booking reads it
    /// from the pass's view instead of keeping a copy in every clock.
    fn velocity(&self, n: &Self::ForceNbr) -> V;

    /// A particle between its own steps (individual stepping) whose density, h and internal
    /// energy the machinery has predicted: bring what derives from them (pressure, sound
    /// speed) up to date, as its active neighbours will see it. The default keeps them.
    fn predict(&self, _p: &mut Particle<V>, _x: &mut Self::Extra) {}

    /// End of a step of length `dt` (after the forces): time-dependent switches.
    fn end_step(&self, _p: &Particle<V>, _x: &mut Self::Extra, _dt: f64) {}

    /// The timestep particle `p` allows: dt = min(C_cfl h / v_sig, C_force sqrt(h / |a|)) and,
    /// for cooling gas with an energy equation, C_u u / |du/dt|. (Heating particles are not
    /// limited: gas just ahead of a shock heats from u ~ 0, and limiting it would cut every step
    /// of a blast to the ambient u; measured on sedov-2d, 2.6x the steps for a 10x smaller
    /// energy error.)
    #[inline]
    fn timestep(&self, p: &Particle<V>, _x: &Self::Extra, c: &TimestepFactors) -> f64 {
        let h = p.h;
        let mut dt = if p.vsig > 0.0 { c.cfl * h / p.vsig } else { f64::INFINITY };
        let a = p.acc.norm2().sqrt();
        if a > 0.0 {
            dt = dt.min(c.force * (h / a).sqrt());
        }
        if self.has_energy() && p.dudt < 0.0 {
            dt = dt.min(c.energy * p.u / -p.dudt);
        }
        dt
    }

    /// The scheme's own fields that observers can see (from [`crate::frame::FIELDS`]).
    fn fields(&self) -> &'static [FieldDef] {
        &[]
    }
    /// The value of field `k` of [`Scheme::fields`] for one particle.
    fn field(&self, _x: &Self::Extra, _k: usize) -> f64 {
        f64::NAN
    }
}

/// Receives the concrete scheme a scene asks for: the machinery implements it to build its loops
/// for that type (the physics cannot name the machinery).
pub trait SchemeVisitor<V: Vector> {
    /// What the visit builds.
    type Out;
    /// Called with the scheme, as its own type.
    fn visit<S: Scheme<V>>(self, scheme: S) -> Self::Out;
}
