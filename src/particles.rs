//! Particle data that does not change in time, the scheme that advances each
//! particle, and the regions that assign schemes by position.
//!
//! The time-varying fields live in [`crate::state::State`], so an integrator can
//! hold copies of them without copying masses and flags.

use crate::math::Vector;

/// Which discretisation advances a particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// Smoothed particle hydrodynamics: rates from neighbour sums.
    Sph,
    /// Material point method: rates from the background grid.
    Mpm,
}

impl Scheme {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Sph => "sph",
            Scheme::Mpm => "mpm",
        }
    }
}

/// Static per-particle data, structure of arrays.
#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    /// Mass (kg) (fixed).
    pub mass: Vec<f64>,
    /// Density at rest (kg/m³); rest volume = mass / rest density.
    pub rest_density: Vec<f64>,
    /// GIMP half-size along each axis (m) (fixed: uGIMP).
    pub half_size: Vec<Vector<D>>,
    /// Scheme that advances the particle.
    pub scheme: Vec<Scheme>,
    /// Index of the body (and so the material) the particle belongs to.
    pub body: Vec<usize>,
}

impl<const D: usize> Particles<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.mass.len()
    }
    /// True if empty.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }
    /// Rest volume (m³).
    pub fn rest_volume(&self, p: usize) -> f64 {
        self.mass[p] / self.rest_density[p]
    }
    /// Number of particles advanced by a scheme.
    pub fn count(&self, s: Scheme) -> usize {
        self.scheme.iter().filter(|&&x| x == s).count()
    }
}

/// A region of space: something that says whether it contains a point.
pub trait Region<const D: usize>: Send + Sync {
    /// True if `x` is inside.
    fn contains(&self, x: &Vector<D>) -> bool;
}

/// An axis-aligned box `lo ≤ x < hi` (half-open, so that neighbouring boxes tile space).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb<const D: usize> {
    /// Lower corner.
    pub lo: Vector<D>,
    /// Upper corner.
    pub hi: Vector<D>,
}

impl<const D: usize> Region<D> for Aabb<D> {
    fn contains(&self, x: &Vector<D>) -> bool {
        (0..D).all(|d| x[d] >= self.lo[d] && x[d] < self.hi[d])
    }
}

/// A ball (disc in 2-D, interval in 1-D) `|x − c| < r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball<const D: usize> {
    /// Centre.
    pub centre: Vector<D>,
    /// Radius.
    pub radius: f64,
}

impl<const D: usize> Region<D> for Ball<D> {
    fn contains(&self, x: &Vector<D>) -> bool {
        (x - self.centre).norm() < self.radius
    }
}

/// Points of a regular lattice with spacing `dp` filling the box `[lo, hi]`,
/// each at the centre of its `dp^D` cell, first axis fastest.
pub fn lattice<const D: usize>(lo: Vector<D>, hi: Vector<D>, dp: f64) -> Vec<Vector<D>> {
    let mut counts = [0usize; D];
    for d in 0..D {
        counts[d] = ((hi[d] - lo[d]) / dp + 1e-9).floor() as usize;
    }
    let total: usize = counts.iter().product();
    let mut out = Vec::with_capacity(total);
    for k in 0..total {
        let mut rem = k;
        let mut x = lo;
        for d in 0..D {
            x[d] += (rem % counts[d]) as f64 * dp + 0.5 * dp;
            rem /= counts[d];
        }
        out.push(x);
    }
    out
}
