//! MPM shape functions: node weights S_ip and gradients ∇S_ip.
//!
//! A shape function is given by its 1-D profile; the D-dimensional weight is the
//! tensor product S_ip = Πd S(x_p,d − x_i,d), with gradient component d equal to
//! S′(·)_d Π_{e≠d} S(·)_e. Nodes are chosen by distance (every node with
//! |x_p − x_i| < support on each axis), never by "parent cell plus a ring", so the
//! stencil is right in the first and last cell of the grid.

mod gimp;
mod linear;

pub use gimp::Gimp;
pub use linear::Linear;

use crate::grid::Grid;
use crate::math::Vector;

/// Most nodes per axis a shape function may touch (support below 1.5 cells).
pub const MAX_PER_AXIS: usize = 3;
/// Most nodes a stencil may hold in 3-D.
pub const MAX_STENCIL: usize = 27;

/// A 1-D node function profile, extended to `D` dimensions by tensor product.
///
/// Implement it for your own type to plug another shape function into
/// [`crate::sim::Simulation`]; the transfer loops are monomorphised over it.
pub trait ShapeFn<const D: usize>: Copy + Send + Sync + 'static {
    /// Name used in logs and result files.
    fn name(&self) -> &'static str;
    /// Half-width of the 1-D support of a node function seen by a particle of
    /// half-size `lp` (must stay below 1.5·dx).
    fn radius(&self, dx: f64, lp: f64) -> f64;
    /// Weight and its derivative with respect to the particle position, for the
    /// offset `xi = x_p − x_i` of a particle of half-size `lp` from a node.
    fn weight_1d(&self, xi: f64, dx: f64, lp: f64) -> (f64, f64);

    /// The nodes a particle at `xp` with half-sizes `lp` touches, with weights and
    /// gradients. Returns `false` if part of the support falls outside the grid
    /// (the nodes inside are still listed).
    fn stencil(&self, grid: &Grid<D>, xp: &Vector<D>, lp: &Vector<D>, out: &mut Stencil<D>) -> bool {
        let mut axis_node = [[0usize; MAX_PER_AXIS]; D];
        let mut axis_w = [[0.0; MAX_PER_AXIS]; D];
        let mut axis_dw = [[0.0; MAX_PER_AXIS]; D];
        let mut axis_len = [0usize; D];
        let mut complete = true;
        for d in 0..D {
            let r = self.radius(grid.dx, lp[d]);
            let s = (xp[d] - grid.origin[d]) / grid.dx;
            let lo = (s - r / grid.dx).floor() as i64;
            let hi = (s + r / grid.dx).ceil() as i64;
            for i in lo..=hi {
                let xi = xp[d] - (grid.origin[d] + i as f64 * grid.dx);
                if xi.abs() >= r {
                    continue;
                }
                if i < 0 || i >= grid.dims[d] as i64 {
                    complete = false;
                    continue;
                }
                let (w, dw) = self.weight_1d(xi, grid.dx, lp[d]);
                let k = axis_len[d];
                debug_assert!(k < MAX_PER_AXIS, "shape function support exceeds 1.5 cells");
                axis_node[d][k] = i as usize;
                axis_w[d][k] = w;
                axis_dw[d][k] = dw;
                axis_len[d] = k + 1;
            }
        }
        out.len = 0;
        let total: usize = axis_len.iter().product();
        for c in 0..total {
            let mut rem = c;
            let mut pick = [0usize; D];
            for d in 0..D {
                pick[d] = rem % axis_len[d];
                rem /= axis_len[d];
            }
            let mut multi = [0usize; D];
            let mut w = 1.0;
            for d in 0..D {
                multi[d] = axis_node[d][pick[d]];
                w *= axis_w[d][pick[d]];
            }
            let mut g = Vector::<D>::zeros();
            for d in 0..D {
                let mut gd = axis_dw[d][pick[d]];
                for e in 0..D {
                    if e != d {
                        gd *= axis_w[e][pick[e]];
                    }
                }
                g[d] = gd;
            }
            let k = out.len;
            out.node[k] = grid.index(multi);
            out.w[k] = w;
            out.grad[k] = g;
            out.len = k + 1;
        }
        complete
    }
}

/// The nodes one particle touches, with weights and weight gradients.
#[derive(Clone, Copy, Debug)]
pub struct Stencil<const D: usize> {
    /// Number of valid entries.
    pub len: usize,
    /// Node indices.
    pub node: [usize; MAX_STENCIL],
    /// Weights S_ip.
    pub w: [f64; MAX_STENCIL],
    /// Gradients ∇S_ip with respect to the particle position.
    pub grad: [Vector<D>; MAX_STENCIL],
}

