//! What an integrator advances (`State`) and its time derivative (`Rates`).
//!
//! Every particle carries the full state whatever scheme advances it: that is
//! what makes the coupling "only a choice of update scheme". The layout is a
//! structure of arrays, one `Vec` per field, in particle order.

use crate::math::{Matrix, Vector};
use rayon::prelude::*;

/// The time-varying particle fields.
#[derive(Debug, Default, PartialEq)]
pub struct State<const D: usize> {
    /// Position (m).
    pub x: Vec<Vector<D>>,
    /// Velocity (m/s).
    pub v: Vec<Vector<D>>,
    /// Density (kg/m³); the volume is mass / density.
    pub density: Vec<f64>,
    /// Cauchy stress (Pa), tension positive.
    pub stress: Vec<Matrix<D>>,
    /// Small strain (-), the time integral of the strain rate.
    pub strain: Vec<Matrix<D>>,
    /// Stress work done on the particle, ∫ V σ : ε̇ dt (J): the internal energy
    /// that matches the constitutive update exactly, whatever the material.
    pub work: Vec<f64>,
    /// The affine velocity moment Bₚ = Σᵢ Sᵢₚ vᵢ (xᵢ − xₚ)ᵀ of each particle
    /// under the affine transfer ([`crate::mpm::affine`]), zero for the
    /// particles it does not move; empty without that transfer.
    pub affine: Vec<Matrix<D>>,
}

// By hand, for `clone_from`: the derived one would allocate a whole new
// state, and the integrators and the step's backup copy a state every step.
impl<const D: usize> Clone for State<D> {
    fn clone(&self) -> Self {
        Self {
            x: self.x.clone(),
            v: self.v.clone(),
            density: self.density.clone(),
            stress: self.stress.clone(),
            strain: self.strain.clone(),
            work: self.work.clone(),
            affine: self.affine.clone(),
        }
    }
    fn clone_from(&mut self, o: &Self) {
        copy(&mut self.x, &o.x);
        copy(&mut self.v, &o.v);
        copy(&mut self.density, &o.density);
        copy(&mut self.stress, &o.stress);
        copy(&mut self.strain, &o.strain);
        copy(&mut self.work, &o.work);
        copy(&mut self.affine, &o.affine);
    }
}

/// Time derivatives of every [`State`] field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rates<const D: usize> {
    /// dx/dt: the velocity that moves the particle (see [`crate::mpm`]).
    pub x: Vec<Vector<D>>,
    /// dv/dt.
    pub v: Vec<Vector<D>>,
    /// dρ/dt.
    pub density: Vec<f64>,
    /// dσ/dt.
    pub stress: Vec<Matrix<D>>,
    /// dε/dt (the strain rate).
    pub strain: Vec<Matrix<D>>,
    /// d(work)/dt = V σ : ε̇.
    pub work: Vec<f64>,
    /// dB/dt, as long as [`State::affine`] (empty without the affine transfer).
    pub affine: Vec<Matrix<D>>,
}

