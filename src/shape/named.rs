//! The shape functions mpmsph ships, chosen by name at run time.

use super::{CubicBSpline, Gimp, Linear, QuadraticBSpline, ShapeFn, Stencil};
use crate::grid::Grid;
use crate::math::Vector;
use serde::{Deserialize, Serialize};

/// A shipped shape function by name (a scene's `numerics.shape_function`),
/// itself a [`ShapeFn`]: each call goes to the named one, so a program that
/// picks the shape at run time compiles its solver once, not once per
/// shape. The choice is one well-predicted branch per stencil.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeFnName {
    /// Linear hats ([`Linear`]).
    Linear,
    /// uGIMP ([`Gimp`]).
    #[default]
    Gimp,
    /// The quadratic B-spline ([`QuadraticBSpline`]).
    QuadraticBspline,
    /// The cubic B-spline ([`CubicBSpline`]).
    CubicBspline,
}

impl ShapeFnName {
    /// Name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            ShapeFnName::Linear => "linear",
            ShapeFnName::Gimp => "gimp",
            ShapeFnName::QuadraticBspline => "quadratic_bspline",
            ShapeFnName::CubicBspline => "cubic_bspline",
        }
    }

    /// Every shipped shape function.
    pub const ALL: [ShapeFnName; 4] =
        [ShapeFnName::Linear, ShapeFnName::Gimp, ShapeFnName::QuadraticBspline, ShapeFnName::CubicBspline];
}

/// Call `$e` with `$s` bound to the named shape function's type.
macro_rules! dispatch {
    ($self:expr, $s:ident => $e:expr) => {
        match $self {
            ShapeFnName::Linear => {
                let $s = Linear;
                $e
            }
            ShapeFnName::Gimp => {
                let $s = Gimp;
                $e
            }
            ShapeFnName::QuadraticBspline => {
                let $s = QuadraticBSpline;
                $e
            }
            ShapeFnName::CubicBspline => {
                let $s = CubicBSpline;
                $e
            }
        }
    };
}

impl<const D: usize> ShapeFn<D> for ShapeFnName {
    fn name(&self) -> &'static str {
        dispatch!(self, s => ShapeFn::<D>::name(&s))
    }
    #[inline]
    fn radius(&self, dx: f64, lp: f64) -> f64 {
        dispatch!(self, s => ShapeFn::<D>::radius(&s, dx, lp))
    }
    #[inline]
    fn weight_1d(&self, xi: f64, dx: f64, lp: f64) -> (f64, f64) {
        dispatch!(self, s => ShapeFn::<D>::weight_1d(&s, xi, dx, lp))
    }
    fn inertia(&self) -> Option<f64> {
        dispatch!(self, s => ShapeFn::<D>::inertia(&s))
    }
    #[inline]
    fn stencil(&self, grid: &Grid<D>, xp: &Vector<D>, lp: &Vector<D>, out: &mut Stencil<D>) -> bool {
        dispatch!(self, s => s.stencil(grid, xp, lp, out))
    }
}
