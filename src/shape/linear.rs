//! The linear hat function (paper eq. 3.1).

use super::{ShapeFn, hat};

// ANCHOR: shape
/// Linear hat N_i(x) = 1 − |x − x_i|/dx on |x − x_i| < dx (particle size ignored).
/// Its gradient jumps when a point crosses a node line (cell-crossing noise).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Linear;

impl<const D: usize> ShapeFn<D> for Linear {
    fn name(&self) -> &'static str {
        "linear"
    }
    #[inline]
    fn radius(&self, dx: f64, _lp: f64) -> f64 {
        dx
    }
    #[inline]
    fn weight_1d(&self, xi: f64, dx: f64, _lp: f64) -> (f64, f64) {
        hat(xi, dx)
    }
}
// ANCHOR_END: shape
