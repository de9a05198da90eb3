//! Drucker–Prager plasticity for soils and other frictional materials, with
//! linear hardening of the cohesion and a dilatancy angle of its own
//! (non-associated flow when it differs from the friction angle), by the
//! return mapping of de Souza Neto, Perić & Owen (2008, §8.3.3): to the
//! smooth cone, or to its apex when the cone return would overshoot it.
//!
//! Yield function and flow potential (tension positive, p = tr σ / 3):
//! f = √J₂ + η p − ξ c(ē_p), g = √J₂ + η̄ p, c = c₀ + H ē_p. The constants
//! match the cone to the outer (compressive) edges of the Mohr–Coulomb
//! pyramid: η = 6 sin φ / (√3 (3 − sin φ)), ξ = 6 cos φ / (√3 (3 − sin φ)),
//! η̄ the same with the dilatancy angle ψ. With linear hardening both
//! returns are exact for a step of constant strain rate.
//!
//! In 1-D (the bar, uniaxial stress) J₂ = σ²/3 and p = σ/3: the bar yields
//! at σ_t = ξc/(1/√3 + η/3) in tension and at −ξc/(1/√3 − η/3) in
//! compression. Plane strain carries ε^p_zz as J2 does.

use super::plastic::{ON_SURFACE, PlasticHistory, embed, in_plane, write_back};
use super::{Constitutive, ElasticKind, LinearElastic};
use crate::error::Error;
use crate::math::{Matrix, ddot, full_stress};
use nalgebra::Matrix3;

const SQRT3: f64 = 1.732_050_807_568_877_2;

/// Drucker–Prager plasticity with linear cohesion hardening.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DruckerPrager {
    /// The elastic part (its idealisation is the plastic model's too).
    pub elastic: LinearElastic,
    /// Initial cohesion c₀ (Pa).
    pub cohesion: f64,
    /// Friction angle φ (degrees).
    pub friction_angle: f64,
    /// Dilatancy angle ψ (degrees); ψ = φ is associated flow, 0 no dilatancy.
    pub dilatancy_angle: f64,
    /// Cohesion hardening modulus H = dc/dē_p (Pa); 0 is perfect plasticity.
    pub hardening: f64,
    /// η: the pressure coefficient of the yield function.
    pub eta: f64,
    /// η̄: the pressure coefficient of the flow potential.
    pub eta_bar: f64,
    /// ξ: the cohesion coefficient.
    pub xi: f64,
}

/// History of a Drucker–Prager particle: [ē_p, plastic ε_zz (plane strain)].
pub type DruckerPragerHistory = PlasticHistory;

/// (η, ξ) of an angle in degrees, outer-edge match.
fn cone(angle_deg: f64) -> (f64, f64) {
    let (s, c) = angle_deg.to_radians().sin_cos();
    let d = SQRT3 * (3.0 - s);
    (6.0 * s / d, 6.0 * c / d)
}

impl DruckerPrager {
    /// A Drucker–Prager model on top of an elastic one: cohesion > 0,
    /// 0 ≤ ψ ≤ φ < 90°, H ≥ 0; plane stress is not supported.
    pub fn new(
        elastic: LinearElastic,
        cohesion: f64,
        friction_angle: f64,
        dilatancy_angle: f64,
        hardening: f64,
    ) -> Result<Self, Error> {
        if !(cohesion > 0.0 && cohesion.is_finite()) {
            return Err(Error::invalid("material.cohesion", format!("must be positive, got {cohesion}")));
        }
        if !(0.0..90.0).contains(&friction_angle) {
            return Err(Error::invalid(
                "material.friction_angle",
                format!("must lie in [0, 90) degrees, got {friction_angle}"),
            ));
        }
        if !(0.0..=friction_angle).contains(&dilatancy_angle) {
            return Err(Error::invalid(
                "material.dilatancy_angle",
                format!("must lie in [0, friction_angle = {friction_angle}] degrees, got {dilatancy_angle}"),
            ));
        }
        if !(hardening >= 0.0 && hardening.is_finite()) {
            return Err(Error::invalid("material.hardening", format!("must be non-negative, got {hardening}")));
        }
        if elastic.kind == ElasticKind::PlaneStress {
            return Err(Error::invalid(
                "material.idealisation",
                "Drucker–Prager supports the bar (1-D), plane strain (2-D) and the solid (3-D), not plane stress",
            ));
        }
        let (eta, xi) = cone(friction_angle);
        let (eta_bar, _) = cone(dilatancy_angle);
        Ok(Self { elastic, cohesion, friction_angle, dilatancy_angle, hardening, eta, eta_bar, xi })
    }

