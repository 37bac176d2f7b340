//! The energy of a blast from its shock radii R(t), as G. I. Taylor (1950) found the Trinity
//! yield from photographs: the Sedov–Taylor law `R = xi0 (E t^2 / rho0)^(1/(d+2))` fitted in log
//! space, `ln R = ln xi0 + (ln E + 2 ln t - ln rho0) / (d + 2)`, with the exponent fixed and E
//! free. Least squares over `n` log-spaced times gives
//! `ln E = ln E_ref + (d + 2) mean_t ln(R(t) / R_ref(t))` for any reference blast `R_ref` of
//! energy `E_ref` with the same xi0 and rho0 (the exact solution's), which is how it is computed.
//!
//! The law holds while the shock is strong and a measured radius means something, so only times
//! in a window count (all criteria scale-free): the radius at least [`FIT_MIN_SPACINGS`]
//! particle spacings (resolved), at most [`FIT_BOX_FRACTION`] of the distance from the blast to
//! the nearest face of the box (inside it, away from the free surface), and the shock Mach
//! number squared, (dR/dt)^2 / c0^2 with dR/dt = 2 R / ((d + 2) t), at least [`FIT_MIN_MACH2`]
//! (strong: the post-shock pressure then exceeds the ambient one by more than ten).

/// Smallest radius fitted, in mean particle spacings of the initial state (dimensionless).
pub const FIT_MIN_SPACINGS: f64 = 4.0;
/// Largest radius fitted, as a fraction of the distance from the centre to the nearest box face.
pub const FIT_BOX_FRACTION: f64 = 0.8;
/// Smallest shock Mach number squared fitted (dimensionless): the strong-shock regime.
pub const FIT_MIN_MACH2: f64 = 10.0;
/// Log-spaced times at which the track is sampled for the fit.
pub const FIT_SAMPLES: usize = 64;

/// Where the Sedov law is fitted, and what the gas around the blast is.
#[derive(Clone, Debug, PartialEq)]
pub struct FitWindow {
    /// Dimension.
    pub dim: usize,
    /// Mean particle spacing of the initial state (length).
    pub spacing: f64,
    /// Distance from the blast to the nearest face of the box (length).
    pub half_side: f64,
    /// Ambient sound speed (length / time).
    pub sound_speed: f64,
    /// The times at which a growing box doubled (`[growth]`), each doubling the spacing and the
    /// distance to the faces from then on (empty: a fixed box).
    pub doublings: Vec<f64>,
}

impl FitWindow {
    /// Whether a radius `r` at time `t` is in the window.
    pub fn contains(&self, t: f64, r: f64) -> bool {
        let speed = 2.0 * r / ((self.dim as f64 + 2.0) * t);
        // the box of the time: the growth's doublings at or before t (a step that reaches a
        // doubling is recorded after it)
        let scale = (self.doublings.iter().filter(|&&d| d <= t).count() as f64).exp2();
        t > 0.0
            && r >= FIT_MIN_SPACINGS * self.spacing * scale
            && r <= FIT_BOX_FRACTION * self.half_side * scale
            && speed * speed >= FIT_MIN_MACH2 * self.sound_speed * self.sound_speed
    }
}

/// The outcome of a fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SedovFit {
    /// The fitted energy (energy).
    pub energy: f64,
    /// First and last time of the window (time).
    pub t_range: (f64, f64),
    /// Samples fitted.
    pub samples: usize,
}

/// The radius of `track` (time, radius; increasing times) at `t`, interpolated linearly; `None`
/// outside it.
pub fn interpolate(track: &[(f64, f64)], t: f64) -> Option<f64> {
    let k = track.partition_point(|p| p.0 < t);
    match (k.checked_sub(1).map(|j| track[j]), track.get(k)) {
        (_, Some(&(tk, rk))) if tk == t => Some(rk),
        (Some((t0, r0)), Some(&(t1, r1))) if t1 > t0 => Some(r0 + (r1 - r0) * (t - t0) / (t1 - t0)),
        _ => None,
    }
}

