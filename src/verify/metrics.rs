//! The error metrics of a verification run (DESIGN 6 and 10): L1 norms of density and
//! velocity, the front (shock) radius, energy and momentum conservation, the judgement against
//! bounds, and observed orders of convergence.

use serde::Serialize;

use super::cases::{Bounds, Case, Front, Region};
use crate::analysis::Aabb;
use crate::analysis::blast_fit::{self, FitWindow, SedovFit, interpolate};
use crate::frame::Frame;
use crate::reference::{self, Exact};

/// Momentum must be conserved to this fraction of sum_i m_i |v_i| (pair terms are antisymmetric:
/// round-off only).
pub const MOMENTUM_REL_BOUND: f64 = 1e-10;

/// Error metrics of a final state (`None`: does not apply, or could not be measured).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// L1 density error (dimensionless).
    pub l1_density: Option<f64>,
    /// L1 velocity error (dimensionless).
    pub l1_velocity: Option<f64>,
    /// Front (shock) radius relative error, signed (dimensionless).
    pub front_radius_rel_err: Option<f64>,
    /// Total energy relative change, signed (dimensionless).
    pub energy_rel_err: Option<f64>,
    /// |change of total momentum| (mass x velocity).
    pub momentum_abs_err: Option<f64>,
    /// sum_i m_i |v_i| at the end: the scale of the momentum error (mass x velocity).
    pub momentum_scale: f64,
    /// The blast energy fitted to the simulated shock radii by the Sedov law (energy; the
    /// `trinity-3d` case, see [`sedov_fit`]).
    pub fitted_energy: Option<f64>,
    /// Its relative error against the energy deposited, signed (dimensionless).
    pub energy_fit_rel_err: Option<f64>,
}

/// Points at which the exact profile is sampled to find its peak.
const PEAK_SAMPLES: usize = 20_000;

/// Radius of the density peak of the particles: radial bins about one particle spacing wide
/// (mean density per bin), refined by a parabola through the highest bin and its neighbours.
pub fn particle_density_peak(state: &Frame) -> Option<f64> {
    let n = state.len();
    if n < 3 {
        return None;
    }
    let r: Vec<f64> = (0..n).map(|i| state.coordinate(i).abs()).collect();
    let r_max = r.iter().copied().fold(0.0, f64::max);
    if r_max <= 0.0 {
        return None;
    }
    // the particles fill about a ball of radius r_max: one spacing is (volume / N)^(1/d)
    let d = state.dim as f64;
    let rho = state.density();
    let volume = crate::space::unit_ball_volume(state.dim) * r_max.powf(d);
    let width = (volume / n as f64).powf(1.0 / d);
    let bins = ((r_max / width).ceil() as usize).clamp(3, 10_000);
    let width = r_max / bins as f64 * (1.0 + 1e-12);
    let mut sum = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    for i in 0..n {
        let b = ((r[i] / width) as usize).min(bins - 1);
        sum[b] += rho[i];
        count[b] += 1;
    }
    let mean: Vec<Option<f64>> = (0..bins).map(|b| (count[b] > 0).then(|| sum[b] / count[b] as f64)).collect();
    let (k, _) = mean.iter().enumerate().filter_map(|(b, m)| m.map(|m| (b, m))).max_by(|a, b| a.1.total_cmp(&b.1))?;
    let centre = |b: usize| (b as f64 + 0.5) * width;
    match (k.checked_sub(1).and_then(|a| mean[a]), mean.get(k + 1).copied().flatten(), mean[k]) {
        (Some(a), Some(c), Some(b)) => {
            let curv = a - 2.0 * b + c;
            let shift = if curv < 0.0 { (0.5 * (a - c) / curv).clamp(-0.5, 0.5) } else { 0.0 };
            Some(centre(k) + shift * width)
        }
        _ => Some(centre(k)),
    }
}

/// Coordinate of the peak of the exact density over 0 <= r <= `r_max` at time `t`.
pub fn exact_density_peak(reference: &dyn Exact, t: f64, r_max: f64) -> Option<f64> {
    let at = reference.at(t);
    let mut best = (f64::NEG_INFINITY, None);
    for k in 0..=PEAK_SAMPLES {
        let r = r_max * k as f64 / PEAK_SAMPLES as f64;
        let rho = at.density(r);
        if rho > best.0 {
            best = (rho, Some(r));
        }
    }
    best.1
}

/// Total momentum sum_i m_i v_i of `frame`.
pub fn momentum(frame: &Frame) -> [f64; 3] {
    let mut p = [0.0; 3];
    for i in 0..frame.len() {
        for k in 0..3 {
            p[k] += frame.masses[i] * frame.velocities[i][k];
        }
    }
    p
}

