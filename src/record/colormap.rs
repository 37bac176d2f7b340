//! Field values to colours: a perceptually uniform map (viridis, van der Walt & Smith 2015, via
//! `colorous`), linear or logarithmic depending on the dynamic range of the field.

/// Above this max/min ratio (dimensionless) a strictly positive field is coloured on a log scale:
/// density in an expanding cloud spans decades, and a linear map would paint all but the core
/// one colour.
pub const LOG_SCALE_RATIO: f64 = 100.0;

/// Number of entries in the lookup table; 256 is what an 8-bit colour channel can resolve anyway.
const LUT_SIZE: usize = 256;

/// How field values map to [0, 1] before the lookup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColorScale {
    /// Smallest finite value of the field (the colour of t = 0).
    pub min: f64,
    /// Largest finite value of the field (the colour of t = 1).
    pub max: f64,
    /// True when the map is logarithmic (min > 0 and max/min > [`LOG_SCALE_RATIO`]).
    pub log: bool,
}

impl ColorScale {
    /// The scale for these values: their finite range, logarithmic where that range is wide.
    /// An empty or all-non-finite field gives the range [0, 1].
    pub fn fit(values: &[f64]) -> Self {
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in values {
            if v.is_finite() {
                min = min.min(v);
                max = max.max(v);
            }
        }
        if min > max {
            return Self { min: 0.0, max: 1.0, log: false };
        }
        let log = min > 0.0 && max / min > LOG_SCALE_RATIO;
        Self { min, max, log }
    }

    /// "linear" or "log", as logged with the points.
    pub fn kind(&self) -> &'static str {
        if self.log { "log" } else { "linear" }
    }

    /// Position of `v` on the map, clamped to [0, 1]; non-finite values map to 0.
    #[inline]
    pub fn unit(&self, v: f64) -> f64 {
        let (lo, hi, x) =
            if self.log { (self.min.ln(), self.max.ln(), v.max(self.min).ln()) } else { (self.min, self.max, v) };
        let span = hi - lo;
        if !x.is_finite() {
            return 0.0;
        }
        if span <= 0.0 {
            // A uniform field: the middle of the map, so it does not read as "minimum".
            return 0.5;
        }
        ((x - lo) / span).clamp(0.0, 1.0)
    }
}

/// A precomputed viridis table: evaluating the map's polynomial per particle would cost more than
/// serialising the point (about 50 ns against a few ns for a table lookup).
pub struct Colormap {
    lut: [[u8; 3]; LUT_SIZE],
}

impl Colormap {
    /// The viridis map.
    pub fn viridis() -> Self {
        let mut lut = [[0u8; 3]; LUT_SIZE];
        for (i, entry) in lut.iter_mut().enumerate() {
            // i / (n - 1) so that the table ends exactly on the map's last colour.
            let c = colorous::VIRIDIS.eval_continuous(i as f64 / (LUT_SIZE - 1) as f64);
            *entry = [c.r, c.g, c.b];
        }
        Self { lut }
    }

    /// The colormap's name, for legends.
    pub fn name(&self) -> &'static str {
        "viridis"
    }

    /// RGB for a position t in [0, 1].
    #[inline]
    pub fn rgb(&self, t: f64) -> [u8; 3] {
        // t is clamped by ColorScale::unit; the cast saturates for anything else.
        let i = (t * (LUT_SIZE - 1) as f64).round() as usize;
        self.lut[i.min(LUT_SIZE - 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_when_range_is_narrow() {
        let s = ColorScale::fit(&[1.0, 2.0, 50.0]);
        assert!(!s.log);
        assert_eq!((s.min, s.max), (1.0, 50.0));
        assert_eq!(s.unit(1.0), 0.0);
        assert_eq!(s.unit(50.0), 1.0);
    }

    #[test]
    fn log_when_range_spans_more_than_two_decades() {
        let s = ColorScale::fit(&[1e-3, 1.0, 10.0, f64::NAN]);
        assert!(s.log);
        assert!((s.unit(0.1) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn never_log_with_non_positive_values() {
        let s = ColorScale::fit(&[0.0, 1e-9, 1e3]);
        assert!(!s.log);
        let s = ColorScale::fit(&[-1.0, 1e6]);
        assert!(!s.log);
    }

    #[test]
    fn degenerate_fields_do_not_panic() {
        assert_eq!(ColorScale::fit(&[]).unit(3.0), 1.0);
        assert_eq!(ColorScale::fit(&[2.0, 2.0]).unit(2.0), 0.5);
        let map = Colormap::viridis();
        assert_eq!(map.rgb(0.0), map.rgb(-1.0));
        assert_eq!(map.rgb(1.0), map.rgb(7.0));
        assert_ne!(map.rgb(0.0), map.rgb(1.0));
    }
}
