//! Ranges that the views share: the box every particle view frames and the colour range of each
//! field, rounded outward to "nice" numbers (1, 2, 5 times a power of ten) so that they change in
//! steps rather than every frame, and shared by every scene of one recording (`blastwave
//! compare`: the same physical scale and colour range in all particle views and maps).
//!
//! Each scene reports its latest extent and field range; what it draws with is the union of the
//! latest reports of all scenes, rounded. The rounding is a pure function of the union, so two
//! scenes that log after the same reports draw with identical ranges.

use std::collections::BTreeMap;
use std::sync::Mutex;

use super::colormap::ColorScale;
use crate::analysis::Aabb;

/// Number of intervals a framed box is divided into when it is rounded (dimensionless): the box
/// grows in steps of a tenth to a twenty-fifth of its size.
const BOX_STEPS: f64 = 10.0;

/// Margin added around the union of the scenes' boxes before rounding, as a fraction of its
/// largest side (dimensionless): the outermost particles' kernels (and so the density map)
/// reach past the particles themselves.
const BOX_MARGIN: f64 = 0.05;

/// Number of intervals a linear colour range is rounded to (dimensionless).
const LINEAR_STEPS: f64 = 5.0;

/// The smallest nice number (1, 2 or 5 times a power of ten) >= `x`. `x` must be positive and
/// finite.
pub fn nice_at_least(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * p).find(|&v| v >= x * (1.0 - 1e-12)).unwrap_or(10.0 * p)
}

/// The largest nice number (1, 2 or 5 times a power of ten) <= `x`. `x` must be positive and
/// finite.
pub fn nice_at_most(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [10.0, 5.0, 2.0, 1.0].iter().map(|m| m * p).find(|&v| v <= x * (1.0 + 1e-12)).unwrap_or(p)
}

/// k times 10^e, computed so that it is the decimal number it reads as (3 x 0.2 is 0.6, not
/// 0.6000000000000001): by division when e < 0.
fn decimal(k: f64, e: i32) -> f64 {
    if e >= 0 { k * 10f64.powi(e) } else { k / 10f64.powi(-e) }
}

/// `step` as a mantissa (1, 2 or 5) and a power of ten.
fn split(step: f64) -> (f64, i32) {
    let e = step.log10().floor() as i32;
    ((step / 10f64.powi(e)).round(), e)
}

/// The `k`-th multiple of the nice number `step`, as a clean decimal.
fn multiple(k: f64, step: f64) -> f64 {
    let (m, e) = split(step);
    decimal(k * m, e)
}

/// `[lo, hi]` widened to multiples of a nice step of about `(hi - lo) / steps`.
fn round_out(lo: f64, hi: f64, steps: f64) -> (f64, f64) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (lo, hi);
    }
    let step = nice_at_least(span / steps);
    (multiple((lo / step).floor(), step), multiple((hi / step).ceil(), step))
}

/// The colour scale widened to nice numbers: a logarithmic one to 1-2-5 values, a linear one to
/// multiples of a nice step (kept at 0 when it was >= 0).
pub fn nice_scale(scale: ColorScale) -> ColorScale {
    if scale.log {
        return ColorScale { min: nice_at_most(scale.min), max: nice_at_least(scale.max), log: true };
    }
    let (mut lo, hi) = round_out(scale.min, scale.max, LINEAR_STEPS);
    if scale.min >= 0.0 {
        lo = lo.max(0.0);
    }
    ColorScale { min: lo, max: hi, log: false }
}

/// The box widened to multiples of a nice step of about a tenth of its largest side, on every
/// axis that has an extent (a flat axis stays flat).
pub fn nice_box(b: Aabb) -> Aabb {
    let side = b.largest_side();
    if !(side.is_finite() && side > 0.0) {
        return b;
    }
    let step = nice_at_most(side / BOX_STEPS);
    let mut out = b;
    for k in 0..3 {
        if b.size(k) > 0.0 {
            out.min[k] = multiple((b.min[k] / step).floor(), step);
            out.max[k] = multiple((b.max[k] / step).ceil(), step);
        }
    }
    out
}