/// Mass-weighted mean of |r - r_com|^2 of `frame`.
pub fn mean_r2(frame: &Frame) -> f64 {
    let (pos, mass) = (&frame.positions, &frame.masses);
    let total: f64 = mass.iter().sum();
    let mut c = [0.0; 3];
    for i in 0..frame.len() {
        for k in 0..3 {
            c[k] += mass[i] * pos[i][k] / total;
        }
    }
    (0..frame.len()).map(|i| mass[i] * (0..3).map(|k| (pos[i][k] - c[k]).powi(2)).sum::<f64>()).sum::<f64>() / total
}

fn norm(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// The signed relative error of the worst semi-axis of `frame` against `reference`.
pub fn semi_axes_rel_err(reference: &dyn Exact, frame: &Frame) -> Option<f64> {
    let measured = reference::measured_semi_axes(reference, frame)?;
    let exact = reference.semi_axes(frame.time())?;
    (0..frame.dim).map(|k| measured[k] / exact[k] - 1.0).max_by(|a, b| a.abs().total_cmp(&b.abs()))
}

/// The metrics of the final `state` against `reference`, for `case`, given the `initial` state.
/// `e0`/`e1` are the total energies at the start and the end; `shock_track` the (time, shock
/// radius) of every step, for the cases that fit the Sedov law (empty otherwise), and
/// `doublings` the times a growing box doubled (`[growth]`; empty otherwise).
#[allow(clippy::too_many_arguments)]
pub fn metrics(
    case: &Case,
    reference: &dyn Exact,
    initial: &Frame,
    state: &Frame,
    e0: f64,
    e1: f64,
    shock_track: &[(f64, f64)],
    doublings: &[f64],
) -> Metrics {
    let t = state.time();
    let at = reference.at(t);
    let (lo, hi) = match case.region {
        Region::Reference => reference.l1_region(t),
        Region::Within(r) => (-r, r),
    };
    let rho = state.density();
    let l1_density = reference::l1_norm(state, at.as_ref(), lo, hi, |i, x| {
        let e = at.density(x);
        ((rho[i] - e).abs(), e)
    });
    // the velocity error is the norm of the vector difference from the exact field (along x in
    // 1D, radial for the radial solutions, the linear field of the ellipsoid), so a tangential
    // error counts too
    let l1_velocity = reference::l1_norm(state, at.as_ref(), lo, hi, |i, _| {
        let v_e = reference::velocity_vector(at.as_ref(), state, i);
        let v = state.velocities[i];
        (norm([v[0] - v_e[0], v[1] - v_e[1], v[2] - v_e[2]]), norm(v_e))
    });
    let mut fit = None;
    let front = match case.front {
        Front::SecondMoment => {
            reference.mean_r2(t).filter(|e| *e > 0.0).map(|exact| (mean_r2(state) / exact).sqrt() - 1.0)
        }
        Front::SemiAxes => semi_axes_rel_err(reference, state),
        Front::SedovLaw { at } => {
            fit = sedov_fit(reference, initial, shock_track, doublings);
            interpolate(shock_track, at).zip(reference.front(at)).map(|(sph, exact)| sph / exact - 1.0)
        }
        Front::DensityPeak => {
            let r_max = (0..state.len()).map(|i| state.coordinate(i).abs()).fold(0.0, f64::max);
            match (particle_density_peak(state), exact_density_peak(reference, t, r_max)) {
                (Some(sph), Some(exact)) if exact > 0.0 => Some(sph / exact - 1.0),
                _ => None,
            }
        }
        Front::None => None,
    };
    let (p0, p1) = (momentum(initial), momentum(state));
    let dp = norm([p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]]);
    let scale: f64 = (0..state.len()).map(|i| state.masses[i] * norm(state.velocities[i])).sum();
    let energy_in = reference.blast_energy();
    Metrics {
        l1_density,
        l1_velocity,
        front_radius_rel_err: front,
        energy_rel_err: (e0 != 0.0).then(|| (e1 - e0) / e0.abs()),
        momentum_abs_err: Some(dp),
        momentum_scale: scale,
        fitted_energy: fit.map(|f| f.energy),
        energy_fit_rel_err: fit.zip(energy_in).map(|(f, e)| f.energy / e - 1.0),
    }
}

/// The Sedov-law energy fitted to `track` (time, shock radius) over the window of
/// [`crate::analysis::blast_fit`], whose spacing, box and ambient sound speed come from the `initial`
/// state (the median pressure and density of its particles are the ambient gas's), the
/// spacing and box doubling at each of `doublings` (a growing box).
pub fn sedov_fit(reference: &dyn Exact, initial: &Frame, track: &[(f64, f64)], doublings: &[f64]) -> Option<SedovFit> {
    let mut window = fit_window(initial)?;
    window.doublings = doublings.to_vec();
    let energy = reference.blast_energy()?;
    blast_fit::fit_energy(track, &window, |t| reference.front(t).unwrap_or(f64::NAN), energy)
}

