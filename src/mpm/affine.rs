//! The affine particle-in-cell transfer (APIC, Jiang et al. 2015): each
//! material point carries, besides its velocity vₚ, the moment
//! Bₚ = Σᵢ Sᵢₚ vᵢ (xᵢ − xₚ)ᵀ of the grid velocity about itself, and P2G
//! gives node i the momentum Σₚ mₚ Sᵢₚ (vₚ + Bₚ Dₚ⁻¹ (xᵢ − xₚ)), where
//! Dₚ = Σᵢ Sᵢₚ (xᵢ − xₚ)(xᵢ − xₚ)ᵀ is the shape function's inertia.
//!
//! With FLIP ([`VelocityTransfer::Flip`], a point's velocity changes by the
//! grid's acceleration) a point keeps velocity components the grid cannot
//! see, and the nodal velocities of a rigid rotation are those of the
//! particles' centroid: angular momentum is neither carried by the grid nor
//! kept. APIC replaces a point's velocity by the grid's at the end of each
//! step (vₚ = Σᵢ Sᵢₚ vᵢ, Bₚ as above, with the kicked nodal velocities), as
//! PIC does, but the affine part lets the grid carry every linear velocity
//! field exactly, so a rotation passes from points to grid and back without
//! loss. Linear and angular momentum are kept exactly by the transfers in
//! both directions and by the step's motion (xₚ moves with vₚ), whatever
//! the stress: the total angular momentum, about the origin,
//! Σₚ mₚ (xₚ vₚᵀ − vₚ xₚᵀ + Bₚᵀ − Bₚ) (as a skew matrix), changes only by
//! external torques. What PIC filters, the components the grid cannot
//! carry, is lost: APIC dissipates, FLIP does not.
//!
//! The transfer needs a shape function of constant inertia
//! ([`crate::shape::ShapeFn::inertia`]: the B-splines), so that Dₚ⁻¹ is a
//! number, and the kick-first step ([`crate::integrate::SymplecticEuler`])
//! with the kick fused into the grid pass: the step is then the update of
//! an explicit APIC code, written as a rate (Δv = Σᵢ Sᵢₚ vᵢⁿ⁺¹ − vₚ over Δt).

use super::GridState;
use crate::grid::Grid;
use crate::math::{Matrix, Vector};
use crate::shape::Stencil;
use crate::state::{Rates, State};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How material points take their velocity from the grid (a scene's
/// `numerics.transfer`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityTransfer {
    /// dvₚ/dt = Σᵢ Sᵢₚ aᵢ: a point's velocity changes by the grid's
    /// acceleration and keeps what the grid cannot see (no dissipation).
    #[default]
    Flip,
    /// The affine transfer of this module: points take the grid's velocity
    /// and its affine moment each step; angular momentum is kept.
    Apic,
}

impl VelocityTransfer {
    /// The transfer's name, as a run reports it.
    pub fn name(self) -> &'static str {
        match self {
            VelocityTransfer::Flip => "flip",
            VelocityTransfer::Apic => "apic",
        }
    }
}

/// What P2G needs for the affine part of the momentum.
#[derive(Clone, Copy)]
pub struct AffineInput<'a, const D: usize> {
    /// Particle positions.
    pub x: &'a [Vector<D>],
    /// The moments Bₚ.
    pub moments: &'a [Matrix<D>],
    /// 1/D, the inverse of the shape function's inertia (1/m²).
    pub inv_inertia: f64,
    /// The grid, for the nodes' positions.
    pub grid: &'a Grid<D>,
}

/// The affine moment B = ∇v D of a point at `x` in the velocity field
/// `velocity`, for a shape function of inertia D = `inertia`·I (m²): what
/// the transfer would carry for that field if it is linear near the point.
/// The gradient is a central difference over `step` (m), exact for linear
/// fields and second order otherwise.
pub fn moment_of<const D: usize>(
    velocity: impl Fn(&Vector<D>) -> Vector<D>,
    x: &Vector<D>,
    step: f64,
    inertia: f64,
) -> Matrix<D> {
    let mut grad = Matrix::<D>::zeros();
    for d in 0..D {
        let mut e = Vector::<D>::zeros();
        e[d] = step;
        grad.set_column(d, &((velocity(&(x + e)) - velocity(&(x - e))) / (2.0 * step)));
    }
    grad * inertia
}

/// The moments Σᵢ Sᵢₚ vᵢ (xᵢ − xₚ)ᵀ of the nodal velocities in `state`
/// about the particles in `receive`, into `out` (others left as they are).
pub fn moments<const D: usize>(
    grid: &Grid<D>,
    state: &GridState<D>,
    x: &[Vector<D>],
    stencils: &[Stencil<D>],
    receive: &[bool],
    out: &mut [Matrix<D>],
) {
    out.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, b)| {
        if !receive[p] {
            return;
        }
        let mut m = Matrix::<D>::zeros();
        stencils[p].for_each_at(|n, w, _, k| {
            m += state.velocity[n] * ((grid.node_at(k) - x[p]) * w).transpose();
        });
        *b = m;
    });
}

/// The affine step as rates over `dt`, for the particles in `receive`:
/// velocity rate (u − v)/Δt from the grid velocity u at the point (`out.x`,
/// taken with the kicked nodal velocities), moment rate (B′ − B)/Δt from
/// the new moments `new_moments`; the other particles' moments decay to
/// zero in the step (they are not the grid's).
pub fn rates<const D: usize>(
    state: &State<D>,
    new_moments: &[Matrix<D>],
    receive: &[bool],
    dt: f64,
    out: &mut Rates<D>,
) {
    let inv = 1.0 / dt;
    let (v, b) = (&state.v, &state.affine);
    let Rates { x: grid_v, v: accel, affine: moment_rate, .. } = out;
    accel.par_iter_mut().zip(moment_rate.par_iter_mut()).enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(
        |(p, (a, r))| {
            if receive[p] {
                *a = (grid_v[p] - v[p]) * inv;
                *r = (new_moments[p] - b[p]) * inv;
            } else {
                *r = -b[p] * inv;
            }
        },
    );
}
