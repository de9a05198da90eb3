//! Nodal velocities: the rule a pass through the grid calls after P2G, and
//! whose adjoint it uses on the way back.
//!
//! A rule turns the nodal sums (mass, momentum, force) into each node's
//! velocity vᵢ and acceleration, and says with what weight node i's
//! acceleration reaches particle p. G2P ([`super::g2p`]) and forces routed
//! through the grid ([`super::route`]) read it through [`NodalVelocities`],
//! so the pass is written once for every rule, and the rule never calls back
//! into the pass. MPM's usual rule is the mass-weighted mean
//! ([`MassWeighted`]); the least-squares fit ([`super::least_squares`]) is
//! the other one built in.

use super::{G2pOutput, GridState, NodeVelocity, RouteWork};
use crate::grid::Grid;
use crate::math::Vector;
use crate::shape::Stencil;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How the grid forms nodal velocities from the particles' velocities (a
/// scene's `numerics.nodal_velocity`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NodalRule {
    /// vᵢ = Σ m S v / Σ m S, MPM's usual rule ([`MassWeighted`]).
    #[default]
    MassWeighted,
    /// The value at the node of the weighted least-squares linear fit
    /// ([`super::LeastSquares`]): exact for linear fields at free surfaces too.
    LeastSquares,
}

impl NodalRule {
    /// The rule's name, as a run reports it.
    pub fn name(self) -> &'static str {
        match self {
            NodalRule::MassWeighted => "mass-weighted",
            NodalRule::LeastSquares => "least-squares",
        }
    }
}

/// The particles a pass through the grid moves data between, and the
/// nodal conditions it applies.
#[derive(Clone, Copy)]
pub struct Transfer<'a, const D: usize> {
    /// The grid.
    pub grid: &'a Grid<D>,
    /// Particle positions.
    pub x: &'a [Vector<D>],
    /// Each particle's stencil.
    pub stencils: &'a [Stencil<D>],
    /// Which particles scatter to the grid.
    pub scatter: &'a [bool],
    /// Nodes lighter than this get no acceleration (kg).
    pub mass_cutoff: f64,
    /// Prescribed nodal velocity components.
    pub bcs: &'a [NodeVelocity],
    /// The time (s), for ramped prescribed components.
    pub t: f64,
}

/// A rule for nodal velocities and its adjoint, implementable outside the
/// crate. The provided `g2p` and `route` are the pass's, instantiated for the
/// rule, so calling them through `dyn NodalVelocities` costs one virtual call
/// per pass, not per particle.
pub trait NodalVelocities<const D: usize>: Sync {
    /// Nodal velocities and accelerations from the sums P2G left in `state`,
    /// for the particles `tr` scatters (velocities `v`, masses `mass`), then
    /// the prescribed components. With `kick = Some(Δt)` (only if
    /// [`NodalVelocities::fuses_kick`]) the velocities are then kicked by
    /// Δt × the acceleration.
    fn solve(
        &mut self,
        state: &mut GridState<D>,
        tr: &Transfer<'_, D>,
        v: &[Vector<D>],
        mass: &[f64],
        kick: Option<f64>,
    );

    /// Whether [`NodalVelocities::solve`] can kick the nodal velocities (the
    /// nodal velocity is then a nodal momentum over a mass).
    fn fuses_kick(&self) -> bool {
        false
    }

    /// Whether a node's acceleration is its force over its mass (true) or
    /// its force, with the mass inside [`NodalVelocities::weight`].
    fn per_mass(&self) -> bool;

