//! The Wendland C2 kernel written with support radius h (physics reference §3.3).

use super::{Kernel, norm_factor};
use crate::math::Vector;

/// Wendland C2 with support radius `h`, q = r/h ≤ 1:
/// 1-D W = 5/(4h) (1 − q)³(1 + 3q); 2-D and 3-D W = σ (1 − q)⁴(1 + 4q) with
/// σ = 7/(πh²), 21/(2πh³). (The 1-D function is a different polynomial.)
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WendlandC2;

const PI: f64 = std::f64::consts::PI;
const SIGMA: [f64; 3] = [5.0 / 4.0, 7.0 / PI, 21.0 / (2.0 * PI)];

impl<const D: usize> Kernel<D> for WendlandC2 {
    fn name(&self) -> &'static str {
        "wendland-c2"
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
        if q >= 1.0 {
            return 0.0;
        }
        let f = if D == 1 { (1.0 - q).powi(3) * (1.0 + 3.0 * q) } else { (1.0 - q).powi(4) * (1.0 + 4.0 * q) };
        sigma * f
    }
    #[inline]
    fn dw_dr(&self, r: f64, h: f64) -> f64 {
        let inv_h = 1.0 / h;
        let sigma = norm_factor::<D>(SIGMA, inv_h) * inv_h;
        let q = r * inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        let df = if D == 1 { -12.0 * q * (1.0 - q).powi(2) } else { -20.0 * q * (1.0 - q).powi(3) };
        sigma * df
    }
    #[inline]
    fn grad_w_at(&self, x_ab: &Vector<D>, r: f64, h: f64) -> Vector<D> {
        let inv_h = 1.0 / h;
        let sigma = norm_factor::<D>(SIGMA, inv_h) * inv_h * inv_h;
        let q = r * inv_h;
        if q >= 1.0 {
            return Vector::zeros();
        }
        // ∂W/∂r carries a factor q = r/h, so (∂W/∂r)/r needs no division.
        let f = if D == 1 { -12.0 * (1.0 - q).powi(2) } else { -20.0 * (1.0 - q).powi(3) };
        x_ab * (sigma * f)
    }
}