/// Tick values for an axis or a colour bar over `[lo, hi]`: about `count` multiples of a nice
/// step (linear), or the 1-2-5 values (log; only the powers of ten when there are more than
/// three decades).
pub fn ticks(lo: f64, hi: f64, count: usize, log: bool) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return if lo.is_finite() { vec![lo] } else { Vec::new() };
    }
    if log && lo > 0.0 {
        let decades = (hi / lo).log10();
        let mantissas: &[f64] = if decades > 3.0 {
            &[1.0]
        } else if decades > 1.2 {
            &[1.0, 3.0]
        } else {
            &[1.0, 2.0, 5.0]
        };
        let mut out = Vec::new();
        let mut e = lo.log10().floor() as i32;
        while decimal(1.0, e) <= hi * 1.0001 {
            for &m in mantissas {
                let v = decimal(m, e);
                if v >= lo * 0.9999 && v <= hi * 1.0001 {
                    out.push(v);
                }
            }
            e += 1;
        }
        return out;
    }
    let step = nice_at_least((hi - lo) / count.max(1) as f64);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| multiple(k as f64, step)).collect()
}

/// A short label for a tick value: at most three significant digits, exponent form outside
/// 1e-3 ..= 1e4.
pub fn label(v: f64) -> String {
    if v == 0.0 {
        return "0".to_owned();
    }
    let a = v.abs();
    if !(1e-3..1e4).contains(&a) {
        let s = format!("{v:.2e}");
        // 2.50e-3 -> 2.5e-3, 1.00e5 -> 1e5
        return match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
            None => s,
        };
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s }
}

#[derive(Default)]
struct State {
    /// Latest box of each scene.
    boxes: Vec<Option<Aabb>>,
    /// Per field: latest raw (min, max) of each scene.
    ranges: BTreeMap<&'static str, Vec<Option<(f64, f64)>>>,
}

/// The boxes and colour ranges of every scene of a recording (see the module documentation).
#[derive(Default)]
pub struct SharedScales {
    state: Mutex<State>,
}

impl std::fmt::Debug for SharedScales {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SharedScales").finish_non_exhaustive()
    }
}

impl SharedScales {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// A new scene; returns its index for the other calls.
    pub fn register(&self) -> usize {
        let mut s = self.lock();
        s.boxes.push(None);
        s.boxes.len() - 1
    }

    /// Records the latest box of `scene` and returns the nice box around every scene's latest,
    /// with a margin.
    pub fn frame_box(&self, scene: usize, b: Aabb) -> Aabb {
        let mut s = self.lock();
        if let Some(slot) = s.boxes.get_mut(scene) {
            *slot = Some(b);
        }
        let mut union = s.boxes.iter().flatten().fold(b, |acc, x| acc.union(x));
        let pad = BOX_MARGIN * union.largest_side();
        for k in 0..3 {
            if union.size(k) > 0.0 {
                union.min[k] -= pad;
                union.max[k] += pad;
            }
        }
        nice_box(union)
    }

