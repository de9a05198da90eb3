//! Constitutive models in rate form.
//!
//! A model maps the velocity gradient L = ∇v (and the current stress and its own
//! history variables) to a Cauchy stress rate. Any crate can implement
//! [`Constitutive`]; the solver wraps each body's model in a [`Body`], which
//! stores the model's history for that body's particles and is called once per
//! body and stage (never through a virtual call per particle).

mod drucker_prager;
pub mod harness;
mod j2;
mod jaumann;
mod linear_elastic;
mod plastic;

pub use drucker_prager::{DruckerPrager, DruckerPragerHistory};
pub use j2::{J2History, J2Plastic};
pub use jaumann::Jaumann;
pub use linear_elastic::{ElasticKind, LinearElastic};
pub use plastic::PlasticHistory;

use crate::math::{Matrix, sym};
use rayon::prelude::*;

/// A material law in rate form.
pub trait Constitutive<const D: usize>: Send + Sync + 'static {
    /// Per-particle history variables (plastic strain, damage, ...); `()` for elasticity.
    type History: History;
    /// Name used in logs and result files.
    fn name(&self) -> &str;
    /// Cauchy stress rate σ̇ from the stress, the velocity gradient L (Lᵢⱼ = ∂vᵢ/∂xⱼ)
    /// and the history.
    fn stress_rate(&self, stress: &Matrix<D>, vel_grad: &Matrix<D>, history: &Self::History) -> Matrix<D>;
    /// Speed of the fastest (dilatational) wave at this density, for the time step
    /// and for artificial viscosity (m/s).
    fn wave_speed(&self, density: f64) -> f64;
    /// Speed of shear waves at this density (m/s), for boundaries that
    /// absorb them ([`crate::bc::ViscousBoundary`]); None if the law does not
    /// say (the default).
    fn shear_wave_speed(&self, _density: f64) -> Option<f64> {
        None
    }
    /// Return mapping after a completed step; elastic models keep this default.
    #[inline]
    fn project(&self, _stress: &mut Matrix<D>, _history: &mut Self::History) {}
    /// The tangent stiffness applied to a strain increment: the stress
    /// change dσ = C : dε that a small strain increment `dstrain` (symmetric)
    /// makes from this state through one step, return mapping included. A
    /// plastic law on its yield surface gives its elastic–plastic tangent for
    /// loading. `None` (the default) when the law does not provide one;
    /// [`harness::tangent_error`] checks it against finite differences.
    #[inline]
    fn tangent(&self, _stress: &Matrix<D>, _history: &Self::History, _dstrain: &Matrix<D>) -> Option<Matrix<D>> {
        None
    }
    /// Normal stress out of the modelled plane (2-D plane strain), for von Mises;
    /// zero by default (plane stress, 1-D, 3-D).
    #[inline]
    fn out_of_plane_stress(&self, _stress: &Matrix<D>, _history: &Self::History) -> f64 {
        0.0
    }
}

/// Per-particle history variables of a material: plain numbers a checkpoint
/// stores and restores exactly. Implemented for `()`, `f64` and `[f64; N]`;
/// a model with named variables implements it for its own struct.
pub trait History: Copy + Default + Send + Sync {
    /// Numbers per particle.
    const LEN: usize;
    /// Write the variables into `out` (length [`History::LEN`]).
    fn save(&self, out: &mut [f64]);
    /// Read them back from what [`History::save`] wrote.
    fn load(saved: &[f64]) -> Self;
}

impl History for () {
    const LEN: usize = 0;
    fn save(&self, _: &mut [f64]) {}
    fn load(_: &[f64]) -> Self {}
}

impl History for f64 {
    const LEN: usize = 1;
    fn save(&self, out: &mut [f64]) {
        out[0] = *self;
    }
    fn load(saved: &[f64]) -> Self {
        saved[0]
    }
}

impl<const N: usize> History for [f64; N]
where
    [f64; N]: Default,
{
    const LEN: usize = N;
    fn save(&self, out: &mut [f64]) {
        out.copy_from_slice(self);
    }
    fn load(saved: &[f64]) -> Self {
        let mut a = [0.0; N];
        a.copy_from_slice(saved);
        a
    }
}

