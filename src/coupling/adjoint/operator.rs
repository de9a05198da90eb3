//! The SPH half of the adjoint couplings.
//!
//! Each particle `a` has a blend weight αₐ ∈ [0, 1] (1 in SPH, 0 in MPM). Its
//! SPH row of the strain-rate operator is
//! L_SPH,a = [Σ_b (m_b/ρₐ)(v_b − vₐ) ⊗ ∇ₐWₐb] Mₐ⁻¹, with Mₐ = I or, for the
//! corrected gradient, Mₐ = Σ_b (m_b/ρₐ)(x_b − xₐ) ⊗ ∇ₐWₐb. The weights m_b/ρₐ
//! (not the paper's m_b/ρ_b) are what makes the Gray–Monaghan force the adjoint.
//!
//! The adjoint of α times those rows is again a Gray–Monaghan sum, with the
//! stress replaced by Pₐ = αₐ σₐ Mₐ⁻ᵀ / ρₐ²:
//! dvₐ/dt = Σ_b m_b (Pₐ + P_b) ∇ₐWₐb. Material points (α = 0) have P = 0 and
//! receive only the reactions of their SPH neighbours. With grid kinematics
//! the rows read neighbours at the velocity they move with, and the caller
//! passes the (1 − α) share of each reaction back through the grid
//! ([`crate::mpm::route`]), which is the adjoint of that read.

use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::particles::Scheme;
use crate::sph::neighbors::NeighborList;
use crate::sph::{ArtificialViscosity, Pair, PairTerm};
use rayon::prelude::*;

/// Blend weights α: 1 for SPH and 0 for MPM particles when `width` is zero;
/// otherwise linear across `width` (m) centred on the interface, with the
/// interface half a particle spacing beyond the nearest particle of the other
/// scheme.
pub fn blend_weights<const D: usize>(x: &[Vector<D>], scheme: &[Scheme], width: f64, spacing: f64) -> Vec<f64> {
    let n = x.len();
    let sharp: Vec<f64> = scheme.iter().map(|&s| if s == Scheme::Sph { 1.0 } else { 0.0 }).collect();
    if width <= 0.0 {
        return sharp;
    }
    let radius = 0.5 * width + spacing;
    let mut nl = NeighborList::default();
    let all = vec![true; n];
    // Only minima are read: the order of the rows does not matter.
    nl.build(x, &all, &all, radius, None);
    (0..n)
        .map(|p| {
            let nearest = nl
                .of(p)
                .iter()
                .filter(|&&q| scheme[q as usize] != scheme[p])
                .map(|&q| (x[p] - x[q as usize]).norm())
                .fold(f64::INFINITY, f64::min);
            if !nearest.is_finite() {
                return sharp[p];
            }
            let d = nearest - 0.5 * spacing;
            let signed = if scheme[p] == Scheme::Sph { d } else { -d };
            (0.5 + signed / width).clamp(0.0, 1.0)
        })
        .collect()
}

/// Inputs shared by the two SPH passes.
pub struct SphRows<'a, const D: usize> {
    /// Positions.
    pub x: &'a [Vector<D>],
    /// Velocities.
    pub v: &'a [Vector<D>],
    /// Densities.
    pub density: &'a [f64],
    /// Masses.
    pub mass: &'a [f64],
    /// Blend weights α.
    pub alpha: &'a [f64],
    /// Neighbour lists (see [`crate::sph::neighbors::NeighborList::build_one_sided`]:
    /// pairs of two particles with α = 0 may be left out).
    pub neighbors: &'a NeighborList,
    /// ∇ₐWₐb of every listed pair, aligned with the lists' entries
    /// ([`pair_gradients`]): both passes read them.
    pub grad_w: &'a [Vector<D>],
    /// Support radius.
    pub h: f64,
}

impl<const D: usize> SphRows<'_, D> {
    /// The neighbours b of particle a with ∇ₐWₐb.
    #[inline]
    fn pairs(&self, a: usize) -> impl Iterator<Item = (usize, &Vector<D>)> {
        let nl = self.neighbors;
        nl.of(a).iter().map(|&b| b as usize).zip(&self.grad_w[nl.range(a)])
    }
}

/// ∇ₐWₐb of every listed pair, once per evaluation.
pub fn pair_gradients<const D: usize, K: Kernel<D>>(
    kernel: &K,
    x: &[Vector<D>],
    neighbors: &NeighborList,
    h: f64,
    out: &mut Vec<Vector<D>>,
) {
    neighbors.per_pair(out, Vector::zeros(), |a, b| kernel.grad_w(&(x[a] - x[b]), h));
}

