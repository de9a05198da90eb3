//! Boundary conditions on particles: tractions, prescribed layer stress and
//! prescribed velocity, each with a smooth ramp in time.
//!
//! Nodal velocity conditions live with the grid ([`crate::mpm::NodeVelocity`]).

use crate::math::{Matrix, Vector};

/// A time factor that rises smoothly from 0 to 1 over `duration` (half-cosine),
/// holds at 1, and, if `release` is finite, falls back to 0 the same way from
/// t = `release` on (a pulse). A zero duration is a step.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ramp {
    /// Rise (and fall) time (s).
    pub duration: f64,
    /// Time at which the fall starts (s); infinite for a ramp that holds.
    pub release: f64,
}

impl Ramp {
    /// A ramp of the given rise time that then holds.
    pub fn over(duration: f64) -> Self {
        Self { duration, release: f64::INFINITY }
    }
    /// A pulse: rise over `duration`, hold for `hold`, fall over `duration`.
    pub fn pulse(duration: f64, hold: f64) -> Self {
        Self { duration, release: duration + hold }
    }
    fn rise(&self, t: f64) -> (f64, f64) {
        if t >= self.duration {
            (1.0, 0.0)
        } else if t <= 0.0 {
            (0.0, 0.0)
        } else {
            let w = std::f64::consts::PI / self.duration;
            (0.5 * (1.0 - (w * t).cos()), 0.5 * w * (w * t).sin())
        }
    }
    /// Factor at time t, in [0, 1].
    pub fn value(&self, t: f64) -> f64 {
        if t > self.release { 1.0 - self.rise(t - self.release).0 } else { self.rise(t).0 }
    }
    /// Time derivative of the factor.
    pub fn rate(&self, t: f64) -> f64 {
        if t > self.release { -self.rise(t - self.release).1 } else { self.rise(t).1 }
    }
}

/// A surface traction t = σₙ·n applied through the outer face of the listed
/// particles, as an external force t·A_p (eq. 3.5): directly on SPH particles,
/// through the nodes at the face point x_p + l_p n on material points.
#[derive(Clone, Debug, PartialEq)]
pub struct Traction<const D: usize> {
    /// Loaded particles (the outermost layer).
    pub particles: Vec<usize>,
    /// Outward unit normal, along a coordinate axis.
    pub normal: Vector<D>,
    /// Normal stress σₙₙ at full load (Pa), tension positive (negative pushes in).
    pub normal_stress: f64,
    /// Shear stress at full load (Pa): the traction along the face, normal to `normal`.
    pub shear: Vector<D>,
    /// Time factor.
    pub ramp: Ramp,
}

impl<const D: usize> Traction<D> {
    /// The axis the normal points along.
    pub fn axis(&self) -> usize {
        self.normal.iamax()
    }
    /// Traction vector at time t.
    pub fn traction(&self, t: f64) -> Vector<D> {
        (self.normal * self.normal_stress + self.shear) * self.ramp.value(t)
    }
}

/// The paper's loading: stress prescribed on named particle layers (their
/// stress is not integrated from the material law). Alone it leaves a free end
/// unbalanced, so it is meant to be paired with a [`Traction`] on the outer face.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerStress<const D: usize> {
    /// Particles whose stress is prescribed.
    pub particles: Vec<usize>,
    /// Stress at full load (Pa).
    pub stress: Matrix<D>,
    /// Time factor.
    pub ramp: Ramp,
}

/// Prescribed particle velocity (e.g. the ends of an SPH bar held at rest, or
/// the pulled layers of the plate with a hole).
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleVelocity<const D: usize> {
    /// Particles whose velocity is prescribed.
    pub particles: Vec<usize>,
    /// Velocity at full ramp (m/s).
    pub velocity: Vector<D>,
    /// Time factor.
    pub ramp: Ramp,
    /// The components prescribed (0-based axes); the others stay free (a
    /// sliding grip holds one axis and lets the other slide).
    pub axes: Vec<usize>,
}

/// A viscous (Lysmer–Kuhlemeyer) boundary: the outer face of the listed
/// particles carries the traction of dashpots matched to the material,
/// t = −Zₙ (v·n) n − Zₛ (v − (v·n) n), with Zₙ = ρ c_p and Zₛ = ρ c_s its
/// impedances to dilatational and shear waves. That is the traction an
/// unbounded body beyond the face would exert on a plane wave leaving
/// through it, so such a wave leaves without reflection at normal
/// incidence (and with little at other angles): the face of a truncated
/// domain acts as a far field. It acts like a [`Traction`], through the
/// face's nodes on material points, directly on SPH particles.
#[derive(Clone, Debug, PartialEq)]
pub struct ViscousBoundary<const D: usize> {
    /// The particles of the boundary face (the outermost layer).
    pub particles: Vec<usize>,
    /// Outward unit normal, along a coordinate axis.
    pub normal: Vector<D>,
    /// Per listed particle, (Zₙ, Zₛ) in Pa·s/m.
    pub impedance: Vec<(f64, f64)>,
}

impl<const D: usize> ViscousBoundary<D> {
    /// The axis the normal points along.
    pub fn axis(&self) -> usize {
        self.normal.iamax()
    }
    /// The traction on the face of listed particle `i` moving at `v`.
    #[inline]
    pub fn traction(&self, i: usize, v: &Vector<D>) -> Vector<D> {
        let (zn, zs) = self.impedance[i];
        let vn = self.normal * self.normal.dot(v);
        -(vn * zn + (v - vn) * zs)
    }
}

/// All particle boundary conditions of a simulation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleBcs<const D: usize> {
    /// Surface tractions.
    pub tractions: Vec<Traction<D>>,
    /// Prescribed layer stresses.
    pub layer_stress: Vec<LayerStress<D>>,
    /// Prescribed particle velocities.
    pub velocity: Vec<ParticleVelocity<D>>,
    /// Viscous boundaries.
    pub viscous: Vec<ViscousBoundary<D>>,
}

impl<const D: usize> ParticleBcs<D> {
    /// Move every listed particle p to `place[p]` and put each list in
    /// ascending `id` (the order of the sums over it: a face's loads reach
    /// shared nodes in list order).
    pub(crate) fn rename(&mut self, place: &[usize], id: &[u64]) {
        let sorted = |list: &mut Vec<usize>| {
            for p in list.iter_mut() {
                *p = place[*p];
            }
            list.sort_by_key(|&p| id[p]);
        };
        self.tractions.iter_mut().for_each(|t| sorted(&mut t.particles));
        self.layer_stress.iter_mut().for_each(|l| sorted(&mut l.particles));
        self.velocity.iter_mut().for_each(|v| sorted(&mut v.particles));
        for vb in &mut self.viscous {
            let mut pairs: Vec<(usize, (f64, f64))> =
                vb.particles.iter().map(|&p| place[p]).zip(vb.impedance.iter().copied()).collect();
            pairs.sort_by_key(|&(p, _)| id[p]);
            (vb.particles, vb.impedance) = pairs.into_iter().unzip();
        }
    }
}
