//! The buffers of a pass through the grid, owned by the coupling that runs it.

use crate::least_squares::LeastSquares;
use crate::mpm::GridState;
use crate::shape::Stencil;

/// What a pass through the grid keeps between evaluations: each particle's
/// stencil and scatter flag, the nodal sums and the least-squares fit.
#[derive(Default)]
pub struct GridPass<const D: usize> {
    /// Shape-function stencil of every particle.
    pub stencils: Vec<Stencil<D>>,
    /// Nodal sums, velocities and accelerations.
    pub grid: GridState<D>,
    /// The least-squares nodal fit (unused with mass-weighted velocities).
    pub least_squares: LeastSquares<D>,
    /// Whether each particle scatters to (and receives from) the grid.
    pub scatter: Vec<bool>,
    /// Every particle flagged (the stencil pass's "wanted" of a one-way pass).
    pub all: Vec<bool>,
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
