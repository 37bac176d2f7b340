//! Time integration: the original leapfrog and kick–drift–kick, over the particles' shared state.
//!
//! Original leapfrog (a midpoint scheme, two force evaluations a step):
//!   v_{n+1/2} = v_n + dt/2 a_n,  r_{n+1/2} = r_n + dt/2 v_n,
//!   v_{n+1} = v_n + dt a_{n+1/2},  r_{n+1} = r_n + dt/2 (v_n + v_{n+1}).
//! Kick–drift–kick (one force evaluation a step, symplectic; Springel 2005, MNRAS 364, 1105):
//!   v_{n+1/2} = v_n + dt/2 a_n,  r_{n+1} = r_n + dt v_{n+1/2},  v_{n+1} = v_{n+1/2} + dt/2 a_{n+1}.
//! h and (with an energy equation) u are advanced like v.

use crate::error::Result;
use crate::particles::Particle;
use crate::space::Vector;

/// Largest factor by which dt may grow from one step to the next.
pub const MAX_DT_GROWTH: f64 = 2.0;

/// With an energy equation, the first step takes this fraction of the allowed dt and the growth
/// limit ramps it up: at t = 0 the criteria know nothing of how fast the state is about to
/// change (a blast's pressure has not yet set anything moving). Measured on sedov-2d at 4096
/// particles: total-energy error 1.16e-3 with a full first step, 7.8e-4 with the ramp, for 3
/// more steps. Barotropic scenes take the full first step.
pub const FIRST_STEP_FRACTION: f64 = 1.0 / 16.0;

/// One step of the original leapfrog. `p` holds the derivatives at its state on entry and on
/// exit; `eval` recomputes them (density, forces) at the current positions. `energy`: whether
/// u is evolved.
pub fn leapfrog_step<V: Vector>(
    p: &mut [Particle<V>],
    dt: f64,
    energy: bool,
    mut eval: impl FnMut(&mut [Particle<V>]) -> Result<()>,
) -> Result<()> {
    let half = 0.5 * dt;
    let start: Vec<(V, f64, f64)> = p.iter().map(|q| (q.vel, q.h, q.u)).collect();
    for (q, &(v0, _, _)) in p.iter_mut().zip(&start) {
        q.pos += v0 * half;
        q.vel += q.acc * half;
        q.h += q.dhdt * half;
        if energy {
            q.u += q.dudt * half;
        }
    }
    eval(p)?;
    for (q, &(v0, h0, u0)) in p.iter_mut().zip(&start) {
        let v1 = v0 + q.acc * dt;
        q.pos += v1 * half; // r_{n+1/2} + dt/2 v_{n+1} = r_n + dt/2 (v_n + v_{n+1})
        q.vel = v1;
        q.h = h0 + q.dhdt * dt;
        if energy {
            q.u = u0 + q.dudt * dt;
        }
    }
    Ok(())
}

/// One kick–drift–kick step. The forces are evaluated with velocities and energies predicted
/// to the end of the step (v_{n+1/2} + dt/2 a_n), as Phantom does, then corrected.
pub fn kdk_step<V: Vector>(
    p: &mut [Particle<V>],
    dt: f64,
    energy: bool,
    mut eval: impl FnMut(&mut [Particle<V>]) -> Result<()>,
) -> Result<()> {
    let half = 0.5 * dt;
    let mut kicked: Vec<(V, f64)> = Vec::with_capacity(p.len());
    for q in p.iter_mut() {
        let vh = q.vel + q.acc * half;
        q.pos += vh * dt;
        q.vel = vh + q.acc * half;
        q.h += q.dhdt * dt;
        let uh = if energy {
            let uh = q.u + q.dudt * half;
            q.u = uh + q.dudt * half;
            uh
        } else {
            0.0
        };
        kicked.push((vh, uh));
    }
    eval(p)?;
    for (q, &(vh, uh)) in p.iter_mut().zip(&kicked) {
        q.vel = vh + q.acc * half;
        if energy {
            q.u = uh + q.dudt * half;
        }
    }
    Ok(())
}