/// Fits the energy to `track` over the times in `window`, against the reference blast `exact_r`
/// (its radius at a time) of energy `energy_ref`. `None` with fewer than two samples in the window.
pub fn fit_energy(
    track: &[(f64, f64)],
    window: &FitWindow,
    exact_r: impl Fn(f64) -> f64,
    energy_ref: f64,
) -> Option<SedovFit> {
    let inside: Vec<&(f64, f64)> = track.iter().filter(|(t, r)| window.contains(*t, *r)).collect();
    let (first, last) = (inside.first()?.0, inside.last()?.0);
    if last.partial_cmp(&first) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let (l0, l1) = (first.ln(), last.ln());
    let mut sum = 0.0;
    let mut n = 0usize;
    for k in 0..FIT_SAMPLES {
        let t = (l0 + (l1 - l0) * k as f64 / (FIT_SAMPLES - 1) as f64).exp().clamp(first, last);
        if let Some(r) = interpolate(track, t) {
            let r_ref = exact_r(t);
            if r > 0.0 && r_ref > 0.0 {
                sum += (r / r_ref).ln();
                n += 1;
            }
        }
    }
    (n >= 2).then(|| SedovFit {
        energy: energy_ref * ((window.dim as f64 + 2.0) * sum / n as f64).exp(),
        t_range: (first, last),
        samples: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const WINDOW: FitWindow =
        FitWindow { dim: 3, spacing: 1.0, half_side: 100.0, sound_speed: 0.001, doublings: Vec::new() };

    #[test]
    fn recovers_the_energy_of_a_sedov_track() -> Result<(), String> {
        // R = (E t^2)^(1/5) with E = 3, fitted against E_ref = 1
        let law = |e: f64| move |t: f64| (e * t * t).powf(0.2);
        let track: Vec<(f64, f64)> = (1..400).map(|k| k as f64 * 0.5).map(|t| (t, law(3.0)(t))).collect();
        let fit = fit_energy(&track, &WINDOW, law(1.0), 1.0).ok_or("no fit")?;
        assert!((fit.energy / 3.0 - 1.0).abs() < 1e-3, "{fit:?}");
        // the window: R >= 4 spacings from t = sqrt(1024/3) = 18.5; R <= 80 and Mach^2 >= 10
        // (t <= 4550) hold to the end of the track
        assert_eq!(fit.t_range, (18.5, 199.5), "{fit:?}");
        Ok(())
    }

    #[test]
    fn a_radius_one_percent_short_is_five_percent_less_energy() -> Result<(), String> {
        let law = |e: f64| move |t: f64| (e * t * t).powf(0.2);
        let track: Vec<(f64, f64)> = (1..400).map(|k| k as f64 * 0.5).map(|t| (t, 0.99 * law(1.0)(t))).collect();
        let fit = fit_energy(&track, &WINDOW, law(1.0), 1.0).ok_or("no fit")?;
        // to the error of the linear interpolation of the track (5e-6 here: samples 0.5 apart)
        assert!((fit.energy / 0.99f64.powi(5) - 1.0).abs() < 1e-4, "{fit:?}");
        Ok(())
    }

    #[test]
    fn a_growing_box_moves_the_window_with_its_doublings() {
        let grown = FitWindow { doublings: vec![10.0, 20.0], ..WINDOW };
        // before the first doubling as the fixed box; from it on, 2 then 4 spacings of 1
        assert!(grown.contains(5.0, 5.0) && WINDOW.contains(5.0, 5.0));
        assert!(!grown.contains(10.0, 7.0) && grown.contains(10.0, 8.0));
        assert!(grown.contains(25.0, 300.0) && !WINDOW.contains(25.0, 300.0), "inside 0.8 of a half-side of 400");
        assert!(!grown.contains(25.0, 15.0), "under 4 spacings of 4");
    }

    #[test]
    fn interpolation_and_empty_windows() {
        let track = [(1.0, 10.0), (2.0, 20.0), (4.0, 30.0)];
        assert_eq!(interpolate(&track, 1.5), Some(15.0));
        assert_eq!(interpolate(&track, 4.0), Some(30.0));
        assert_eq!(interpolate(&track, 1.0), Some(10.0));
        assert_eq!(interpolate(&track, 0.5), None);
        assert_eq!(interpolate(&track, 5.0), None);
        // every radius below four spacings: nothing to fit
        let small = [(1.0, 1.0), (2.0, 2.0)];
        assert_eq!(fit_energy(&small, &WINDOW, |t| t, 1.0), None);
    }
}
