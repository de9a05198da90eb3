//! Small-strain linear elasticity (Hooke) in rate form.

use super::Constitutive;
use crate::error::Error;
use crate::math::{Matrix, sym};

/// Hooke's law σ̇ = λ tr(ε̇) I + 2μ ε̇ with effective Lamé constants for the
/// chosen idealisation:
/// - 1-D bar (uniaxial stress): λ = 0, 2μ = E, so σ̇ = E ε̇;
/// - 2-D plane strain: λ, μ of the solid (σ_zz = ν(σ_xx + σ_yy) is implied);
/// - 2-D plane stress: λ* = 2λμ/(λ + 2μ), μ;
/// - 3-D: λ, μ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearElastic {
    /// Young's modulus (Pa).
    pub young: f64,
    /// Poisson's ratio.
    pub poisson: f64,
    /// Effective first Lamé constant of the idealisation (Pa).
    pub lambda: f64,
    /// Shear modulus (Pa).
    pub mu: f64,
    /// Which idealisation the constants describe.
    pub kind: ElasticKind,
}

/// The idealisation a [`LinearElastic`] material describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElasticKind {
    /// 1-D bar under uniaxial stress.
    Bar,
    /// 2-D plane strain.
    PlaneStrain,
    /// 2-D plane stress.
    PlaneStress,
    /// 3-D solid.
    Solid,
}

fn check(young: f64, poisson: f64) -> Result<(), Error> {
    if !(young > 0.0 && young.is_finite()) {
        return Err(Error::invalid("material.young", format!("must be positive, got {young}")));
    }
    if !(poisson > -1.0 && poisson < 0.5) {
        return Err(Error::invalid("material.poisson", format!("must lie in (-1, 0.5), got {poisson}")));
    }
    Ok(())
}

impl LinearElastic {
    fn lame(young: f64, poisson: f64) -> (f64, f64) {
        let lambda = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
        let mu = young / (2.0 * (1.0 + poisson));
        (lambda, mu)
    }

    /// 1-D bar: σ̇ = E ε̇.
    pub fn bar(young: f64) -> Result<Self, Error> {
        check(young, 0.0)?;
        Ok(Self { young, poisson: 0.0, lambda: 0.0, mu: 0.5 * young, kind: ElasticKind::Bar })
    }

    /// 2-D plane strain.
    pub fn plane_strain(young: f64, poisson: f64) -> Result<Self, Error> {
        check(young, poisson)?;
        let (lambda, mu) = Self::lame(young, poisson);
        Ok(Self { young, poisson, lambda, mu, kind: ElasticKind::PlaneStrain })
    }

    /// 2-D plane stress.
    pub fn plane_stress(young: f64, poisson: f64) -> Result<Self, Error> {
        check(young, poisson)?;
        let (lambda, mu) = Self::lame(young, poisson);
        let lambda = 2.0 * lambda * mu / (lambda + 2.0 * mu);
        Ok(Self { young, poisson, lambda, mu, kind: ElasticKind::PlaneStress })
    }

    /// 3-D solid.
    pub fn solid(young: f64, poisson: f64) -> Result<Self, Error> {
        check(young, poisson)?;
        let (lambda, mu) = Self::lame(young, poisson);
        Ok(Self { young, poisson, lambda, mu, kind: ElasticKind::Solid })
    }

    /// Out-of-plane normal stress σ_zz implied by the idealisation, for 2-D von Mises.
    pub fn out_of_plane_stress<const D: usize>(&self, stress: &Matrix<D>) -> f64 {
        match self.kind {
            ElasticKind::PlaneStrain if D == 2 => self.poisson * stress.trace(),
            _ => 0.0,
        }
    }
}

impl<const D: usize> Constitutive<D> for LinearElastic {
    type History = ();
    fn name(&self) -> &str {
        "linear-elastic"
    }
    #[inline]
    fn stress_rate(&self, _stress: &Matrix<D>, vel_grad: &Matrix<D>, _: &()) -> Matrix<D> {
        let eps_dot = sym(vel_grad);
        Matrix::<D>::identity() * (self.lambda * eps_dot.trace()) + eps_dot * (2.0 * self.mu)
    }
    #[inline]
    fn wave_speed(&self, density: f64) -> f64 {
        ((self.lambda + 2.0 * self.mu) / density).sqrt()
    }
    #[inline]
    fn shear_wave_speed(&self, density: f64) -> Option<f64> {
        (self.kind != ElasticKind::Bar).then(|| (self.mu / density).sqrt())
    }
    #[inline]
    fn tangent(&self, stress: &Matrix<D>, _: &(), dstrain: &Matrix<D>) -> Option<Matrix<D>> {
        Some(<Self as Constitutive<D>>::stress_rate(self, stress, dstrain, &()))
    }
    #[inline]
    fn out_of_plane_stress(&self, stress: &Matrix<D>, _: &()) -> f64 {
        LinearElastic::out_of_plane_stress(self, stress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn wave_speeds_match_the_idealisations() {
        let rho = 8960.0;
        let (e, nu) = (1.28e11, 0.3);
        let c1 = <LinearElastic as Constitutive<1>>::wave_speed(&LinearElastic::bar(e).unwrap(), rho);
        assert_relative_eq!(c1, (e / rho).sqrt(), max_relative = 1e-14);
        let ps = LinearElastic::plane_stress(e, nu).unwrap();
        let c2 = <LinearElastic as Constitutive<2>>::wave_speed(&ps, rho);
        assert_relative_eq!(c2, (e / ((1.0 - nu * nu) * rho)).sqrt(), max_relative = 1e-14);
        let pe = LinearElastic::plane_strain(e, nu).unwrap();
        let c3 = <LinearElastic as Constitutive<2>>::wave_speed(&pe, rho);
        assert_relative_eq!(c3, 4385.3, max_relative = 1e-4);
    }

    #[test]
    fn plane_strain_uniform_strain_gives_paper_value() {
        // Biaxial −1 MPa in plane strain: ε = (1 + ν)(1 − 2ν) σ / E = −4.0625e-6.
        let m = LinearElastic::plane_strain(1.28e11, 0.3).unwrap();
        let eps = -4.0625e-6;
        let s = <LinearElastic as Constitutive<2>>::stress_rate(
            &m,
            &Matrix::zeros(),
            &(Matrix::<2>::identity() * eps),
            &(),
        );
        assert_relative_eq!(s[(0, 0)], -1e6, max_relative = 1e-12);
        assert_relative_eq!(m.out_of_plane_stress(&s), -0.6e6, max_relative = 1e-12);
    }

    #[test]
    fn bad_constants_are_refused() {
        assert!(LinearElastic::solid(1e9, 0.5).is_err());
        assert!(LinearElastic::plane_strain(-1.0, 0.3).is_err());
        assert!(LinearElastic::bar(f64::NAN).is_err());
    }

    #[test]
    fn skew_velocity_gradient_gives_no_stress_rate() {
        let m = LinearElastic::solid(1e9, 0.25).unwrap();
        let w = Matrix::<3>::new(0.0, 1.0, -2.0, -1.0, 0.0, 0.5, 2.0, -0.5, 0.0);
        let s = <LinearElastic as Constitutive<3>>::stress_rate(&m, &Matrix::zeros(), &w, &());
        assert_relative_eq!(s, Matrix::zeros(), epsilon = 1e-6);
    }
}
