//! The Jaumann objective stress rate, as a wrapper any rate-form law opts
//! into: σ̇ = σ̇_law(D) + W σ − σ W, with W = skew(L) the spin. Without it a
//! rate law integrates the stress in a frame that does not turn with the
//! material, so a rigidly rotating pre-stressed body would change its
//! stress; with it the stress turns with the body and its invariants stay.

use super::Constitutive;
use crate::math::Matrix;

/// `M` with the Jaumann rate: the law sees the stretching, the spin turns the stress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jaumann<M>(pub M);

impl<const D: usize, M: Constitutive<D>> Constitutive<D> for Jaumann<M> {
    type History = M::History;
    fn name(&self) -> &str {
        self.0.name()
    }
    #[inline]
    fn stress_rate(&self, stress: &Matrix<D>, vel_grad: &Matrix<D>, history: &Self::History) -> Matrix<D> {
        let w = (vel_grad - vel_grad.transpose()) * 0.5;
        self.0.stress_rate(stress, vel_grad, history) + w * stress - stress * w
    }
    #[inline]
    fn wave_speed(&self, density: f64) -> f64 {
        self.0.wave_speed(density)
    }
    #[inline]
    fn shear_wave_speed(&self, density: f64) -> Option<f64> {
        self.0.shear_wave_speed(density)
    }
    #[inline]
    fn project(&self, stress: &mut Matrix<D>, history: &mut Self::History) {
        self.0.project(stress, history)
    }
    /// The law's own: a symmetric strain increment has no spin.
    #[inline]
    fn tangent(&self, stress: &Matrix<D>, history: &Self::History, dstrain: &Matrix<D>) -> Option<Matrix<D>> {
        self.0.tangent(stress, history, dstrain)
    }
    #[inline]
    fn out_of_plane_stress(&self, stress: &Matrix<D>, history: &Self::History) -> f64 {
        self.0.out_of_plane_stress(stress, history)
    }
}