/// The object-safe face of one body's material: batch calls over that body's
/// contiguous particle range.
pub trait MaterialBatch<const D: usize>: Send + Sync {
    /// Name of the model.
    fn name(&self) -> &str;
    /// Stress rates for the body's particles (`out` has the body's length).
    fn stress_rates(&self, stress: &[Matrix<D>], vel_grad: &[Matrix<D>], out: &mut [Matrix<D>]);
    /// Wave speeds of the body's particles at their densities (`out` has the
    /// body's length): one call per body, the law's own function inside.
    fn wave_speeds(&self, density: &[f64], out: &mut [f64]);
    /// The law's dilatational and shear wave speeds at `density`
    /// ([`Constitutive::wave_speed`], [`Constitutive::shear_wave_speed`]).
    fn wave_speed_pair(&self, density: f64) -> (f64, Option<f64>);
    /// Return mapping after a step.
    fn project(&mut self, stress: &mut [Matrix<D>]);
    /// Out-of-plane normal stress of the body's particles.
    fn out_of_plane_stress(&self, stress: &[Matrix<D>], out: &mut [f64]);
    /// The history variables of every particle, flattened (for checkpoints).
    fn save_history(&self) -> Vec<f64>;
    /// Restore what [`MaterialBatch::save_history`] returned; refused if the
    /// length does not match this body.
    fn load_history(&mut self, saved: &[f64]) -> Result<(), crate::error::Error>;
    /// The body's particles were reordered: the one at place `order[k]` of
    /// the body (counted from its first) is now at k.
    fn permute(&mut self, order: &[usize]);
}

/// A model plus the history of the particles it governs.
pub struct Body<M: Constitutive<D>, const D: usize> {
    /// The material law.
    pub model: M,
    /// History variables, one per particle of the body.
    pub history: Vec<M::History>,
}

impl<M: Constitutive<D>, const D: usize> Body<M, D> {
    /// A body of `n` particles with default history.
    pub fn new(model: M, n: usize) -> Self {
        Self { model, history: vec![M::History::default(); n] }
    }
}

impl<M: Constitutive<D>, const D: usize> MaterialBatch<D> for Body<M, D> {
    fn name(&self) -> &str {
        self.model.name()
    }
    fn stress_rates(&self, stress: &[Matrix<D>], vel_grad: &[Matrix<D>], out: &mut [Matrix<D>]) {
        out.par_iter_mut()
            .zip(stress.par_iter().zip(vel_grad.par_iter().zip(self.history.par_iter())))
            .with_min_len(crate::PAR_MIN_LEN)
            .for_each(|(o, (s, (l, h)))| *o = self.model.stress_rate(s, l, h));
    }
    fn wave_speeds(&self, density: &[f64], out: &mut [f64]) {
        out.par_iter_mut()
            .zip(density.par_iter())
            .with_min_len(crate::PAR_MIN_LEN)
            .for_each(|(c, &rho)| *c = self.model.wave_speed(rho));
    }
    fn wave_speed_pair(&self, density: f64) -> (f64, Option<f64>) {
        (self.model.wave_speed(density), self.model.shear_wave_speed(density))
    }
    fn project(&mut self, stress: &mut [Matrix<D>]) {
        let model = &self.model;
        stress
            .par_iter_mut()
            .zip(self.history.par_iter_mut())
            .with_min_len(crate::PAR_MIN_LEN)
            .for_each(|(s, h)| model.project(s, h));
    }
    fn out_of_plane_stress(&self, stress: &[Matrix<D>], out: &mut [f64]) {
        for ((o, s), h) in out.iter_mut().zip(stress).zip(&self.history) {
            *o = self.model.out_of_plane_stress(s, h);
        }
    }
    fn save_history(&self) -> Vec<f64> {
        let mut out = vec![0.0; M::History::LEN * self.history.len()];
        if M::History::LEN > 0 {
            for (h, o) in self.history.iter().zip(out.chunks_exact_mut(M::History::LEN)) {
                h.save(o);
            }
        }
        out
    }
    fn permute(&mut self, order: &[usize]) {
        crate::particles::permute(&mut self.history, order);
    }
    fn load_history(&mut self, saved: &[f64]) -> Result<(), crate::error::Error> {
        let want = M::History::LEN * self.history.len();
        if saved.len() != want {
            return Err(crate::error::Error::invalid(
                format!("material `{}` history", self.model.name()),
                format!("{} numbers saved, {want} expected", saved.len()),
            ));
        }
        if M::History::LEN > 0 {
            for (h, s) in self.history.iter_mut().zip(saved.chunks_exact(M::History::LEN)) {
                *h = M::History::load(s);
            }
        }
        Ok(())
    }
}

/// Strain rate ε̇ = sym(L), shared by the SPH and MPM paths.
#[inline]
pub fn strain_rate<const D: usize>(vel_grad: &Matrix<D>) -> Matrix<D> {
    sym(vel_grad)
}
