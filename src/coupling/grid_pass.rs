//! The buffers of a pass through the grid, owned by the coupling that runs it.

use super::Context;
use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::mpm::bulk_viscosity::PointFields;
use crate::mpm::{BulkViscosity, GridState, LeastSquares, MassWeighted, NodalRule, NodalVelocities, RouteWork};
use crate::shape::{ShapeFn, Stencil};

/// What a pass through the grid keeps between evaluations: each particle's
/// stencil and scatter flag, the nodal sums and the least-squares fit.
#[derive(Default)]
pub struct GridPass<const D: usize> {
    /// Shape-function stencil of every particle.
    pub stencils: Vec<Stencil<D>>,
    /// Nodal sums, velocities and accelerations.
    pub grid: GridState<D>,
    /// The nodal rules' own data.
    pub nodal: Nodal<D>,
    /// Whether each particle scatters to (and receives from) the grid.
    pub scatter: Vec<bool>,
    /// Every particle flagged (the stencil pass's "wanted" of a one-way pass).
    pub all: Vec<bool>,
    /// Vₚ qₚ of the bulk viscosity (sized only when it is on).
    pressure_volume: Vec<f64>,
    /// The new affine moments of an affine transfer (sized only when it runs).
    pub moments: Vec<Matrix<D>>,
    viscous_route: RouteWork<D>,
}

/// The built-in nodal rules with their data: the mean has none, the fit its
/// moments and coefficients (left empty unless it runs).
#[derive(Default)]
pub struct Nodal<const D: usize> {
    mean: MassWeighted,
    /// The least-squares fit.
    pub fit: LeastSquares<D>,
}

impl<const D: usize> Nodal<D> {
    /// The rule `rule` names.
    pub fn get(&self, rule: NodalRule) -> &dyn NodalVelocities<D> {
        match rule {
            NodalRule::MassWeighted => &self.mean,
            NodalRule::LeastSquares => &self.fit,
        }
    }

    /// The rule `rule` names, to solve the nodes with.
    pub fn get_mut(&mut self, rule: NodalRule) -> &mut dyn NodalVelocities<D> {
        match rule {
            NodalRule::MassWeighted => &mut self.mean,
            NodalRule::LeastSquares => &mut self.fit,
        }
    }
}

impl<const D: usize> GridPass<D> {
    /// Size the per-particle buffers for `n` particles (nothing if they are).
    pub fn resize(&mut self, n: usize) {
        if self.all.len() == n {
            return;
        }
        self.stencils = vec![Stencil::default(); n];
        self.scatter = vec![false; n];
        self.all = vec![true; n];
    }
}

/// What the bulk viscosity of a pass reads besides the pass's own data.
pub struct ViscousInput<'a, const D: usize> {
    /// Positions of this evaluation (those the stencils were made at).
    pub x: &'a [Vector<D>],
    /// Densities.
    pub density: &'a [f64],
    /// Velocity gradients of this evaluation.
    pub vel_grad: &'a [Matrix<D>],
    /// Share of each particle's stress carried by the grid.
    pub share: &'a [f64],
    /// The particles that receive the grid's accelerations (`None`: every
    /// particle that scatters).
    pub receive: Option<&'a [bool]>,
    /// Time (of the node conditions).
    pub t: f64,
}

impl<const D: usize> GridPass<D> {
    /// The accelerations of the bulk viscosity `bv` (see
    /// [`crate::mpm::bulk_viscosity`]), each point's pressure from its velocity
    /// gradient and taken by its grid share, added to `accel` of the
    /// receiving particles, after this pass's P2G and nodal solve.
    pub fn add_bulk_viscosity<K: Kernel<D>, S: ShapeFn<D>>(
        &mut self,
        bv: &BulkViscosity,
        cx: &Context<'_, D, K, S>,
        inp: &ViscousInput<'_, D>,
        accel: &mut [Vector<D>],
    ) {
        self.pressure_volume.resize(inp.x.len(), 0.0);
        let fields = PointFields {
            vel_grad: inp.vel_grad,
            density: inp.density,
            wave: cx.wave,
            volume: cx.volume,
            share: inp.share,
        };
        bv.pressure_volumes(cx.grid.dx, &fields, &mut self.pressure_volume);
        let GridPass { stencils, grid, nodal, scatter, pressure_volume, viscous_route, .. } = self;
        let tr = cx.transfer(inp.x, stencils, scatter, inp.t);
        let receive = inp.receive.unwrap_or(scatter);
        nodal.get(cx.nodal_velocity).route_pressure(grid, &tr, pressure_volume, receive, viscous_route, accel);
    }
}