    /// Bulk modulus K = λ + 2μ/3 (Pa).
    fn bulk(&self) -> f64 {
        self.elastic.lambda + 2.0 * self.elastic.mu / 3.0
    }

    /// Current cohesion c₀ + H ē_p.
    fn cohesion_at(&self, h: &PlasticHistory) -> f64 {
        self.cohesion + self.hardening * h[0]
    }

    /// ē_p gained per unit plastic volume change at the apex: ξ/η̄ (as on
    /// the cone, where Δē_p = ξΔγ and Δε^p_v = η̄Δγ), or ξ/η without dilatancy.
    fn apex_hardening(&self) -> f64 {
        self.xi / if self.eta_bar > 0.0 { self.eta_bar } else { self.eta }
    }

    /// Uniaxial yield stresses of the bar (tension, compression), both positive.
    pub fn uniaxial_yield(&self) -> (f64, f64) {
        let c = self.xi * self.cohesion;
        (c / (1.0 / SQRT3 + self.eta / 3.0), c / (1.0 / SQRT3 - self.eta / 3.0))
    }

    /// f = √J₂ + η p − ξ c(ē_p) (≤ 0 on or inside the cone).
    pub fn yield_function<const D: usize>(&self, stress: &Matrix<D>, h: &PlasticHistory) -> f64 {
        let (j, p) = if self.elastic.kind == ElasticKind::Bar {
            (stress[(0, 0)].abs() / SQRT3, stress[(0, 0)] / 3.0)
        } else {
            let full = embed(&self.elastic, stress, h);
            let p = full.trace() / 3.0;
            ((full - Matrix3::identity() * p).norm() / std::f64::consts::SQRT_2, p)
        };
        j + self.eta * p - self.xi * self.cohesion_at(h)
    }

    /// The bar's ∂f/∂σ and ∂g/∂σ on the side of σ.
    fn bar_normals(&self, sigma: f64) -> (f64, f64) {
        let s = sigma.signum() / SQRT3;
        (s + self.eta / 3.0, s + self.eta_bar / 3.0)
    }
}

