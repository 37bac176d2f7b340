//! Verification against exact solutions (DESIGN 6 and 10): the seven cases, their error norms,
//! their acceptance bounds and the observed order of convergence.
//!
//! Each case runs its preset to `t_end` and compares the final state with the exact solution
//! attached to the scene ([`crate::reference::Exact`]), through the same interface whatever the solution is, so
//! a case whose preset or solution is added later is picked up without a change here. The norms:
//! - L1 of f (density or velocity) = mean_i |f_i - f_exact(r_i)| / max_i |f_exact(r_i)| over the
//!   particles in the case's region (DESIGN 6); for the velocity |f_i - f_exact| is the norm of
//!   the vector difference v_i - v_exact(r_i) r_hat_i, so a tangential error counts too.
//! - Front radius: for the gas balls from the mass-weighted second moment about the centre of
//!   mass, <r^2> = R^2 d / (d + 2n + 2), n = 1/(gamma - 1), compared as sqrt(<r^2>_SPH /
//!   <r^2>_exact) - 1; for the Sedov blasts the radius of the density peak (radial bins one
//!   particle spacing wide, refined by a parabola through the peak bin and its neighbours)
//!   against the peak of the exact profile, which is the shock.
//! - energy_rel_err = (E(t_end) - E(0)) / |E(0)|, E = kinetic + internal (a barotropic gas with
//!   artificial viscosity loses the energy the viscosity dissipates: the bound says how much).
//! - momentum_abs_err = |sum_i m_i v_i (t_end) - sum_i m_i v_i (0)|; it must stay below
//!   [`metrics::MOMENTUM_REL_BOUND`] times sum_i m_i |v_i| (round-off).
//!
//! Bounds ([`cases::Bounds`]) are stated at the preset resolution N_ref, from measurements (see each
//! case); at another resolution N the error bounds scale as (dx / dx_ref)^p with dx ∝ N^(-1/d)
//! and p the case's order for that metric ([`Case::orders`]), and are never tightened below the N_ref bound
//! ([`Case::bounds_at`]). `--convergence` measures the actual orders.
//!
//! The runs read the initial and final states as [`Frame`](crate::frame::Frame)s, the observer
//! view every scene has.
//!
//! Files: [`cases`] (the cases and their bounds), [`metrics`] (the norms, the front radii, the
//! judgement), [`runner`] (running a case, convergence studies), [`report`] (the table, the JSON
//! lines, the `verify` command).

pub mod cases;
pub mod metrics;
pub mod report;
pub mod runner;

pub use cases::{CASES, Case, case, check_overrides, select};
pub use metrics::{Metrics, ObservedOrders, observed_order};
pub use report::{command, table_row};
pub use runner::{
    CONVERGENCE_LEVELS, CONVERGENCE_SPACING_RATIO, Outcome, convergence, convergence_counts, observed_orders, run_case,
    run_scene,
};
