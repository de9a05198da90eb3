//! MPM shape functions: node weights S_ip and gradients ∇S_ip.
//!
//! A shape function is given by its 1-D profile; the D-dimensional weight is the
//! tensor product S_ip = Πd S(x_p,d − x_i,d), with gradient component d equal to
//! S′(·)_d Π_{e≠d} S(·)_e. By default nodes are chosen by distance (every node with
//! |x_p − x_i| < support on each axis), never by "parent cell plus a ring", so the
//! stencil is right in the first and last cell of the grid. GIMP fills its
//! stencil in closed form from the point's place in its cell instead, and
//! falls back to the search where its support nears the edge of the grid.

mod bspline;
mod gimp;
mod linear;
mod named;

pub use bspline::{CubicBSpline, QuadraticBSpline};
pub use gimp::Gimp;
pub use linear::Linear;
pub use named::ShapeFnName;

use crate::grid::Grid;
use crate::math::Vector;

/// Most nodes per axis a shape function may touch (support up to 2 cells).
pub const MAX_PER_AXIS: usize = 4;

/// A 1-D node function profile, extended to `D` dimensions by tensor product.
///
/// Implement it for your own type to plug another shape function into
/// [`crate::sim::Simulation`]; the transfer loops are monomorphised over it.
pub trait ShapeFn<const D: usize>: Copy + Send + Sync + 'static {
    /// Name used in logs and result files.
    fn name(&self) -> &'static str;
    /// Half-width of the 1-D support of a node function seen by a particle of
    /// half-size `lp` (at most 2·dx).
    fn radius(&self, dx: f64, lp: f64) -> f64;
    /// Weight and its derivative with respect to the particle position, for the
    /// offset `xi = x_p − x_i` of a particle of half-size `lp` from a node.
    fn weight_1d(&self, xi: f64, dx: f64, lp: f64) -> (f64, f64);

    /// The inertia Σᵢ Sᵢₚ (xᵢ − xₚ)(xᵢ − xₚ)ᵀ over dx²·I, if it is the same
    /// at every point whose support lies on the grid (the B-splines: ¼ and
    /// ⅓); `None` if it varies (the default). The affine transfer
    /// ([`crate::mpm::affine`]) needs it constant.
    fn inertia(&self) -> Option<f64> {
        None
    }

    /// The nodes a particle at `xp` with half-sizes `lp` touches, with weights and
    /// gradients. Returns `false` if part of the support falls outside the grid
    /// (the nodes inside are still listed).
    fn stencil(&self, grid: &Grid<D>, xp: &Vector<D>, lp: &Vector<D>, out: &mut Stencil<D>) -> bool {
        stencil_by_candidates(self, grid, xp, lp, out)
    }
}

/// Nodes beyond the grid's edge that [`stencil_by_candidates`] tries,
/// more than any support reaches.
const SLACK: i64 = 2 * MAX_PER_AXIS as i64;

/// [`ShapeFn::stencil`] from the 1-D profile: every node within
/// [`ShapeFn::radius`] of the particle, with [`ShapeFn::weight_1d`]. The
/// default of the trait, for a shape function that overrides `stencil` but
/// still needs it (say, near the edge of the grid).
pub fn stencil_by_candidates<const D: usize, S: ShapeFn<D>>(
    shape: &S,
    grid: &Grid<D>,
    xp: &Vector<D>,
    lp: &Vector<D>,
    out: &mut Stencil<D>,
) -> bool {
    let mut complete = true;
    let mut stride = 1;
    for d in 0..D {
        let r = shape.radius(grid.dx, lp[d]);
        let (lo, hi) = node_range(grid, d, xp[d], r);
        // Only the few nodes of the support are tried, however far off the
        // grid a wild position puts it.
        let (lo, hi) = (lo.max(-SLACK), hi.min(grid.dims[d] as i64 + SLACK));
        let inside = |i: i64| (xp[d] - (grid.origin[d] + i as f64 * grid.dx)).abs() < r;
        let (first, end) = (lo.max(0), hi.min(grid.dims[d] as i64));
        if lo >= hi && !xp[d].is_nan() {
            // No node near: the support lies off the grid along this axis
            // (a NaN position is left to the check for non-finite fields).
            complete = false;
        }
        if (lo..first).chain(end..hi).any(inside) {
            complete = false;
        }
        let mut len = 0;
        for i in first..end {
            let xi = xp[d] - (grid.origin[d] + i as f64 * grid.dx);
            if xi.abs() >= r {
                continue;
            }
            let (w, dw) = shape.weight_1d(xi, grid.dx, lp[d]);
            debug_assert!(len < MAX_PER_AXIS, "shape function support exceeds 2 cells");
            // Nodes inside the support are consecutive, so the first one fixes the rest.
            if len == 0 {
                out.start[d] = i as u32;
            }
            out.w[d][len] = w;
            out.dw[d][len] = dw;
            len += 1;
        }
        out.len[d] = len as u8;
        out.stride[d] = stride as u32;
        stride *= grid.dims[d];
    }
    complete
}