impl<const D: usize> Constitutive<D> for DruckerPrager {
    type History = DruckerPragerHistory;
    fn name(&self) -> &str {
        "drucker-prager"
    }
    #[inline]
    fn stress_rate(&self, stress: &Matrix<D>, vel_grad: &Matrix<D>, _: &PlasticHistory) -> Matrix<D> {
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
    fn project(&self, stress: &mut Matrix<D>, h: &mut PlasticHistory) {
        let f = self.yield_function(stress, h);
        if f <= 0.0 {
            return;
        }
        let (xi, hard) = (self.xi, self.hardening);
        if self.elastic.kind == ElasticKind::Bar {
            let e = self.elastic.young;
            let (a, b) = self.bar_normals(stress[(0, 0)]);
            let dg = f / (e * a * b + xi * xi * hard);
            stress[(0, 0)] -= e * b * dg;
            h[0] += xi * dg;
            return;
        }
        let (mu, k) = (self.elastic.mu, self.bulk());
        let full = embed(&self.elastic, stress, h);
        let p = full.trace() / 3.0;
        let dev = full - Matrix3::identity() * p;
        let j = dev.norm() / std::f64::consts::SQRT_2;
        let dg = f / (mu + k * self.eta * self.eta_bar + xi * xi * hard);
        let (returned, d_ep, d_ezz) = if j - mu * dg >= 0.0 {
            // The smooth cone: s shrinks radially, p moves by the dilatancy.
            let n_zz = if j > 0.0 { dev[(2, 2)] / (2.0 * j) } else { 0.0 };
            let s = dev * (1.0 - mu * dg / j) + Matrix3::identity() * (p - k * self.eta_bar * dg);
            (s, xi * dg, dg * (n_zz + self.eta_bar / 3.0))
        } else {
            // The apex: all deviatoric stress goes, and η p = ξ c(ē_p + κ Δε^p_v).
            let kappa = self.apex_hardening();
            let dv = (self.eta * p - xi * self.cohesion_at(h)) / (self.eta * k + xi * hard * kappa);
            (Matrix3::identity() * (p - k * dv), kappa * dv, dev[(2, 2)] / (2.0 * mu) + dv / 3.0)
        };
        write_back(stress, &returned);
        h[0] += d_ep;
        if D == 2 {
            h[1] += d_ezz;
        }
    }
    /// The continuum elastic–plastic tangent on the cone, loading:
    /// C − (C:∂g)⊗(∂f:C)/(μ + Kηη̄ + ξ²H); at the apex, the return of C:dε
    /// from the apex (for a pure volume increase K(1 − ηK/(ηK + ξHκ)) tr dε I,
    /// zero for perfect plasticity); Hooke's law inside the cone or unloading.
    fn tangent(&self, stress: &Matrix<D>, h: &PlasticHistory, dstrain: &Matrix<D>) -> Option<Matrix<D>> {
        let elastic = <LinearElastic as Constitutive<D>>::stress_rate(&self.elastic, stress, dstrain, &());
        if self.yield_function(stress, h) < -ON_SURFACE * self.xi * self.cohesion_at(h) {
            return Some(elastic);
        }
        let (xi, hard) = (self.xi, self.hardening);
        if self.elastic.kind == ElasticKind::Bar {
            let e = self.elastic.young;
            let (a, b) = self.bar_normals(stress[(0, 0)]);
            let load = a * e * dstrain[(0, 0)];
            let plastic = Matrix::<D>::repeat(e * b * load / (e * a * b + xi * xi * hard));
            return Some(if load > 0.0 { elastic - plastic } else { elastic });
        }
        let (mu, k) = (self.elastic.mu, self.bulk());
        let full = embed(&self.elastic, stress, h);
        let dev = full - Matrix3::identity() * (full.trace() / 3.0);
        let j = dev.norm() / std::f64::consts::SQRT_2;
        let id = Matrix::<D>::identity();
        if j <= ON_SURFACE * xi * self.cohesion_at(h) {
            // At the apex the response is positively homogeneous in dε but not
            // linear: the one-sided derivative is the return of the trial
            // increment C:dε from the apex, to the cone or to the apex again.
            let de = full_stress(dstrain, 0.0);
            let tr = de.trace();
            let st = (de - Matrix3::identity() * (tr / 3.0)) * (2.0 * mu);
            let jt = st.norm() / std::f64::consts::SQRT_2;
            let ft = jt + self.eta * k * tr;
            if ft <= 0.0 {
                return Some(elastic);
            }
            let dg = ft / (mu + k * self.eta * self.eta_bar + xi * xi * hard);
            let d = if jt - mu * dg >= 0.0 {
                st * (1.0 - mu * dg / jt) + Matrix3::identity() * (k * tr - k * self.eta_bar * dg)
            } else {
                let dv = self.eta * k * tr / (self.eta * k + xi * hard * self.apex_hardening());
                Matrix3::identity() * (k * (tr - dv))
            };
            return Some(in_plane(&d));
        }
        // n = ∂√J₂/∂σ = s/(2√J₂), in-plane part (dε has no zz part).
        let n = in_plane::<D>(&(dev / (2.0 * j)));
        let load = 2.0 * mu * ddot(&n, dstrain) + k * self.eta * dstrain.trace();
        if load <= 0.0 {
            return Some(elastic);
        }
        let flow = n * (2.0 * mu) + id * (k * self.eta_bar);
        Some(elastic - flow * (load / (mu + k * self.eta * self.eta_bar + xi * xi * hard)))
    }
    fn out_of_plane_stress(&self, stress: &Matrix<D>, h: &PlasticHistory) -> f64 {
        if D == 2 { embed(&self.elastic, stress, h)[(2, 2)] } else { 0.0 }
    }
}
