//! Smoothing kernels W(r, h) with compact support 2h (Phantom's convention), normalised in 1, 2
//! and 3 dimensions, with grad W and dW/dh.
//!
//! A kernel is a zero-sized type implementing [`Kernel`]; the solver is generic over it, so each
//! kernel is compiled into its own pair loops. W = sigma_d / h^d f(q), q = r / h.
//! - M4 cubic spline: Monaghan & Lattanzio (1985), A&A 149, 135; Price (2012), JCP 231, 759, eq. 6.
//! - Wendland C2 / C4: Wendland (1995), Adv. Comput. Math. 4, 389; Dehnen & Aly (2012),
//!   MNRAS 425, 1068, table 1 (1D uses the 1D members of the family, which differ in form).

use std::f64::consts::PI;

/// A normalised smoothing kernel of support radius `SUPPORT * h`.
pub trait Kernel: Copy + Send + Sync + Default + 'static {
    /// Name used in scene files and output (`m4`, `wendland-c2`, `wendland-c4`).
    const NAME: &'static str;
    /// Support radius in units of h (2 for every kernel here).
    const SUPPORT: f64 = 2.0;
    /// Dimensionless shape f(q), zero for q >= SUPPORT.
    fn f(q: f64, dim: usize) -> f64;
    /// df/dq.
    fn df(q: f64, dim: usize) -> f64;
    /// Normalisation sigma_d such that the integral of sigma_d f(|x|) over R^d is 1.
    fn sigma(dim: usize) -> f64;

    /// W(r, h) in units of 1 / length^d.
    #[inline]
    fn w(r: f64, h: f64, dim: usize) -> f64 {
        Self::w_with(r, h, &Scale::new::<Self>(h, dim), dim)
    }
    /// dW/dr (so grad W = dW/dr r_vec / r), units 1 / length^(d+1).
    #[inline]
    fn dw_dr(r: f64, h: f64, dim: usize) -> f64 {
        Self::dw_dr_with(r, h, &Scale::new::<Self>(h, dim), dim)
    }
    /// dW/dh at fixed r: -sigma / h^(d+1) (d f(q) + q f'(q)).
    #[inline]
    fn dw_dh(r: f64, h: f64, dim: usize) -> f64 {
        Self::dw_dh_with(r, h, &Scale::new::<Self>(h, dim), dim)
    }
    /// W(r, h) with the normalisation of h computed once ([`Scale`]); the same bits as [`Kernel::w`].
    #[inline]
    fn w_with(r: f64, h: f64, s: &Scale, dim: usize) -> f64 {
        s.w * Self::f(r / h, dim)
    }
    /// dW/dr with the normalisation of h computed once; the same bits as [`Kernel::dw_dr`].
    #[inline]
    fn dw_dr_with(r: f64, h: f64, s: &Scale, dim: usize) -> f64 {
        Self::dw_dr_norm(r, h, s.dw, dim)
    }
    /// dW/dr with the gradient's normalisation `dw` = [`Scale::dw`] at h given alone (what a
    /// force view keeps: it needs no other); the same bits as [`Kernel::dw_dr`].
    #[inline]
    fn dw_dr_norm(r: f64, h: f64, dw: f64, dim: usize) -> f64 {
        dw * Self::df(r / h, dim)
    }
    /// dW/dh with the normalisation of h computed once; the same bits as [`Kernel::dw_dh`].
    #[inline]
    fn dw_dh_with(r: f64, h: f64, s: &Scale, dim: usize) -> f64 {
        let q = r / h;
        -s.dw * (dim as f64 * Self::f(q, dim) + q * Self::df(q, dim))
    }
}

/// The normalisations of a kernel at one smoothing length, sigma_d / h^d and sigma_d / h^(d+1),
/// computed once per particle instead of once per pair (the `h.powi` they need is a call to the
/// compiler's runtime; the products are the same bits either way).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scale {
    /// sigma_d / h^d (1 / length^d).
    pub w: f64,
    /// sigma_d / h^(d+1) (1 / length^(d+1)).
    pub dw: f64,
}

impl Scale {
    /// The normalisations of kernel `K` at `h` in `dim` dimensions.
    #[inline]
    pub fn new<K: Kernel>(h: f64, dim: usize) -> Scale {
        let sigma = K::sigma(dim);
        Scale { w: sigma / h.powi(dim as i32), dw: sigma / h.powi(dim as i32 + 1) }
    }
}

/// The M4 cubic spline (the original method's kernel). Default hfact 1.2.
#[derive(Clone, Copy, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const NAME: &'static str = "m4";
    #[inline]
    fn f(q: f64, _dim: usize) -> f64 {
        if q < 1.0 {
            1.0 - 1.5 * q * q + 0.75 * q * q * q
        } else if q < 2.0 {
            let t = 2.0 - q;
            0.25 * t * t * t
        } else {
            0.0
        }
    }
    #[inline]
    fn df(q: f64, _dim: usize) -> f64 {
        if q < 1.0 {
            -3.0 * q + 2.25 * q * q
        } else if q < 2.0 {
            let t = 2.0 - q;
            -0.75 * t * t
        } else {
            0.0
        }
    }
    #[inline]
    fn sigma(dim: usize) -> f64 {
        match dim {
            1 => 2.0 / 3.0,
            2 => 10.0 / (7.0 * PI),
            _ => 1.0 / PI,
        }
    }
}

