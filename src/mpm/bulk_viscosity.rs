//! Artificial bulk viscosity of material points, against the ringing of a
//! shock front on the grid (von Neumann & Richtmyer 1950, with Landshoff's
//! linear term; Wilkins 1980; physics reference §13.4).
//!
//! A front steeper than the grid can carry leaves a train of the grid's
//! shortest waves behind it, which no physical dissipation removes. On
//! compression only (tr D < 0) a pressure
//!
//! q = ρ ℓ (C₂ ℓ (tr D)² − C₁ c tr D)
//!
//! is added to a point's pressure where the grid's forces are formed, with ℓ
//! the cell width and c the point's dilatational wave speed. The linear term
//! is a viscosity ρ C₁ c ℓ that damps the grid's shortest waves in a few
//! periods and leaves waves many cells long almost untouched; the quadratic
//! term spreads a strong shock over a few cells whatever its strength. It
//! is a force only: the stress the material stores is not changed, so the
//! pressure vanishes as soon as the compression stops. SPH particles have
//! their own artificial viscosity ([`crate::sph::ArtificialViscosity`]).

use crate::math::Matrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Coefficients of the bulk viscosity of material points (dimensionless).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BulkViscosity {
    /// Linear coefficient C₁ (of ρ c ℓ |tr D|).
    #[serde(default = "BulkViscosity::default_linear")]
    pub linear: f64,
    /// Quadratic coefficient C₂ (of ρ ℓ² (tr D)²).
    #[serde(default = "BulkViscosity::default_quadratic")]
    pub quadratic: f64,
}

impl BulkViscosity {
    fn default_linear() -> f64 {
        0.5
    }
    fn default_quadratic() -> f64 {
        1.5
    }

    /// The pressure q (Pa) of a point of density `rho`, wave speed `c` and
    /// volumetric strain rate `tr_d`, on a grid of cell `l`.
    #[inline]
    pub fn pressure(&self, rho: f64, c: f64, l: f64, tr_d: f64) -> f64 {
        if tr_d >= 0.0 { 0.0 } else { rho * l * (self.quadratic * l * tr_d * tr_d - self.linear * c * tr_d) }
    }

    /// Vₚ qₚ of every particle whose grid share `share[p]` is positive,
    /// times that share (zero for the others): the input of
    /// [`super::route_pressure`].
    pub fn pressure_volumes<const D: usize>(&self, l: f64, fields: &PointFields<'_, D>, out: &mut [f64]) {
        let f = fields;
        out.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, pv)| {
            let s = f.share[p];
            *pv = if s > 0.0 {
                s * f.volume[p] * self.pressure(f.density[p], f.wave[p], l, f.vel_grad[p].trace())
            } else {
                0.0
            };
        });
    }

    /// Check the coefficients: finite, not negative, not both zero; `path`
    /// names them in the error.
    pub fn check(&self, path: &str) -> Result<(), crate::error::Error> {
        for (name, v) in [("linear", self.linear), ("quadratic", self.quadratic)] {
            if !(v >= 0.0) || !v.is_finite() {
                return Err(crate::error::Error::invalid(
                    format!("{path}.{name}"),
                    format!("must be a finite number ≥ 0 (got {v})"),
                ));
            }
        }
        if self.linear == 0.0 && self.quadratic == 0.0 {
            return Err(crate::error::Error::invalid(path, "both coefficients are zero: leave the effect out instead"));
        }
        Ok(())
    }
}

impl Default for BulkViscosity {
    fn default() -> Self {
        Self { linear: Self::default_linear(), quadratic: Self::default_quadratic() }
    }
}

/// What [`BulkViscosity::pressure_volumes`] reads of each particle.
pub struct PointFields<'a, const D: usize> {
    /// Velocity gradients.
    pub vel_grad: &'a [Matrix<D>],
    /// Densities.
    pub density: &'a [f64],
    /// Dilatational wave speeds.
    pub wave: &'a [f64],
    /// Volumes.
    pub volume: &'a [f64],
    /// Share of each particle's stress carried by the grid.
    pub share: &'a [f64],
}
