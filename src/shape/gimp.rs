//! uGIMP: the linear hat convolved with the particle's top-hat (Bardenhagen & Kober 2004).

use super::{ShapeFn, Stencil, floor_i64, hat, stencil_by_candidates};
use crate::grid::Grid;
use crate::math::Vector;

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
    /// In cell units, with the particle at s = c + f in cell c: the nodes
    /// and the piece of the profile each node falls in follow from f alone.
    /// With L = l_p/dx < ½ there are three cases: f < L (nodes c − 1 ..= c + 1),
    /// f > 1 − L (nodes c ..= c + 2), both with the pieces (outer, inner,
    /// outer) at offsets 1 + g, g, g − 1 (g = f, or f − 1); and in between
    /// two nodes on the linear piece. So one test per axis instead of a
    /// search over candidates and a test per node (the search is kept for
    /// a particle whose support reaches the edge of the grid).
    fn stencil(&self, grid: &Grid<D>, xp: &Vector<D>, lp: &Vector<D>, out: &mut Stencil<D>) -> bool {
        let inv_dx = 1.0 / grid.dx;
        let mut stride = 1;
        for d in 0..D {
            let big_l = lp[d] * inv_dx;
            let s = (xp[d] - grid.origin[d]) * inv_dx;
            let c = floor_i64(s);
            if !(big_l > 0.0 && big_l < 0.5) || c < 1 || c.saturating_add(2) >= grid.dims[d] as i64 {
                return stencil_by_candidates(self, grid, xp, lp, out);
            }
            let f = s - c as f64;
            // A branch, not a select of both cases: points that move little
            // against the lattice they started on take the same case every
            // step, and then it costs 11 ns per 2-D stencil against 20 for
            // a select (21 for points scattered at random).
            let two_sided = f < big_l || f > 1.0 - big_l;
            let (w, dw, start, len);
            if two_sided {
                let g = if f < 0.5 { f } else { f - 1.0 };
                let q = 1.0 / big_l;
                let (a, b) = (big_l - g, big_l + g);
                w = [0.25 * a * a * q, 1.0 - 0.5 * (g * g + big_l * big_l) * q, 0.25 * b * b * q];
                dw = [-0.5 * a * q * inv_dx, -g * q * inv_dx, 0.5 * b * q * inv_dx];
                start = if f < 0.5 { c - 1 } else { c };
                len = 3;
            } else {
                w = [1.0 - f, f, 0.0];
                dw = [-inv_dx, inv_dx, 0.0];
                start = c;
                len = 2;
            }
            out.start[d] = start as u32;
            out.w[d][..3].copy_from_slice(&w);
            out.dw[d][..3].copy_from_slice(&dw);
            out.len[d] = len;
            out.stride[d] = stride as u32;
            stride *= grid.dims[d];
        }
        true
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
