//! uGIMP: the linear hat convolved with the particle's top-hat (Bardenhagen & Kober 2004).

use super::{ShapeFn, hat};

/// Unchanged GIMP: the particle's characteristic function of half-width `lp`
/// (fixed at its initial value) convolved with the linear hat; C¹, support
/// dx + lp. Closed form in physics reference §4.2. Falls back to the hat at lp = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Gimp;

impl<const D: usize> ShapeFn<D> for Gimp {
    fn name(&self) -> &'static str {
        "gimp"
    }
    #[inline]
    fn radius(&self, dx: f64, lp: f64) -> f64 {
        dx + lp
    }
    #[inline]
    fn weight_1d(&self, xi: f64, l: f64, lp: f64) -> (f64, f64) {
        if lp <= 0.0 {
            return hat(xi, l);
        }
        let a = xi.abs();
        let s = xi.signum();
        // One division per call: the stencil calls this for every node it keeps.
        let q = 1.0 / (l * lp);
        if a >= l + lp {
            (0.0, 0.0)
        } else if a > l - lp {
            let t = l + lp - a;
            (0.25 * t * t * q, -0.5 * s * t * q)
        } else if a > lp {
            let inv_l = lp * q;
            (1.0 - a * inv_l, -s * inv_l)
        } else {
            (1.0 - 0.5 * (xi * xi + lp * lp) * q, -xi * q)
        }
    }
}
