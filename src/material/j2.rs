//! J2 (von Mises) plasticity with linear isotropic hardening, by radial
//! return (Simo & Hughes 1998, §3.3), in the bar form in 1-D, plane strain
//! in 2-D and in 3-D.
//!
//! The solver integrates the elastic (Hooke) stress rate through a step and
//! then calls [`Constitutive::project`]: the trial stress is returned to
//! the yield surface q = σ_y + H ē_p along the deviatoric normal, with
//! Δγ = (q_trial − σ_y − H ē_p) / (3μ + H), which for linear hardening is
//! exact for a step of constant strain rate. The bar form is the scalar
//! version, Δγ = (|σ| − σ_y − H ē_p) / (E + H). Either way the uniaxial
//! response past yield has the tangent E_t = E H / (E + H).
//!
//! Plane strain keeps ε_zz = 0 with plastic flow: the out-of-plane stress is
//! σ_zz = ν(σ_xx + σ_yy) − E ε^p_zz, so the history carries ε^p_zz beside ē_p.

use super::plastic::{ON_SURFACE, PlasticHistory, embed, in_plane, write_back};
use super::{Constitutive, ElasticKind, LinearElastic};
use crate::error::Error;
use crate::math::{Matrix, ddot, von_mises_3};
use nalgebra::Matrix3;

/// J2 plasticity with linear isotropic hardening.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct J2Plastic {
    /// The elastic part (its idealisation is the plastic model's too).
    pub elastic: LinearElastic,
    /// Initial yield stress σ_y (Pa), in uniaxial terms.
    pub yield_stress: f64,
    /// Plastic hardening modulus H = dσ_y/dē_p (Pa); 0 is perfect plasticity.
    pub hardening: f64,
}

/// History of a J2 particle: [equivalent plastic strain ē_p, plastic ε_zz
/// (plane strain; zero otherwise)].
pub type J2History = PlasticHistory;

impl J2Plastic {
    /// A J2 model on top of an elastic one; plane stress is not supported
    /// (its return mapping is a different algorithm).
    pub fn new(elastic: LinearElastic, yield_stress: f64, hardening: f64) -> Result<Self, Error> {
        if !(yield_stress > 0.0 && yield_stress.is_finite()) {
            return Err(Error::invalid("material.yield_stress", format!("must be positive, got {yield_stress}")));
        }
        if !(hardening >= 0.0 && hardening.is_finite()) {
            return Err(Error::invalid("material.hardening", format!("must be non-negative, got {hardening}")));
        }
        if elastic.kind == ElasticKind::PlaneStress {
            return Err(Error::invalid(
                "material.idealisation",
                "J2 plasticity supports the bar (1-D), plane strain (2-D) and the solid (3-D), not plane stress",
            ));
        }
        Ok(Self { elastic, yield_stress, hardening })
    }

    /// The uniaxial stress at a monotonic uniaxial strain ε (closed form):
    /// E ε below yield, sign(ε)(σ_y + E_t(|ε| − σ_y/E)) above, E_t = EH/(E + H).
    pub fn uniaxial_stress(&self, strain: f64) -> f64 {
        let e = self.elastic.young;
        let ey = self.yield_stress / e;
        if strain.abs() <= ey {
            e * strain
        } else {
            let et = e * self.hardening / (e + self.hardening);
            strain.signum() * (self.yield_stress + et * (strain.abs() - ey))
        }
    }

    /// Distance of a state outside the yield surface, f = q − σ_y − H ē_p
    /// (≤ 0 on or inside it).
    pub fn yield_function<const D: usize>(&self, stress: &Matrix<D>, h: &J2History) -> f64 {
        let limit = self.yield_stress + self.hardening * h[0];
        if self.elastic.kind == ElasticKind::Bar {
            return stress[(0, 0)].abs() - limit;
        }
        von_mises_3(&embed(&self.elastic, stress, h)) - limit
    }
}

impl<const D: usize> Constitutive<D> for J2Plastic {
    type History = J2History;
    fn name(&self) -> &str {
        "j2-plastic"
    }
    #[inline]
    fn stress_rate(&self, stress: &Matrix<D>, vel_grad: &Matrix<D>, _: &J2History) -> Matrix<D> {
        <LinearElastic as Constitutive<D>>::stress_rate(&self.elastic, stress, vel_grad, &())
    }
    #[inline]
    fn wave_speed(&self, density: f64) -> f64 {
        <LinearElastic as Constitutive<D>>::wave_speed(&self.elastic, density)
    }
    #[inline]
    fn shear_wave_speed(&self, density: f64) -> Option<f64> {
        <LinearElastic as Constitutive<D>>::shear_wave_speed(&self.elastic, density)
    }
    fn project(&self, stress: &mut Matrix<D>, h: &mut J2History) {
        let (e, hard, mu) = (self.elastic.young, self.hardening, self.elastic.mu);
        let limit = self.yield_stress + hard * h[0];
        if self.elastic.kind == ElasticKind::Bar {
            let f = stress[(0, 0)].abs() - limit;
            if f > 0.0 {
                let dg = f / (e + hard);
                stress[(0, 0)] -= stress[(0, 0)].signum() * e * dg;
                h[0] += dg;
            }
            return;
        }
        let full = embed(&self.elastic, stress, h);
        let q = von_mises_3(&full);
        let f = q - limit;
        if f <= 0.0 {
            return;
        }
        let p = full.trace() / 3.0;
        let dev = full - Matrix3::identity() * p;
        let dg = f / (3.0 * mu + hard);
        let shrink = 1.0 - 3.0 * mu * dg / q;
        write_back(stress, &(dev * shrink + Matrix3::identity() * p));
        h[0] += dg;
        if D == 2 {
            // Flow direction n = (3/2) s/q; its zz part is the plastic ε_zz.
            h[1] += dg * 1.5 * dev[(2, 2)] / q;
        }
    }
    /// The continuum elastic–plastic tangent: on the yield surface and
    /// loading, C − 6μ²/(3μ + H) N⊗N with N = s/|s| (in the bar, E_t = EH/(E + H));
    /// Hooke's law otherwise.
    fn tangent(&self, stress: &Matrix<D>, h: &J2History, dstrain: &Matrix<D>) -> Option<Matrix<D>> {
        let elastic = <LinearElastic as Constitutive<D>>::stress_rate(&self.elastic, stress, dstrain, &());
        let limit = self.yield_stress + self.hardening * h[0];
        if self.yield_function(stress, h) < -ON_SURFACE * limit {
            return Some(elastic);
        }
        if self.elastic.kind == ElasticKind::Bar {
            let e = self.elastic.young;
            let loading = stress[(0, 0)] * dstrain[(0, 0)] > 0.0;
            return Some(if loading { elastic * (self.hardening / (e + self.hardening)) } else { elastic });
        }
        let full = embed(&self.elastic, stress, h);
        let dev = full - Matrix3::identity() * (full.trace() / 3.0);
        // In-plane part of N; dε has no zz part (plane strain), so N:dε is in-plane.
        let n = in_plane::<D>(&(dev / dev.norm()));
        let load = ddot(&n, dstrain);
        let mu = self.elastic.mu;
        Some(if load > 0.0 { elastic - n * (6.0 * mu * mu / (3.0 * mu + self.hardening) * load) } else { elastic })
    }
    fn out_of_plane_stress(&self, stress: &Matrix<D>, h: &J2History) -> f64 {
        if D == 2 { embed(&self.elastic, stress, h)[(2, 2)] } else { 0.0 }
    }
}