/// Pass 1: the SPH velocity gradient of every particle with α > 0, and the
/// inverse gradient-correction matrix Mₐ⁻¹ (identity when not corrected).
pub fn gradients<const D: usize>(
    rows: &SphRows<'_, D>,
    corrected: bool,
    vel_grad: &mut [Matrix<D>],
    m_inv: &mut [Matrix<D>],
) {
    vel_grad.par_iter_mut().zip(m_inv.par_iter_mut()).enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(
        |(a, (l, mi))| {
            *mi = Matrix::identity();
            if rows.alpha[a] <= 0.0 {
                *l = Matrix::zeros();
                return;
            }
            let inv_rho = 1.0 / rows.density[a];
            let mut grad = Matrix::<D>::zeros();
            let mut moment = Matrix::<D>::zeros();
            for (b, gw) in rows.pairs(a) {
                let x_ba = rows.x[b] - rows.x[a];
                let gw = gw * (rows.mass[b] * inv_rho);
                grad += (rows.v[b] - rows.v[a]) * gw.transpose();
                moment += x_ba * gw.transpose();
            }
            if corrected {
                // A particle with too few neighbours for a full-rank moment keeps
                // the plain gradient rather than an ill-conditioned inverse.
                if let Some(inv) = moment.try_inverse().filter(|m| m.iter().all(|c| c.is_finite())) {
                    *mi = inv;
                }
            }
            *l = grad * *mi;
        },
    );
}

/// The deformation gradient F = ∂x/∂X of every particle with α > 0, from
/// its SPH neighbours with α > 0 alone: F⁻¹ = ∇X is the corrected SPH
/// gradient of the reference positions, exact for every affine motion, so F
/// turns with the body. NaN where the moment or ∇X is singular.
pub fn deformation_gradients<const D: usize>(rows: &SphRows<'_, D>, reference: &[Vector<D>], out: &mut [Matrix<D>]) {
    out.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(a, f)| {
        *f = Matrix::from_element(f64::NAN);
        if rows.alpha[a] <= 0.0 {
            return;
        }
        let mut grad = Matrix::<D>::zeros();
        let mut moment = Matrix::<D>::zeros();
        for (b, gw) in rows.pairs(a).filter(|&(b, _)| rows.alpha[b] > 0.0) {
            let gw = gw * rows.mass[b];
            grad += (reference[b] - reference[a]) * gw.transpose();
            moment += (rows.x[b] - rows.x[a]) * gw.transpose();
        }
        if let Some(g) = moment.try_inverse().map(|m| grad * m)
            && let Some(inv) = g.try_inverse()
            && inv.iter().all(|c| c.is_finite())
        {
            *f = inv;
        }
    });
}

/// Hourglass control for SPH pairs: penalises the part of the relative motion
/// that the particles' own gradients do not explain, so it vanishes for every
/// linear field (the patch test is untouched) and acts only on the zero-energy
/// modes (odd–even in 1-D, checkerboard in 2-D) that the nearest-neighbour SPH
/// stencil at h = 2·spacing cannot see.
///
/// - viscous part, on eₐb = vₐb − ½(Lₐ + L_b) xₐb:
///   dvₐ/dt −= Σ_b (m_b/ρ̄) 2ν eₐb |∇ₐWₐb| / rₐb with ν = `coefficient`·c̄·h;
/// - elastic part, on the position error εₐb = xₐb − ½(Fₐ + F_b) Xₐb, X the
///   reference positions and F the deformation gradient
///   ([`deformation_gradients`]), on pairs of two particles with an SPH
///   share (a material point has no SPH gradient):
///   dvₐ/dt −= Σ_b (m_b/ρ̄) 2κ εₐb |∇ₐWₐb| / rₐb with κ = `stiffness`·c̄². It
///   gives the spurious modes a stiffness, so they neither drift under load nor
///   linger as slow, over-damped modes in a damped relaxation. The error is
///   measured in the current frame, so the term turns with the body: measured
///   in the reference frame it pushes at an angle to the motion it resists,
///   which destabilises a body that has turned by a few tens of degrees.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Hourglass {
    /// Dimensionless coefficient of ν = coefficient·c̄·h.
    pub coefficient: f64,
    /// Dimensionless coefficient of κ = stiffness·c̄² (0 for none).
    pub stiffness: f64,
}