/// The nodes one particle touches, with weights and weight gradients, kept as
/// the D one-dimensional factors of the tensor product (a few dozen numbers,
/// not 3^D expanded entries): the transfers expand them on the fly, which costs
/// less than reading the expanded form back from memory.
#[derive(Clone, Copy, Debug)]
pub struct Stencil<const D: usize> {
    /// First node along each axis (multi-index).
    start: [u32; D],
    /// Nodes along each axis (0 on any axis: an empty stencil).
    len: [u8; D],
    /// The grid's stride of each axis.
    stride: [u32; D],
    /// 1-D weights along each axis.
    w: [[f64; MAX_PER_AXIS]; D],
    /// 1-D weight derivatives along each axis.
    dw: [[f64; MAX_PER_AXIS]; D],
}

impl<const D: usize> Default for Stencil<D> {
    fn default() -> Self {
        Self { start: [0; D], len: [0; D], stride: [0; D], w: [[0.0; MAX_PER_AXIS]; D], dw: [[0.0; MAX_PER_AXIS]; D] }
    }
}

impl<const D: usize> Stencil<D> {
    /// A stencil from its 1-D factors on `grid`: along axis d the nodes
    /// `start[d] ..` with weights `w[d]` and derivatives `dw[d]` (at most
    /// [`MAX_PER_AXIS`] each; both slices of one axis have the same length).
    /// For shape functions that override [`ShapeFn::stencil`].
    pub fn from_axes(grid: &Grid<D>, start: [usize; D], w: [&[f64]; D], dw: [&[f64]; D]) -> Self {
        let mut st = Self::default();
        let mut stride = 1;
        for d in 0..D {
            assert!(w[d].len() == dw[d].len() && w[d].len() <= MAX_PER_AXIS, "axis {d}: bad factor lengths");
            st.start[d] = start[d] as u32;
            st.len[d] = w[d].len() as u8;
            st.stride[d] = stride as u32;
            st.w[d][..w[d].len()].copy_from_slice(w[d]);
            st.dw[d][..dw[d].len()].copy_from_slice(dw[d]);
            stride *= grid.dims[d];
        }
        st
    }

    /// Empty the stencil (no nodes).
    pub fn clear(&mut self) {
        self.len = [0; D];
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.len.iter().map(|&l| l as usize).product()
    }

    /// True if the stencil has no nodes.
    pub fn is_empty(&self) -> bool {
        self.len.contains(&0)
    }

    /// True if some node has a positive weight: every axis has a positive
    /// factor (weights are products of the factors, which are never
    /// negative and too large to underflow).
    pub fn has_weight(&self) -> bool {
        (0..D).all(|d| self.w[d][..self.len[d] as usize].iter().any(|&w| w > 0.0))
    }

    /// Call `f(node, weight, gradient)` for every node, the first axis
    /// fastest, with node indices in the box of nodes whose lowest corner is
    /// the multi-index `lo` and whose strides are `stride` (a patch of the
    /// grid; every node of the stencil must lie in it), as plain nested
    /// loops: what the transfer loops use.
    #[inline(always)]
    pub fn for_each_in(&self, lo: [usize; D], stride: [usize; D], mut f: impl FnMut(usize, f64, Vector<D>)) {
        // The multi-index is dead code here and compiled away.
        self.for_each_in_at(lo, stride, |i, w, g, _| f(i, w, g));
    }