    /// The weight of node `i`'s acceleration on particle `p`, whose shape
    /// weight there is `w` (node multi-index `k`); S_ip for the mean.
    fn weight(&self, tr: &Transfer<'_, D>, p: usize, i: usize, w: f64, k: [usize; D]) -> f64;

    /// Grid-to-particle under this rule (see [`super::g2p`]).
    fn g2p(&self, state: &GridState<D>, tr: &Transfer<'_, D>, receive: &[bool], out: G2pOutput<'_, D>) {
        super::g2p(self, state, tr, receive, out);
    }

    /// Forces on particles routed through the grid under this rule (see
    /// [`super::route`]).
    fn route(
        &self,
        state: &mut GridState<D>,
        tr: &Transfer<'_, D>,
        force: &[Vector<D>],
        work: &mut RouteWork<D>,
        accel: &mut [Vector<D>],
    ) {
        super::route(self, state, tr, force, work, accel);
    }

    /// Pressures on particles routed through the grid under this rule (see
    /// [`super::route_pressure`]).
    fn route_pressure(
        &self,
        state: &mut GridState<D>,
        tr: &Transfer<'_, D>,
        pressure_volume: &[f64],
        receive: &[bool],
        work: &mut RouteWork<D>,
        accel: &mut [Vector<D>],
    ) {
        super::route_pressure(self, state, tr, pressure_volume, receive, work, accel);
    }
}

/// The mass-weighted mean, MPM's usual rule (eqs 3.6–3.7): vᵢ = pᵢ/Mᵢ and
/// aᵢ = fᵢ/Mᵢ.
///
/// vᵢ is a mass-weighted average of particle velocities, bounded for any
/// Mᵢ > 0, so every touched node gets it. The acceleration is kept only above
/// the mass cut-off. In this rates form a material point receives S_ip aᵢ,
/// which stays bounded even for tiny Mᵢ (Mᵢ ≥ m_p S_ip), so the default
/// cut-off is zero and no nodal force, hence no momentum, is ever dropped; a
/// positive cut-off drops the force of lighter nodes. A kick vᵢ += Δt aᵢ (the
/// grid kick of an update-stress-last step, so that G2P moves points and
/// measures strain rates with the kicked velocities) runs in the same pass
/// over the nodes; prescribed components keep their value, their aᵢ being
/// zero.
#[derive(Clone, Copy, Debug, Default)]
pub struct MassWeighted;

impl<const D: usize> NodalVelocities<D> for MassWeighted {
    fn solve(
        &mut self,
        state: &mut GridState<D>,
        tr: &Transfer<'_, D>,
        _v: &[Vector<D>],
        _m: &[f64],
        kick: Option<f64>,
    ) {
        let GridState { mass, momentum, force, velocity, accel, active, .. } = state;
        let cutoff = tr.mass_cutoff;
        velocity.par_iter_mut().zip(accel.par_iter_mut()).enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(
            |(n, (v, a))| {
                let m = mass[n];
                *v = if active[n] && m > 0.0 { momentum[n] / m } else { Vector::zeros() };
                *a = if keeps_force(active[n], m, cutoff) { force[n] / m } else { Vector::zeros() };
                if let Some(dt) = kick {
                    *v += *a * dt;
                }
            },
        );
        prescribe(tr, kick, velocity, accel);
    }

    fn fuses_kick(&self) -> bool {
        true
    }

    fn per_mass(&self) -> bool {
        true
    }

    #[inline]
    fn weight(&self, _tr: &Transfer<'_, D>, _p: usize, _i: usize, w: f64, _k: [usize; D]) -> f64 {
        w
    }
}

/// The prescribed components at the time of `tr`: each takes its value and
/// the value's rate as the acceleration (zero for a constant), so that the
/// particles reading the node follow it; kicked by `kick` × that rate.
pub(crate) fn prescribe<const D: usize>(
    tr: &Transfer<'_, D>,
    kick: Option<f64>,
    velocity: &mut [Vector<D>],
    accel: &mut [Vector<D>],
) {
    for bc in tr.bcs {
        let rate = bc.ramp.rate(tr.t);
        let a = if rate == 0.0 { 0.0 } else { bc.value * rate };
        let v = bc.value * bc.ramp.value(tr.t) + kick.map_or(0.0, |dt| a * dt);
        for &n in &bc.nodes {
            velocity[n][bc.axis] = v;
            accel[n][bc.axis] = a;
        }
    }
}

/// Whether a node keeps its force (touched, heavier than the cut-off): one
/// rule for the internal force and for forces routed through the grid, so
/// that the two stay each other's adjoint.
#[inline]
pub(crate) fn keeps_force(active: bool, m: f64, mass_cutoff: f64) -> bool {
    active && m > mass_cutoff && m > 0.0
}

/// aᵢ = fᵢ/Mᵢ (or fᵢ, unless `per_mass`) on active nodes above the cut-off,
/// zero elsewhere and in every prescribed velocity component: the nodal
/// solve's rule, for forces routed through the grid.
pub(crate) fn accelerations<const D: usize>(
    mass: &[f64],
    active: &[bool],
    force: &[Vector<D>],
    tr: &Transfer<'_, D>,
    per_mass: bool,
    accel: &mut [Vector<D>],
) {
    accel.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(n, a)| {
        let m = mass[n];
        *a = if !keeps_force(active[n], m, tr.mass_cutoff) {
            Vector::zeros()
        } else if per_mass {
            force[n] / m
        } else {
            force[n]
        };
    });
    for bc in tr.bcs {
        for &n in &bc.nodes {
            accel[n][bc.axis] = 0.0;
        }
    }
}