impl<const D: usize> State<D> {
    /// A state of `n` particles at rest at the origin (no affine moments).
    pub fn zeros(n: usize) -> Self {
        Self {
            x: vec![Vector::zeros(); n],
            v: vec![Vector::zeros(); n],
            density: vec![0.0; n],
            stress: vec![Matrix::zeros(); n],
            strain: vec![Matrix::zeros(); n],
            work: vec![0.0; n],
            affine: Vec::new(),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Reorder: the particle at place `order[k]` moves to place k.
    pub(crate) fn permute(&mut self, order: &[usize]) {
        use crate::particles::permute;
        permute(&mut self.x, order);
        permute(&mut self.v, order);
        permute(&mut self.density, order);
        permute(&mut self.stress, order);
        permute(&mut self.strain, order);
        permute(&mut self.work, order);
        permute(&mut self.affine, order);
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// `self = base + a·r` for every field.
    pub fn set_axpy(&mut self, base: &State<D>, a: f64, r: &Rates<D>) {
        self.set_drift(base, a, r);
        lincomb(&mut self.v, &base.v, a, &r.v);
    }

    /// `self = base + a·r` for every field except the velocity (the drift of a
    /// kick–drift–kick step).
    pub fn set_drift(&mut self, base: &State<D>, a: f64, r: &Rates<D>) {
        self.fit(base.len(), base.affine.len());
        lincomb(&mut self.x, &base.x, a, &r.x);
        lincomb(&mut self.density, &base.density, a, &r.density);
        lincomb(&mut self.stress, &base.stress, a, &r.stress);
        lincomb(&mut self.strain, &base.strain, a, &r.strain);
        lincomb(&mut self.work, &base.work, a, &r.work);
        lincomb(&mut self.affine, &base.affine, a, &r.affine);
    }

    /// Give every field `n` entries (kept if it has them already) and the
    /// affine moments `affine`, so that the element-wise writes reach every
    /// particle.
    fn fit(&mut self, n: usize, affine: usize) {
        if self.affine.len() != affine {
            self.affine.resize(affine, Matrix::zeros());
        }
        if self.len() == n && self.v.len() == n && self.density.len() == n && self.work.len() == n {
            return;
        }
        self.x.resize(n, Vector::zeros());
        self.v.resize(n, Vector::zeros());
        self.density.resize(n, 0.0);
        self.stress.resize(n, Matrix::zeros());
        self.strain.resize(n, Matrix::zeros());
        self.work.resize(n, 0.0);
    }

    /// `v += a·r.v`, in place (a kick).
    pub fn add_kick(&mut self, a: f64, r: &Rates<D>) {
        axpy(&mut self.v, a, &r.v);
    }

    /// `self += a·r` for every field except the velocity, in place.
    pub fn add_drift(&mut self, a: f64, r: &Rates<D>) {
        axpy(&mut self.x, a, &r.x);
        axpy(&mut self.density, a, &r.density);
        axpy(&mut self.stress, a, &r.stress);
        axpy(&mut self.strain, a, &r.strain);
        axpy(&mut self.work, a, &r.work);
        axpy(&mut self.affine, a, &r.affine);
    }

    /// `self = (a + b) / 2` for every field except the velocity, which is taken from `v`.
    pub fn set_midpoint(&mut self, a: &State<D>, b: &State<D>, v: &[Vector<D>]) {
        for (o, (p, q)) in self.x.iter_mut().zip(a.x.iter().zip(&b.x)) {
            *o = (p + q) * 0.5;
        }
        for (o, (p, q)) in self.density.iter_mut().zip(a.density.iter().zip(&b.density)) {
            *o = 0.5 * (p + q);
        }
        for (o, (p, q)) in self.stress.iter_mut().zip(a.stress.iter().zip(&b.stress)) {
            *o = (p + q) * 0.5;
        }
        for (o, (p, q)) in self.strain.iter_mut().zip(a.strain.iter().zip(&b.strain)) {
            *o = (p + q) * 0.5;
        }
        for (o, (p, q)) in self.work.iter_mut().zip(a.work.iter().zip(&b.work)) {
            *o = 0.5 * (p + q);
        }
        for (o, (p, q)) in self.affine.iter_mut().zip(a.affine.iter().zip(&b.affine)) {
            *o = (p + q) * 0.5;
        }
        self.v.copy_from_slice(v);
    }

    /// The first non-finite value, as `(particle, field)`.
    pub fn first_non_finite(&self) -> Option<(usize, &'static str)> {
        // Every step asks, and almost always the answer is none: a pass with
        // no branch per value settles that (c·0 is 0 for finite c and NaN
        // otherwise, so one NaN makes the sum NaN), and only a state that
        // fails it is searched particle by particle.
        let zeros = |c: &[f64]| c.iter().fold(0.0, |a, c| a + c * 0.0);
        let (sum, rho_min) = (0..self.len())
            .into_par_iter()
            .with_min_len(crate::PAR_MIN_LEN)
            .fold(
                || (0.0, f64::INFINITY),
                |(sum, rho), p| {
                    let s = zeros(self.x[p].as_slice())
                        + zeros(self.v[p].as_slice())
                        + zeros(self.stress[p].as_slice())
                        + zeros(self.strain[p].as_slice())
                        + (self.density[p] + self.work[p]) * 0.0
                        + self.affine.get(p).map_or(0.0, |b| zeros(b.as_slice()));
                    (sum + s, rho.min(self.density[p]))
                },
            )
            .reduce(|| (0.0, f64::INFINITY), |a, b| (a.0 + b.0, a.1.min(b.1)));
        if sum == 0.0 && rho_min > 0.0 {
            return None;
        }
        self.locate_non_finite()
    }

    /// [`State::first_non_finite`]'s search.
    fn locate_non_finite(&self) -> Option<(usize, &'static str)> {
        // The lowest such particle whatever the threads (`find_first`).
        (0..self.len())
            .into_par_iter()
            .with_min_len(crate::PAR_MIN_LEN)
            .find_map_first(|p| self.non_finite_field(p).map(|f| (p, f)))
    }

    /// The first field of particle `p` that is not finite (or a density
    /// that is not positive).
    pub(crate) fn non_finite_field(&self, p: usize) -> Option<&'static str> {
        let bad = |p: usize| -> Option<&'static str> {
            if !self.x[p].iter().all(|c| c.is_finite()) {
                Some("position")
            } else if !self.v[p].iter().all(|c| c.is_finite()) {
                Some("velocity")
            } else if !(self.density[p].is_finite() && self.density[p] > 0.0) {
                Some("density")
            } else if !self.stress[p].iter().all(|c| c.is_finite()) {
                Some("stress")
            } else if !self.strain[p].iter().all(|c| c.is_finite()) {
                Some("strain")
            } else if !self.work[p].is_finite() {
                Some("work")
            } else if !self.affine.get(p).is_none_or(|b| b.iter().all(|c| c.is_finite())) {
                Some("affine velocity moment")
            } else {
                None
            }
        };
        bad(p)
    }
}

impl<const D: usize> Rates<D> {
    /// Zero rates for `n` particles.
    pub fn zeros(n: usize) -> Self {
        Self {
            x: vec![Vector::zeros(); n],
            v: vec![Vector::zeros(); n],
            density: vec![0.0; n],
            stress: vec![Matrix::zeros(); n],
            strain: vec![Matrix::zeros(); n],
            work: vec![0.0; n],
            affine: Vec::new(),
        }
    }