    /// [`Stencil::for_each_in`], also passing each node's multi-index on the
    /// grid (for sums that need the node's position).
    #[inline(always)]
    pub fn for_each_in_at(
        &self,
        lo: [usize; D],
        stride: [usize; D],
        mut f: impl FnMut(usize, f64, Vector<D>, [usize; D]),
    ) {
        // Axes beyond D are one node of weight 1 and slope 0, so one triple
        // loop serves every dimension.
        let axis = |d: usize| -> (usize, usize, [f64; MAX_PER_AXIS], [f64; MAX_PER_AXIS]) {
            if d < D {
                let off = (self.start[d] as usize - lo[d]) * stride[d];
                (self.len[d] as usize, off, self.w[d], self.dw[d])
            } else {
                (1, 0, [1.0; MAX_PER_AXIS], [0.0; MAX_PER_AXIS])
            }
        };
        let (l0, o0, w0, d0) = axis(0);
        let (l1, o1, w1, d1) = axis(1);
        let (l2, o2, w2, d2) = axis(2);
        let s1 = if D > 1 { stride[1.min(D - 1)] } else { 0 };
        let s2 = if D > 2 { stride[2.min(D - 1)] } else { 0 };
        let s0 = stride[0];
        let mut idx = [0usize; D];
        for k2 in 0..l2 {
            if D > 2 {
                idx[2.min(D - 1)] = self.start[2.min(D - 1)] as usize + k2;
            }
            for k1 in 0..l1 {
                if D > 1 {
                    idx[1.min(D - 1)] = self.start[1.min(D - 1)] as usize + k1;
                }
                let w12 = w1[k1] * w2[k2];
                let row = o0 + o1 + o2 + k1 * s1 + k2 * s2;
                for k0 in 0..l0 {
                    idx[0] = self.start[0] as usize + k0;
                    let mut g = Vector::<D>::zeros();
                    g[0] = d0[k0] * w12;
                    if D > 1 {
                        g[1.min(D - 1)] = w0[k0] * d1[k1] * w2[k2];
                    }
                    if D > 2 {
                        g[2.min(D - 1)] = w0[k0] * w1[k1] * d2[k2];
                    }
                    f(row + k0 * s0, w0[k0] * w12, g, idx);
                }
            }
        }
    }

    /// [`Stencil::for_each_in_at`] with the grid's own node indices.
    #[inline(always)]
    pub fn for_each_at(&self, f: impl FnMut(usize, f64, Vector<D>, [usize; D])) {
        self.for_each_in_at([0; D], self.stride.map(|s| s as usize), f)
    }

    /// [`Stencil::for_each_in`] with the grid's own node indices.
    #[inline(always)]
    pub fn for_each(&self, f: impl FnMut(usize, f64, Vector<D>)) {
        self.for_each_in([0; D], self.stride.map(|s| s as usize), f)
    }

    /// The `(node, weight, gradient)` triples, the first axis fastest: the
    /// nodes of [`Stencil::for_each`] collected, for code outside the
    /// transfer loops (one expansion of the tensor product, not two).
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64, Vector<D>)> + use<D> {
        let mut items = [(0, 0.0, Vector::<D>::zeros()); MAX_PER_AXIS * MAX_PER_AXIS * MAX_PER_AXIS];
        let mut k = 0;
        self.for_each(|n, w, g| {
            items[k] = (n, w, g);
            k += 1;
        });
        items.into_iter().take(k)
    }
}

/// ⌊t⌋ for finite t of moderate size, without a libm call (baseline x86-64
/// has no rounding instruction, and the stencil is in the innermost loop).
#[inline]
pub(crate) fn floor_i64(t: f64) -> i64 {
    // `as` saturates, so a huge or infinite t gives i64::MIN or MAX: the
    // steps after it saturate too, and a wild position gets an empty range.
    let i = t as i64;
    if i as f64 > t { i.saturating_sub(1) } else { i }
}

/// The nodes `lo..hi` along axis `d` that may lie strictly inside the
/// support (x − r, x + r) of a particle at coordinate `x` (not clipped to the
/// grid): every node of its stencil along that axis is among them, and the
/// test on |ξ| < r settles the ones rounding puts on the edge.
#[inline]
pub(crate) fn node_range<const D: usize>(grid: &Grid<D>, d: usize, x: f64, r: f64) -> (i64, i64) {
    let inv_dx = 1.0 / grid.dx;
    let s = (x - grid.origin[d]) * inv_dx;
    (floor_i64(s - r * inv_dx).saturating_add(1), ceil_i64(s + r * inv_dx))
}