/// Wendland C2 (no pairing instability). Default hfact 1.3.
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const NAME: &'static str = "wendland-c2";
    #[inline]
    fn f(q: f64, dim: usize) -> f64 {
        let s = 0.5 * q;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        if dim == 1 {
            t * t * t * (1.0 + 3.0 * s)
        } else {
            let t2 = t * t;
            t2 * t2 * (1.0 + 4.0 * s)
        }
    }
    #[inline]
    fn df(q: f64, dim: usize) -> f64 {
        let s = 0.5 * q;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        // d/dq = 1/2 d/ds
        if dim == 1 { 0.5 * (-12.0 * s * t * t) } else { 0.5 * (-20.0 * s * t * t * t) }
    }
    #[inline]
    fn sigma(dim: usize) -> f64 {
        match dim {
            1 => 5.0 / 8.0,
            2 => 7.0 / (4.0 * PI),
            _ => 21.0 / (16.0 * PI),
        }
    }
}

/// Wendland C4. Default hfact 1.5.
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC4;

impl Kernel for WendlandC4 {
    const NAME: &'static str = "wendland-c4";
    #[inline]
    fn f(q: f64, dim: usize) -> f64 {
        let s = 0.5 * q;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        if dim == 1 {
            let t5 = t * t * t * t * t;
            t5 * (1.0 + 5.0 * s + 8.0 * s * s)
        } else {
            let t3 = t * t * t;
            t3 * t3 * (1.0 + 6.0 * s + 35.0 / 3.0 * s * s)
        }
    }
    #[inline]
    fn df(q: f64, dim: usize) -> f64 {
        let s = 0.5 * q;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        if dim == 1 {
            // d/ds [t^5 (1 + 5s + 8s^2)] = -14 s t^4 (1 + 4 s)
            let t4 = t * t * t * t;
            0.5 * (-14.0 * s * t4 * (1.0 + 4.0 * s))
        } else {
            // d/ds [t^6 (1 + 6s + 35/3 s^2)] = -56/3 s t^5 (1 + 5 s)
            let t5 = t * t * t * t * t;
            0.5 * (-56.0 / 3.0 * s * t5 * (1.0 + 5.0 * s))
        }
    }
    #[inline]
    fn sigma(dim: usize) -> f64 {
        match dim {
            1 => 3.0 / 4.0,
            2 => 9.0 / (4.0 * PI),
            _ => 495.0 / (256.0 * PI),
        }
    }
}

/// Which kernel a scene uses (the run-time choice that selects a monomorphised solver).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelKind {
    /// M4 cubic spline.
    #[default]
    M4,
    /// Wendland C2.
    WendlandC2,
    /// Wendland C4.
    WendlandC4,
}

impl KernelKind {
    /// The hfact recommended for the kernel (Dehnen & Aly 2012).
    pub fn default_hfact(self) -> f64 {
        match self {
            KernelKind::M4 => 1.2,
            KernelKind::WendlandC2 => 1.3,
            KernelKind::WendlandC4 => 1.5,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::unit_sphere_surface;

    /// Integral of W over R^d by the radial integral, Simpson's rule.
    fn integral<K: Kernel>(dim: usize) -> f64 {
        let h = 0.7;
        let n = 20_000;
        let rmax = K::SUPPORT * h;
        let dr = rmax / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let r = i as f64 * dr;
            let wgt = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let shell = if dim == 1 { 2.0 } else { unit_sphere_surface(dim) * r.powi(dim as i32 - 1) };
            s += wgt * K::w(r, h, dim) * shell;
        }
        s * dr / 3.0
    }

    fn check_all<K: Kernel>() {
        for dim in 1..=3 {
            let i = integral::<K>(dim);
            assert!((i - 1.0).abs() < 1e-6, "{} dim {dim}: integral {i}", K::NAME);
            // dW/dr and dW/dh against central differences
            let h = 0.9;
            for k in 1..40 {
                let r = k as f64 * 0.045;
                let e = 1e-6;
                let fd_r = (K::w(r + e, h, dim) - K::w(r - e, h, dim)) / (2.0 * e);
                let fd_h = (K::w(r, h + e, dim) - K::w(r, h - e, dim)) / (2.0 * e);
                assert!((fd_r - K::dw_dr(r, h, dim)).abs() < 1e-6, "{} dW/dr dim {dim} r {r}", K::NAME);
                assert!((fd_h - K::dw_dh(r, h, dim)).abs() < 1e-6, "{} dW/dh dim {dim} r {r}", K::NAME);
            }
            assert_eq!(K::w(K::SUPPORT * h, h, dim), 0.0);
        }
    }

    #[test]
    fn cubic_spline_normalised_and_derivatives() {
        check_all::<CubicSpline>();
    }
    #[test]
    fn wendland_c2_normalised_and_derivatives() {
        check_all::<WendlandC2>();
    }
    #[test]
    fn wendland_c4_normalised_and_derivatives() {
        check_all::<WendlandC4>();
    }
}