/// The fit window of a blast whose initial state is `initial` (centred on the origin).
pub fn fit_window(initial: &Frame) -> Option<FitWindow> {
    let n = initial.len();
    let b = Aabb::of(initial)?;
    let dim = initial.dim;
    let half_side = (0..dim).map(|k| b.max[k].min(-b.min[k])).fold(f64::INFINITY, f64::min);
    let volume: f64 = (0..dim).map(|k| b.size(k)).product();
    let spacing = (volume / n.max(1) as f64).powf(1.0 / dim as f64);
    let median = |v: &[f64]| -> Option<f64> {
        let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied()
    };
    let rho = median(initial.density())?;
    let p = median(initial.values(crate::frame::PRESSURE.name)?)?;
    let gamma = initial_gamma(initial, rho, p)?;
    Some(FitWindow { dim, spacing, half_side, sound_speed: (gamma * p / rho).sqrt(), doublings: Vec::new() })
}

/// gamma of the ambient gas from u = P / ((gamma - 1) rho) of the median particle.
fn initial_gamma(initial: &Frame, rho: f64, p: f64) -> Option<f64> {
    let u = initial.values(crate::frame::U.name)?;
    let mut u: Vec<f64> = u.to_vec();
    u.sort_by(f64::total_cmp);
    let u = *u.get(u.len() / 2)?;
    (u > 0.0 && rho > 0.0).then(|| 1.0 + p / (rho * u))
}

/// Judges `m` against `b`: `None` if every bound holds, else what failed.
pub fn judge(m: &Metrics, b: &Bounds) -> Option<String> {
    let mut failed = Vec::new();
    let mut check = |name: &str, value: Option<f64>, bound: Option<f64>| {
        if let Some(bound) = bound {
            match value {
                Some(v) if v.is_finite() && v.abs() <= bound => {}
                Some(v) => failed.push(format!("{name} {v:+.3e} exceeds {bound:.1e}")),
                None => failed.push(format!("{name} could not be measured")),
            }
        }
    };
    check("l1_density", m.l1_density, b.l1_density);
    check("l1_velocity", m.l1_velocity, b.l1_velocity);
    check("front_radius_rel_err", m.front_radius_rel_err, b.front_radius_rel_err);
    check("energy_rel_err", m.energy_rel_err, b.energy_rel_err);
    check("fitted energy (yield) error", m.energy_fit_rel_err, b.energy_fit_rel_err);
    let p_bound = MOMENTUM_REL_BOUND * m.momentum_scale;
    check("momentum_abs_err", m.momentum_abs_err, Some(p_bound));
    (!failed.is_empty()).then(|| failed.join("; "))
}

/// Observed orders of convergence of a series of runs of one case (coarsest first).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ObservedOrders {
    /// Order of the L1 density error in the particle spacing.
    pub l1_density: Option<f64>,
    /// Order of the L1 velocity error.
    pub l1_velocity: Option<f64>,
    /// Order of |front radius error|.
    pub front_radius_rel_err: Option<f64>,
    /// Order of |energy error|.
    pub energy_rel_err: Option<f64>,
}

/// The observed order p of `err ∝ dx^p`, dx ∝ N^(-1/d): least-squares slope of ln err against
/// ln dx over the runs that have the metric. `None` with fewer than two points.
pub fn observed_order(dim: usize, points: &[(usize, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(n, e)| *n > 0 && e.is_finite() && *e > 0.0)
        .map(|(n, e)| (-(*n as f64).ln() / dim as f64, e.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let k = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / k;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / k;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observed_order_of_a_power_law() {
        // err = dx^2 with dx = N^(-1/2) in 2D: err = 1/N
        let pts: Vec<(usize, f64)> = [100usize, 400, 1600].iter().map(|&n| (n, 1.0 / n as f64)).collect();
        let p = observed_order(2, &pts).expect("order");
        assert!((p - 2.0).abs() < 1e-12, "{p}");
        assert_eq!(observed_order(2, &pts[..1]), None);
    }

    #[test]
    fn judge_names_what_failed() {
        let b = Bounds {
            l1_density: Some(0.01),
            l1_velocity: None,
            front_radius_rel_err: Some(0.1),
            energy_rel_err: None,
            energy_fit_rel_err: None,
        };
        let m = Metrics {
            l1_density: Some(0.02),
            front_radius_rel_err: None,
            momentum_abs_err: Some(0.0),
            momentum_scale: 1.0,
            ..Default::default()
        };
        let why = judge(&m, &b).unwrap_or_default();
        assert!(why.contains("l1_density") && why.contains("front_radius_rel_err could not"), "{why}");
        let ok = Metrics { l1_density: Some(0.005), front_radius_rel_err: Some(-0.05), ..m };
        assert_eq!(judge(&ok, &b), None);
    }
}