impl Hourglass {
    /// What an adjoint coupling applies to SPH pairs unless told otherwise:
    /// the viscous part damps the zero-energy modes, the elastic part keeps
    /// them from drifting under load, and together they keep SPH stable in
    /// tension, static or vibrating (the book's hard cases). Tension gives
    /// those modes a negative stiffness of order σ/ρ, so the elastic part
    /// holds them up to a tensile strain of about `stiffness`; a stiffer one
    /// also pushes harder on the kinks of real deformation.
    pub const DEFAULT: Hourglass = Hourglass { coefficient: 0.1, stiffness: 0.05 };
}

/// Inputs of the force pass beyond [`SphRows`].
pub struct ForceInput<'a, const D: usize> {
    /// Pₐ = αₐ σₐ Mₐ⁻ᵀ / ρₐ² of every particle (zero where α = 0).
    pub p: &'a [Matrix<D>],
    /// Full velocity gradient of every particle (for hourglass control).
    pub vel_grad: &'a [Matrix<D>],
    /// Wave speeds.
    pub wave_speed: &'a [f64],
    /// Artificial viscosity, if on.
    pub viscosity: Option<ArtificialViscosity>,
    /// Hourglass control, if on.
    pub hourglass: Option<Hourglass>,
    /// Artificial stress (tensors Rₐ, 1/W(Δp), parameters, initial positions), if on.
    #[allow(clippy::type_complexity)]
    pub artificial_stress: Option<(&'a [Matrix<D>], &'a [f64], crate::sph::ArtificialStress, &'a [Vector<D>])>,
    /// Reference positions X and deformation gradients F (NaN where F is
    /// singular), for elastic hourglass control.
    pub deformation: Option<(&'a [Vector<D>], &'a [Matrix<D>])>,
}

/// Pass 2: dvₐ/dt = Σ_b m_b (Pₐ + P_b) ∇ₐWₐb for every particle, plus the
/// dissipative pair terms on pairs with an SPH share ½(αₐ + α_b) > 0.
pub fn forces<const D: usize, K: Kernel<D>>(
    kernel: &K,
    rows: &SphRows<'_, D>,
    f: &ForceInput<'_, D>,
    accel: &mut [Vector<D>],
) {
    accel.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(a, acc)| {
        let mut sum = Vector::<D>::zeros();
        for (b, &gw) in rows.pairs(a) {
            let x_ab = rows.x[a] - rows.x[b];
            let m_b = rows.mass[b];
            sum += (f.p[a] + f.p[b]) * gw * m_b;
            let share = 0.5 * (rows.alpha[a] + rows.alpha[b]);
            if share <= 0.0 {
                continue;
            }
            let r = x_ab.norm();
            let v_ab = rows.v[a] - rows.v[b];
            if let Some(av) = f.viscosity {
                let pair = Pair {
                    x_ab,
                    v_ab,
                    r,
                    grad_w: gw,
                    m_b,
                    rho_a: rows.density[a],
                    rho_b: rows.density[b],
                    c_a: f.wave_speed[a],
                    c_b: f.wave_speed[b],
                    h: rows.h,
                    a,
                    b,
                };
                sum += av.accel(&pair) * share;
            }
            if let Some((rt, inv_w_dp, params, x0)) = f.artificial_stress {
                let rs = rt[a] + rt[b];
                if rs.iter().any(|c| *c != 0.0) {
                    let w0 = || kernel.w((x0[a] - x0[b]).norm(), rows.h);
                    let fab = params.factor(kernel.w(r, rows.h), w0, inv_w_dp[a].min(inv_w_dp[b]));
                    sum += rs * gw * (share * m_b * fab);
                }
            }
            if let Some(hg) = f.hourglass
                && r > 0.0
            {
                let e = v_ab - (f.vel_grad[a] + f.vel_grad[b]) * x_ab * 0.5;
                let c = 0.5 * (f.wave_speed[a] + f.wave_speed[b]);
                let nu = hg.coefficient * c * rows.h;
                let rho = 0.5 * (rows.density[a] + rows.density[b]);
                let w = share * m_b / rho * 2.0 * gw.norm() / r;
                sum -= e * (w * nu);
                // Only pairs of two SPH particles: a material point has no
                // SPH gradient, and its grid resists the modes the term is for.
                if let Some((x0, def)) = f.deformation
                    && rows.alpha[a] > 0.0
                    && rows.alpha[b] > 0.0
                {
                    let eps = x_ab - (def[a] + def[b]) * (x0[a] - x0[b]) * 0.5;
                    if eps.iter().all(|c| c.is_finite()) {
                        sum -= eps * (w * hg.stiffness * c * c);
                    }
                }
            }
        }
        *acc = sum;
    });
}