impl<const D: usize> Default for Stencil<D> {
    fn default() -> Self {
        Self { len: 0, node: [0; MAX_STENCIL], w: [0.0; MAX_STENCIL], grad: [Vector::zeros(); MAX_STENCIL] }
    }
}

impl<const D: usize> Stencil<D> {
    /// Iterate over `(node, weight, gradient)`.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64, &Vector<D>)> + '_ {
        (0..self.len).map(move |k| (self.node[k], self.w[k], &self.grad[k]))
    }
}

/// The linear hat N(ξ) = 1 − |ξ|/dx, shared by [`Linear`] and the GIMP limit lp → 0.
#[inline]
pub(crate) fn hat(xi: f64, dx: f64) -> (f64, f64) {
    let a = xi.abs();
    if a >= dx { (0.0, 0.0) } else { (1.0 - a / dx, -xi.signum() / dx) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn grid<const D: usize>() -> Grid<D> {
        Grid::covering(Vector::repeat(0.0), Vector::repeat(1.0), 0.1).unwrap()
    }

    /// Partition of unity, linear reproduction Σ S x_i = x_p, Σ ∇S = 0 and
    /// Σ x_i ⊗ ∇S = I at points spread over the grid, first and last cells included.
    fn invariants<const D: usize, S: ShapeFn<D>>(shape: S) {
        let g = grid::<D>();
        let lp = Vector::<D>::repeat(0.025);
        let mut st = Stencil::default();
        let mut seed = 12345u64;
        for k in 0..400 {
            let mut xp = Vector::<D>::zeros();
            for d in 0..D {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                // The first points sit in the first and last cells.
                xp[d] = match k % 4 {
                    0 => 0.025 + 0.075 * u,
                    1 => 0.9 + 0.075 * u,
                    _ => 0.025 + 0.95 * u,
                };
            }
            assert!(shape.stencil(&g, &xp, &lp, &mut st));
            let mut sum_w = 0.0;
            let mut sum_x = Vector::<D>::zeros();
            let mut sum_g = Vector::<D>::zeros();
            let mut sum_xg = crate::math::Matrix::<D>::zeros();
            for (n, w, gr) in st.iter() {
                let xi = g.node_position(n);
                sum_w += w;
                sum_x += xi * w;
                sum_g += gr;
                sum_xg += xi * gr.transpose();
            }
            assert_relative_eq!(sum_w, 1.0, epsilon = 1e-13);
            assert_relative_eq!(sum_x, xp, epsilon = 1e-13);
            assert_relative_eq!(sum_g, Vector::zeros(), epsilon = 1e-11);
            assert_relative_eq!(sum_xg, crate::math::Matrix::identity(), epsilon = 1e-12);
        }
    }

    #[test]
    fn linear_hat_invariants_1d_2d_3d() {
        invariants::<1, _>(Linear);
        invariants::<2, _>(Linear);
        invariants::<3, _>(Linear);
    }

    #[test]
    fn gimp_invariants_1d_2d_3d() {
        invariants::<1, _>(Gimp);
        invariants::<2, _>(Gimp);
        invariants::<3, _>(Gimp);
    }

    #[test]
    fn gimp_derivative_matches_finite_difference() {
        let (dx, lp) = (0.1, 0.025);
        for k in 0..250 {
            let xi = -0.13 + k as f64 * 0.00104;
            let (_, dw) = <Gimp as ShapeFn<1>>::weight_1d(&Gimp, xi, dx, lp);
            let e = 1e-7;
            let fd = (<Gimp as ShapeFn<1>>::weight_1d(&Gimp, xi + e, dx, lp).0
                - <Gimp as ShapeFn<1>>::weight_1d(&Gimp, xi - e, dx, lp).0)
                / (2.0 * e);
            assert_relative_eq!(dw, fd, epsilon = 1e-5);
        }
    }

    #[test]
    fn support_outside_grid_is_reported() {
        let g = grid::<2>();
        let mut st = Stencil::default();
        let lp = Vector::<2>::repeat(0.025);
        assert!(!<Gimp as ShapeFn<2>>::stencil(&Gimp, &g, &Vector::<2>::new(0.01, 0.5), &lp, &mut st));
        assert!(<Gimp as ShapeFn<2>>::stencil(&Gimp, &g, &Vector::<2>::new(0.025, 0.5), &lp, &mut st));
    }
}
