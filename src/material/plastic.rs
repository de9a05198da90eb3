//! What the plastic laws share: the history layout and the plane-strain
//! embedding of a 2-D stress in 3-D.
//!
//! In plane strain the total ε_zz is zero, so with plastic flow the elastic
//! ε_zz is −ε^p_zz and isotropic elasticity gives the out-of-plane stress
//! σ_zz = ν(σ_xx + σ_yy) − E ε^p_zz (whatever the flow rule). A return
//! mapping works on the 3×3 stress this builds and writes back its
//! in-plane part.

use super::LinearElastic;
use crate::math::{Matrix, full_stress};
use nalgebra::Matrix3;

/// History of a plastic particle: [equivalent plastic strain ē_p, plastic
/// ε_zz (plane strain; zero otherwise)].
pub type PlasticHistory = [f64; 2];

/// The 3×3 stress of a D-dimensional one: σ_zz from the plastic ε_zz in
/// plane strain, zero padding otherwise.
pub(crate) fn embed<const D: usize>(elastic: &LinearElastic, s: &Matrix<D>, h: &PlasticHistory) -> Matrix3<f64> {
    let szz = if D == 2 { elastic.poisson * s.trace() - elastic.young * h[1] } else { 0.0 };
    full_stress(s, szz)
}

/// Write the in-plane (D×D) part of a 3×3 stress back.
pub(crate) fn write_back<const D: usize>(stress: &mut Matrix<D>, full: &Matrix3<f64>) {
    for i in 0..D {
        for j in 0..D {
            stress[(i, j)] = full[(i, j)];
        }
    }
}

/// The D×D part of a 3×3 tensor.
pub(crate) fn in_plane<const D: usize>(full: &Matrix3<f64>) -> Matrix<D> {
    Matrix::<D>::from_fn(|i, j| full[(i, j)])
}

/// How far below the yield surface a state still counts as on it, relative
/// to the current yield limit (for choosing the plastic tangent).
pub(crate) const ON_SURFACE: f64 = 1e-9;