/// ⌈t⌉, as [`floor_i64`].
#[inline]
fn ceil_i64(t: f64) -> i64 {
    let i = t as i64;
    if (i as f64) < t { i.saturating_add(1) } else { i }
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
        // As near the edge as the support lets the stencil be complete.
        let edge = (shape.radius(g.dx, lp[0]) - g.dx).max(0.025);
        for k in 0..400 {
            let mut xp = Vector::<D>::zeros();
            for d in 0..D {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                // The first points sit in the first and last cells they may.
                xp[d] = match k % 4 {
                    0 => edge + 0.075 * u,
                    1 => 1.0 - edge - 0.075 * u,
                    _ => edge + (1.0 - 2.0 * edge) * u,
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
    fn bspline_invariants_1d_2d_3d() {
        invariants::<1, _>(QuadraticBSpline);
        invariants::<2, _>(QuadraticBSpline);
        invariants::<3, _>(QuadraticBSpline);
        invariants::<1, _>(CubicBSpline);
        invariants::<2, _>(CubicBSpline);
        invariants::<3, _>(CubicBSpline);
        invariants::<2, _>(ShapeFnName::CubicBspline);
    }

    /// The B-splines' inertia Σ S (xᵢ − xₚ)(xᵢ − xₚ)ᵀ is dx²/4·I (quadratic)
    /// and dx²/3·I (cubic) wherever the stencil is complete.
    #[test]
    fn bspline_inertia_is_constant() {
        fn check<S: ShapeFn<2>>(shape: S, inertia: f64) {
            let g = Grid::<2>::covering(Vector::repeat(0.0), Vector::repeat(1.0), 0.07).unwrap();
            let mut st = Stencil::default();
            for k in 0..500 {
                let xp = Vector::<2>::new(0.2 + 0.6 * ((k * 37 % 101) as f64 / 101.0), 0.2 + 0.0013 * k as f64);
                assert!(shape.stencil(&g, &xp, &Vector::repeat(0.0), &mut st));
                let d: crate::math::Matrix<2> = st
                    .iter()
                    .map(|(n, w, _)| {
                        let r = g.node_position(n) - xp;
                        r * r.transpose() * w
                    })
                    .sum();
                assert_relative_eq!(d, crate::math::Matrix::identity() * inertia * 0.07 * 0.07, epsilon = 1e-15);
            }
        }
        check(QuadraticBSpline, ShapeFn::<2>::inertia(&QuadraticBSpline).unwrap());
        check(CubicBSpline, ShapeFn::<2>::inertia(&CubicBSpline).unwrap());
        assert_eq!(ShapeFn::<2>::inertia(&ShapeFnName::QuadraticBspline), Some(0.25));
    }

    /// The closed-form stencils (GIMP, B-splines) against the search over
    /// candidates, on a grid whose cell is not a power of two (so the two
    /// round differently): the same nodes and weights to round-off, and the
    /// search near the edge.
    #[test]
    fn closed_forms_match_the_search_over_candidates() {
        fn check<const D: usize, S: ShapeFn<D>>(shape: S) {
            let g = Grid::<D>::covering(Vector::repeat(0.0), Vector::repeat(1.0), 0.07).unwrap();
            let (mut a, mut b) = (Stencil::<D>::default(), Stencil::<D>::default());
            let mut seed = 777u64;
            for k in 0..2000 {
                let mut xp = Vector::<D>::zeros();
                for d in 0..D {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    xp[d] = 0.02 + 0.96 * ((seed >> 11) as f64 / (1u64 << 53) as f64);
                }
                // Half-sizes from a point per cell to four per axis.
                let lp = Vector::<D>::repeat(0.07 * [0.5, 0.25, 0.125, 0.3][k % 4] * 0.999);
                assert_eq!(shape.stencil(&g, &xp, &lp, &mut a), stencil_by_candidates(&shape, &g, &xp, &lp, &mut b));
                // A node on the edge of the support may be listed with zero weight.
                let (ia, ib): (Vec<_>, Vec<_>) =
                    (a.iter().filter(|e| e.1 > 0.0).collect(), b.iter().filter(|e| e.1 > 0.0).collect());
                assert_eq!(ia.len(), ib.len(), "at {xp:?}");
                for ((na, wa, ga), (nb, wb, gb)) in ia.into_iter().zip(ib) {
                    assert_eq!(na, nb);
                    assert_relative_eq!(wa, wb, epsilon = 1e-13);
                    assert_relative_eq!(ga, gb, epsilon = 1e-11 / 0.07);
                }
            }
        }
        for s in [ShapeFnName::Gimp, ShapeFnName::QuadraticBspline, ShapeFnName::CubicBspline] {
            check::<1, _>(s);
            check::<2, _>(s);
            check::<3, _>(s);
        }
    }

    #[test]
    fn profiles_derivatives_match_finite_differences() {
        let (dx, lp) = (0.1, 0.025);
        for shape in ShapeFnName::ALL {
            for k in 0..400 {
                let xi = -0.21 + k as f64 * 0.00104;
                let (_, dw) = <ShapeFnName as ShapeFn<1>>::weight_1d(&shape, xi, dx, lp);
                let e = 1e-7;
                let fd = (<ShapeFnName as ShapeFn<1>>::weight_1d(&shape, xi + e, dx, lp).0
                    - <ShapeFnName as ShapeFn<1>>::weight_1d(&shape, xi - e, dx, lp).0)
                    / (2.0 * e);
                assert_relative_eq!(dw, fd, epsilon = 1e-5);
            }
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