    /// Records the latest (raw) range of `field` in `scene` and returns the nice colour scale
    /// over every scene's latest range of that field (logarithmic by the rule of
    /// [`ColorScale::fit`] applied to the union).
    pub fn color_scale(&self, scene: usize, field: &'static str, raw: ColorScale) -> ColorScale {
        let mut s = self.lock();
        let scenes = s.boxes.len().max(scene + 1);
        let list = s.ranges.entry(field).or_default();
        list.resize(scenes, None);
        list[scene] = Some((raw.min, raw.max));
        let (lo, hi) = list.iter().flatten().fold((raw.min, raw.max), |(a, b), &(lo, hi)| (a.min(lo), b.max(hi)));
        nice_scale(ColorScale::fit(&[lo, hi]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_numbers() {
        assert_eq!(nice_at_least(0.31), 0.5);
        assert_eq!(nice_at_least(2.0), 2.0);
        assert_eq!(nice_at_least(7.0), 10.0);
        assert_eq!(nice_at_most(0.31), 0.2);
        assert_eq!(nice_at_most(1.0), 1.0);
        assert_eq!(nice_at_most(9.9e-4), 5e-4);
    }

    #[test]
    fn scales_round_outward_and_stay_put_for_small_changes() {
        let a = nice_scale(ColorScale { min: 0.013, max: 3.7, log: true });
        assert_eq!((a.min, a.max, a.log), (0.01, 5.0, true));
        let b = nice_scale(ColorScale { min: 0.012, max: 3.9, log: true });
        assert_eq!(a, b, "a small change of the data does not move the scale");
        let l = nice_scale(ColorScale { min: 0.3, max: 9.2, log: false });
        assert_eq!((l.min, l.max), (0.0, 10.0));
        let n = nice_scale(ColorScale { min: -0.7, max: 0.8, log: false });
        assert!(n.min <= -0.7 && n.max >= 0.8 && n.max - n.min <= 2.0, "{n:?}");
    }

    #[test]
    fn boxes_round_outward_on_their_own_axes() {
        let b = nice_box(Aabb { min: [-1.03, -0.52, 0.0], max: [0.98, 0.49, 0.0] });
        assert_eq!(b.min, [-1.2, -0.6, 0.0]);
        assert_eq!(b.max, [1.0, 0.6, 0.0]);
    }

    #[test]
    fn ticks_are_nice_and_inside() {
        assert_eq!(ticks(0.0, 1.0, 5, false), vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(ticks(0.001, 10.0, 5, true), vec![0.001, 0.01, 0.1, 1.0, 10.0]);
        assert_eq!(ticks(0.01, 1.0, 5, true), vec![0.01, 0.03, 0.1, 0.3, 1.0]);
        assert_eq!(ticks(1.0, 10.0, 5, true), vec![1.0, 2.0, 5.0, 10.0]);
        assert!(ticks(-0.35, 0.35, 4, false).contains(&0.0));
        assert!(ticks(f64::NAN, 1.0, 4, false).is_empty());
    }

    #[test]
    fn labels_are_short() {
        assert_eq!(label(0.0), "0");
        assert_eq!(label(0.25), "0.25");
        assert_eq!(label(1.0), "1");
        assert_eq!(label(123.456), "123");
        assert_eq!(label(2.5e-4), "2.5e-4");
        assert_eq!(label(1e5), "1e5");
        assert_eq!(label(-0.5), "-0.5");
    }

    #[test]
    fn scenes_share_the_union_of_their_latest_reports() {
        let shared = SharedScales::default();
        let (a, b) = (shared.register(), shared.register());
        let small = Aabb { min: [-0.5, -0.5, 0.0], max: [0.5, 0.5, 0.0] };
        let large = Aabb { min: [-2.0, -1.0, 0.0], max: [2.0, 1.0, 0.0] };
        let first = shared.frame_box(a, small);
        assert_eq!((first.min[0], first.max[0]), (-0.6, 0.6));
        let both = shared.frame_box(b, large);
        assert_eq!(shared.frame_box(a, small), both, "a now frames b's cloud too");
        let ca = shared.color_scale(a, "density", ColorScale { min: 0.5, max: 1.0, log: false });
        let cb = shared.color_scale(b, "density", ColorScale { min: 0.01, max: 2.0, log: false });
        assert!(cb.log && cb.min <= 0.01 && cb.max >= 2.0, "{cb:?}");
        assert_ne!(ca, cb);
        assert_eq!(shared.color_scale(a, "density", ColorScale { min: 0.5, max: 1.0, log: false }), cb);
        // Another field has its own range.
        let p = shared.color_scale(a, "pressure", ColorScale { min: 3.0, max: 4.0, log: false });
        assert!(p.min >= 2.0 && p.max <= 5.0, "{p:?}");
    }
}
