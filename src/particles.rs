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
    /// Global id: the particle's name wherever it is stored (its index when
    /// built). Every order that reaches a floating-point sum follows ids,
    /// never storage places, so storage may be permuted without changing a bit.
    id: Vec<u64>,
    /// Storage places in ascending id; empty while storage is in id order.
    by_id: Vec<u32>,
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
    /// Append one particle to storage still in id order, with the next id.
    pub(crate) fn push(&mut self, mass: f64, rest_density: f64, half_size: Vector<D>, scheme: Scheme, body: usize) {
        debug_assert!(self.by_id.is_empty(), "particles are added only as built");
        let next = self.len() as u64;
        self.mass.push(mass);
        self.rest_density.push(rest_density);
        self.half_size.push(half_size);
        self.scheme.push(scheme);
        self.body.push(body);
        self.id.push(next);
    }
    /// Global ids, by storage place.
    pub fn ids(&self) -> &[u64] {
        &self.id
    }
    /// Storage places in ascending id, or `None` when storage is in id order
    /// (as built): what a loop whose order reaches a sum walks.
    pub fn by_id(&self) -> Option<&[u32]> {
        (!self.by_id.is_empty()).then_some(&self.by_id[..])
    }
    /// Global ids, or `None` when storage is in id order (then a particle's
    /// place orders it as its id does).
    pub fn permuted_ids(&self) -> Option<&[u64]> {
        (!self.by_id.is_empty()).then_some(&self.id[..])
    }
    /// Storage places in ascending id.
    pub fn in_id_order(&self) -> impl Iterator<Item = usize> + '_ {
        let n = if self.by_id.is_empty() { self.len() } else { 0 };
        self.by_id.iter().map(|&p| p as usize).chain(0..n)
    }
    /// Reorder storage: the particle at place `order[k]` moves to place k
    /// (`order` must be a permutation; [`crate::sim::Simulation::permute`]
    /// checks it and moves every other per-particle field with it).
    pub(crate) fn permute(&mut self, order: &[usize]) {
        permute(&mut self.mass, order);
        permute(&mut self.rest_density, order);
        permute(&mut self.half_size, order);
        permute(&mut self.scheme, order);
        permute(&mut self.body, order);
        permute(&mut self.id, order);
        let mut places: Vec<u32> = (0..self.len() as u32).collect();
        places.sort_unstable_by_key(|&p| self.id[p as usize]);
        let identity = places.iter().enumerate().all(|(k, &p)| k == p as usize);
        self.by_id = if identity { Vec::new() } else { places };
    }
}

/// Numbers laid out particle by particle, the same count for each (a
/// checkpoint's layout), reordered as [`permute`] reorders particles; `None`
/// if the count does not divide evenly.
pub(crate) fn permute_blocks(v: &[f64], order: &[usize]) -> Option<Vec<f64>> {
    let n = order.len();
    if v.is_empty() || n == 0 {
        return Some(v.to_vec());
    }
    if !v.len().is_multiple_of(n) {
        return None;
    }
    let k = v.len() / n;
    Some(order.iter().flat_map(|&p| v[k * p..k * (p + 1)].iter().copied()).collect())
}

/// `v[k] = old v[order[k]]` for every k.
pub(crate) fn permute<T: Clone>(v: &mut Vec<T>, order: &[usize]) {
    if v.is_empty() {
        return;
    }
    debug_assert_eq!(v.len(), order.len());
    *v = order.iter().map(|&p| v[p].clone()).collect();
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
