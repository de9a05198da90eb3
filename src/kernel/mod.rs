//! SPH smoothing kernels W(r, h).
//!
//! mpmsph uses the *support-radius* convention of the coupling paper: the kernel
//! vanishes for r ≥ h, and h is set equal to the MPM cell width, so "an SPH
//! particle within one cell of the grid" and "a material point inside an SPH
//! particle's support" are the same distance test (physics reference §3.4).
//! A kernel states its support explicitly through [`Kernel::support`]; nothing in
//! the solver assumes a convention.

mod cubic_spline;
mod wendland;

pub use cubic_spline::CubicSpline;
pub use wendland::WendlandC2;

use crate::math::Vector;

/// A radially symmetric smoothing kernel normalised in `D` dimensions.
///
/// Implement it for your own type (it may carry parameters or tables) and pass
/// it to [`crate::sim::Simulation`]; the SPH loops are monomorphised over it.
pub trait Kernel<const D: usize>: Copy + Send + Sync + 'static {
    /// Name used in logs and result files.
    fn name(&self) -> &'static str;
    /// Support radius as a multiple of `h` (W = 0 for r ≥ support·h).
    fn support(&self) -> f64;
    /// Kernel value W(r, h).
    fn w(&self, r: f64, h: f64) -> f64;
    /// Radial derivative ∂W/∂r.
    fn dw_dr(&self, r: f64, h: f64) -> f64;
    /// Gradient ∇ₐW(xₐ − x_b, h) with respect to the first point, given xₐ − x_b.
    #[inline]
    fn grad_w(&self, x_ab: &Vector<D>, h: f64) -> Vector<D> {
        self.grad_w_at(x_ab, x_ab.norm(), h)
    }
    /// The same gradient when the pair loop already has r = |xₐ − x_b| (the
    /// SPH loops call this one, so a kernel with its own gradient overrides
    /// this method rather than [`Kernel::grad_w`]).
    #[inline]
    fn grad_w_at(&self, x_ab: &Vector<D>, r: f64, h: f64) -> Vector<D> {
        if r > 0.0 { x_ab * (self.dw_dr(r, h) / r) } else { Vector::zeros() }
    }
}

/// Normalisation σ_D/h^D of a kernel whose unit-support form has σ = `c`,
/// from 1/h (shared by every kernel here). The kernels compute 1/h and this
/// first, so that in a pair loop (one h) they are loop constants and each pair
/// pays multiplications: a division per pair for q = r/h, one for the
/// normalisation and one for ∂W/∂r's 1/h were a chain of three divisions, most
/// of the SPH pair loop's time.
#[inline]
pub(crate) fn norm_factor<const D: usize>(c: [f64; 3], inv_h: f64) -> f64 {
    c[D - 1] * inv_h.powi(D as i32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// ∫ W dV over the support, by a fine radial midpoint rule.
    fn integral<const D: usize, K: Kernel<D>>(k: K) -> f64 {
        let h = 0.37;
        let n = 200_000;
        let rmax = k.support() * h;
        let dr = rmax / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                let shell = match D {
                    1 => 2.0,
                    2 => 2.0 * std::f64::consts::PI * r,
                    _ => 4.0 * std::f64::consts::PI * r * r,
                };
                k.w(r, h) * shell * dr
            })
            .sum()
    }

    fn gradient_matches_fd<const D: usize, K: Kernel<D>>(k: K) {
        let h = 0.1;
        let mut x = Vector::<D>::zeros();
        for d in 0..D {
            x[d] = 0.013 * (d as f64 + 1.0) + 0.011;
        }
        let g = k.grad_w(&x, h);
        let eps = 1e-7;
        for d in 0..D {
            let mut xp = x;
            let mut xm = x;
            xp[d] += eps;
            xm[d] -= eps;
            let fd = (k.w(xp.norm(), h) - k.w(xm.norm(), h)) / (2.0 * eps);
            assert_relative_eq!(g[d], fd, max_relative = 1e-6);
        }
    }

    fn check<const D: usize, K: Kernel<D>>(k: K) {
        assert_relative_eq!(integral::<D, K>(k), 1.0, max_relative = 1e-8);
        gradient_matches_fd::<D, K>(k);
        assert_eq!(k.w(k.support() * 0.2, 0.2), 0.0);
    }

    #[test]
    fn cubic_spline_is_normalised_with_consistent_gradient() {
        check::<1, _>(CubicSpline);
        check::<2, _>(CubicSpline);
        check::<3, _>(CubicSpline);
    }

    #[test]
    fn wendland_is_normalised_with_consistent_gradient() {
        check::<1, _>(WendlandC2);
        check::<2, _>(WendlandC2);
        check::<3, _>(WendlandC2);
    }

    #[test]
    fn lattice_sum_is_exact_in_1d_at_h_equal_two_spacings() {
        // physics reference §3.4: dp (W(0) + 2 W(dp)) = 1 for the support-h cubic.
        let (h, dp) = (0.1, 0.05);
        let s = dp
            * (<CubicSpline as Kernel<1>>::w(&CubicSpline, 0.0, h)
                + 2.0 * <CubicSpline as Kernel<1>>::w(&CubicSpline, dp, h));
        assert_relative_eq!(s, 1.0, epsilon = 1e-14);
    }
}
