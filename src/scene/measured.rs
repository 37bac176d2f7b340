//! Measured data a scene can be shown against: the fireball radii of the 1945 Trinity test as
//! G. I. Taylor tabulated them from J. E. Mack's photographs (Proc. R. Soc. Lond. A 201, 175,
//! 1950), embedded from `data/trinity_taylor1950.csv` (a copy of `../shared/data/`, so that the
//! binary carries it). A blast names the set in `[blast] measured = "taylor-1950"`; the recording
//! then draws the points as `stats/shock_radius_measured` next to the simulated shock radius.

use serde::{Deserialize, Serialize};

/// Taylor's table: `t_ms,R_m` rows after `#` comment lines.
const TAYLOR_1950_CSV: &str = include_str!("../../data/trinity_taylor1950.csv");

/// A set of measured shock radii.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeasuredRadii {
    /// Trinity (1945), 25 radii from 0.1 ms to 62 ms, in SI units.
    #[serde(rename = "taylor-1950")]
    Taylor1950,
}

impl MeasuredRadii {
    /// The points (time in s, radius in m), in time order.
    pub fn points(self) -> Result<Vec<(f64, f64)>, String> {
        match self {
            MeasuredRadii::Taylor1950 => parse_ms_m(TAYLOR_1950_CSV),
        }
    }

    /// The length and time units the points are in (the scene must use them).
    pub fn units(self) -> (&'static str, &'static str) {
        ("m", "s")
    }
}

/// Parses `t_ms,R_m` CSV (header line, `#` comments) into (seconds, metres).
fn parse_ms_m(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut rows = text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#'));
    match rows.next() {
        Some("t_ms,R_m") => {}
        other => return Err(format!("measured radii: expected the header t_ms,R_m, got {other:?}")),
    }
    let mut out = Vec::new();
    for (k, line) in rows.enumerate() {
        let bad = || format!("measured radii: row {} is not two numbers: {line:?}", k + 1);
        let (t, r) = line.split_once(',').ok_or_else(bad)?;
        let t: f64 = t.trim().parse().map_err(|_| bad())?;
        let r: f64 = r.trim().parse().map_err(|_| bad())?;
        if !(t.is_finite() && r.is_finite() && t > 0.0 && r > 0.0) {
            return Err(bad());
        }
        out.push((t * 1e-3, r));
    }
    if out.windows(2).any(|w| w[1].0 <= w[0].0) {
        return Err("measured radii: times are not increasing".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taylor_table_is_embedded_whole() -> Result<(), String> {
        let p = MeasuredRadii::Taylor1950.points()?;
        assert_eq!(p.len(), 25);
        assert_eq!(p[0], (0.10e-3, 11.1));
        assert_eq!(p[24], (62.0e-3, 185.0));
        // the law Taylor fitted, R ~ t^(2/5): the least-squares slope of ln R on ln t is 0.406
        let n = p.len() as f64;
        let (x, y): (Vec<f64>, Vec<f64>) = p.iter().map(|(t, r)| (t.ln(), r.ln())).unzip();
        let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
        assert!((sxy / sxx - 0.4).abs() < 0.01, "slope {}", sxy / sxx);
        // R^5 / t^2 (E / rho up to xi0^5) within a factor 1.5 from 0.38 ms on (5.5e13 to 7.8e13);
        // the first two photographs (0.10 and 0.24 ms) lie below it, the first by a factor 4
        let k: Vec<f64> = p[2..].iter().map(|(t, r)| r.powi(5) / (t * t)).collect();
        let (lo, hi) = k.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(hi / lo < 1.5, "{lo:e} .. {hi:e}");
        Ok(())
    }

    #[test]
    fn malformed_tables_are_refused() {
        assert!(parse_ms_m("t,R\n1,2").is_err());
        assert!(parse_ms_m("t_ms,R_m\n1;2").is_err());
        assert!(parse_ms_m("t_ms,R_m\n2,1\n1,2").is_err());
        assert!(parse_ms_m("t_ms,R_m\n-1,2").is_err());
    }
}