    /// `self += a·other` for every field (for integrators that combine
    /// several stages, as Runge–Kutta methods do).
    pub fn add_scaled(&mut self, a: f64, other: &Rates<D>) {
        axpy(&mut self.x, a, &other.x);
        axpy(&mut self.v, a, &other.v);
        axpy(&mut self.density, a, &other.density);
        axpy(&mut self.stress, a, &other.stress);
        axpy(&mut self.strain, a, &other.strain);
        axpy(&mut self.work, a, &other.work);
        axpy(&mut self.affine, a, &other.affine);
    }
}

// Element-wise, so in parallel with the same bits on any thread count.

/// `o += a·r`, element-wise.
fn axpy<T>(o: &mut [T], a: f64, r: &[T])
where
    T: Copy + Send + Sync + std::ops::AddAssign + std::ops::Mul<f64, Output = T>,
{
    o.par_iter_mut().zip(r.par_iter()).with_min_len(crate::PAR_MIN_LEN).for_each(|(o, r)| *o += *r * a);
}

/// `o = b + a·r`, element-wise.
fn lincomb<T>(o: &mut [T], b: &[T], a: f64, r: &[T])
where
    T: Copy + Send + Sync + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
{
    o.par_iter_mut()
        .zip(b.par_iter().zip(r.par_iter()))
        .with_min_len(crate::PAR_MIN_LEN)
        .for_each(|(o, (b, r))| *o = *b + *r * a);
}

/// `o = src`, reusing `o`'s buffer (allocating only if the length changes).
fn copy<T: Copy + Send + Sync>(o: &mut Vec<T>, src: &[T]) {
    if o.len() != src.len() {
        o.clear();
        o.extend_from_slice(src);
        return;
    }
    const CHUNK: usize = 1 << 14;
    o.par_chunks_mut(CHUNK).zip(src.par_chunks(CHUNK)).for_each(|(o, s)| o.copy_from_slice(s));
}
