//! The buffers of a pass through the grid, owned by the coupling that runs it.

use crate::mpm::{GridState, LeastSquares, MassWeighted, NodalRule, NodalVelocities};
use crate::shape::Stencil;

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
