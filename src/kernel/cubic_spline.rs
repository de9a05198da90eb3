//! The cubic B-spline (M4) written with support radius h (physics reference §3.2).

use super::{Kernel, norm_factor};
use crate::math::Vector;

/// Cubic B-spline with support radius `h`:
/// W = σ_D {6(q³ − q²) + 1 for q ≤ ½; 2(1 − q)³ for ½ < q ≤ 1; 0 beyond}, q = r/h,
/// σ = 4/(3h), 40/(7πh²), 8/(πh³). Equal to Monaghan's M4 with h_M4 = h/2.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CubicSpline;

const PI: f64 = std::f64::consts::PI;
const SIGMA: [f64; 3] = [4.0 / 3.0, 40.0 / (7.0 * PI), 8.0 / PI];

impl<const D: usize> Kernel<D> for CubicSpline {
    fn name(&self) -> &'static str {
        "cubic-spline"
    }
    #[inline]
    fn support(&self) -> f64 {
        1.0
    }
    #[inline]
    fn w(&self, r: f64, h: f64) -> f64 {
        let inv_h = 1.0 / h;
        let sigma = norm_factor::<D>(SIGMA, inv_h);
        let q = r * inv_h;
        let f = if q <= 0.5 {
            6.0 * (q * q * q - q * q) + 1.0
        } else if q < 1.0 {
            2.0 * (1.0 - q).powi(3)
        } else {
            0.0
        };
        sigma * f
    }
    #[inline]
    fn dw_dr(&self, r: f64, h: f64) -> f64 {
        let inv_h = 1.0 / h;
        let sigma = norm_factor::<D>(SIGMA, inv_h) * inv_h;
        let q = r * inv_h;
        let df = if q <= 0.5 {
            18.0 * q * q - 12.0 * q
        } else if q < 1.0 {
            -6.0 * (1.0 - q).powi(2)
        } else {
            0.0
        };
        sigma * df
    }
    #[inline]
    fn grad_w_at(&self, x_ab: &Vector<D>, r: f64, h: f64) -> Vector<D> {
        let inv_h = 1.0 / h;
        let sigma = norm_factor::<D>(SIGMA, inv_h) * inv_h;
        let q = r * inv_h;
        // (∂W/∂r)/r; the inner piece is q(18q − 12)/h, so it needs no
        // division by r (and is finite at r = 0, where x_ab = 0).
        let f = if q <= 0.5 {
            (18.0 * q - 12.0) * inv_h
        } else if q < 1.0 {
            -6.0 * (1.0 - q).powi(2) / r
        } else {
            0.0
        };
        x_ab * (sigma * f)
    }
}
