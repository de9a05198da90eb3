//! Quadratic and cubic B-splines: the node functions MPM codes with affine
//! transfers use (Steffen et al. 2008; Jiang et al. 2015).
//!
//! The uniform B-spline of degree k is the hat's top-hat convolution
//! repeated: C^{k−1}, support (k + 1)/2 cells, so its gradient is continuous
//! when a point crosses a node line (quadratic) or smooth as well (cubic).
//! Their inertia matrix Σᵢ Sᵢₚ (xᵢ − xₚ)(xᵢ − xₚ)ᵀ is the same at every point
//! away from the grid's edge, dx²/4·I and dx²/3·I, which is what makes an
//! affine transfer's nodal velocities a plain weighted sum.

use super::{ShapeFn, Stencil, floor_i64, stencil_by_candidates};
use crate::grid::Grid;
use crate::math::Vector;

/// The quadratic B-spline: support 1.5 cells, three nodes per axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QuadraticBSpline;

/// The cubic B-spline: support 2 cells, four nodes per axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CubicBSpline;

/// The quadratic profile at ξ = x_p − x_i in cells: weight and dN/dξ.
#[inline]
fn quadratic(u: f64) -> (f64, f64) {
    let a = u.abs();
    if a < 0.5 {
        (0.75 - a * a, -2.0 * u)
    } else if a < 1.5 {
        let t = 1.5 - a;
        (0.5 * t * t, -u.signum() * t)
    } else {
        (0.0, 0.0)
    }
}

/// The cubic profile at ξ in cells: weight and dN/dξ.
#[inline]
fn cubic(u: f64) -> (f64, f64) {
    let a = u.abs();
    if a < 1.0 {
        (2.0 / 3.0 - a * a + 0.5 * a * a * a, u * (1.5 * a - 2.0))
    } else if a < 2.0 {
        let t = 2.0 - a;
        (t * t * t / 6.0, -u.signum() * 0.5 * t * t)
    } else {
        (0.0, 0.0)
    }
}

/// The stencil of a B-spline of `len` nodes per axis from the first node
/// `first(s)` (s the position in cells) and the per-axis factors `axis(f)`
/// of the offset f = s − first, in closed form; the search over candidates
/// where the support reaches the edge of the grid.
#[inline]
fn closed_form<const D: usize, S: ShapeFn<D>, const N: usize>(
    shape: &S,
    grid: &Grid<D>,
    xp: &Vector<D>,
    lp: &Vector<D>,
    out: &mut Stencil<D>,
    first: impl Fn(f64) -> i64,
    axis: impl Fn(f64) -> ([f64; N], [f64; N]),
) -> bool {
    let inv_dx = 1.0 / grid.dx;
    let mut stride = 1;
    for d in 0..D {
        let s = (xp[d] - grid.origin[d]) * inv_dx;
        let c = first(s);
        if c < 0 || c.saturating_add(N as i64) > grid.dims[d] as i64 {
            return stencil_by_candidates(shape, grid, xp, lp, out);
        }
        let (w, dw) = axis(s - c as f64);
        out.start[d] = c as u32;
        out.len[d] = N as u8;
        out.stride[d] = stride as u32;
        out.w[d][..N].copy_from_slice(&w);
        for (o, g) in out.dw[d][..N].iter_mut().zip(dw) {
            *o = g * inv_dx;
        }
        stride *= grid.dims[d];
    }
    true
}

impl<const D: usize> ShapeFn<D> for QuadraticBSpline {
    fn name(&self) -> &'static str {
        "quadratic_bspline"
    }
    #[inline]
    fn radius(&self, dx: f64, _lp: f64) -> f64 {
        1.5 * dx
    }
    fn inertia(&self) -> Option<f64> {
        Some(0.25)
    }
    #[inline]
    fn weight_1d(&self, xi: f64, dx: f64, _lp: f64) -> (f64, f64) {
        let (w, dw) = quadratic(xi / dx);
        (w, dw / dx)
    }
    /// Nodes c, c + 1, c + 2 with c = ⌊s − ½⌋, at offsets f, f − 1, f − 2
    /// (f = s − c in [½, 3/2)); at f = ½ the last weight is zero.
    fn stencil(&self, grid: &Grid<D>, xp: &Vector<D>, lp: &Vector<D>, out: &mut Stencil<D>) -> bool {
        closed_form::<D, _, 3>(
            self,
            grid,
            xp,
            lp,
            out,
            |s| floor_i64(s - 0.5),
            |f| {
                let (a, b, c) = (1.5 - f, f - 1.0, f - 0.5);
                ([0.5 * a * a, 0.75 - b * b, 0.5 * c * c], [-a, -2.0 * b, c])
            },
        )
    }
}

impl<const D: usize> ShapeFn<D> for CubicBSpline {
    fn name(&self) -> &'static str {
        "cubic_bspline"
    }
    #[inline]
    fn radius(&self, dx: f64, _lp: f64) -> f64 {
        2.0 * dx
    }
    fn inertia(&self) -> Option<f64> {
        Some(1.0 / 3.0)
    }
    #[inline]
    fn weight_1d(&self, xi: f64, dx: f64, _lp: f64) -> (f64, f64) {
        let (w, dw) = cubic(xi / dx);
        (w, dw / dx)
    }
    /// Nodes c − 1 ..= c + 2 with c = ⌊s⌋, at offsets 1 + t, t, t − 1, t − 2
    /// (t = s − c in [0, 1)); at t = 0 the last weight is zero.
    fn stencil(&self, grid: &Grid<D>, xp: &Vector<D>, lp: &Vector<D>, out: &mut Stencil<D>) -> bool {
        closed_form::<D, _, 4>(
            self,
            grid,
            xp,
            lp,
            out,
            |s| floor_i64(s).saturating_sub(1),
            |f| {
                let t = f - 1.0;
                let u = 1.0 - t;
                (
                    [
                        u * u * u / 6.0,
                        2.0 / 3.0 - t * t + 0.5 * t * t * t,
                        2.0 / 3.0 - u * u + 0.5 * u * u * u,
                        t * t * t / 6.0,
                    ],
                    [-0.5 * u * u, t * (1.5 * t - 2.0), u * (2.0 - 1.5 * u), 0.5 * t * t],
                )
            },
        )
    }
}
