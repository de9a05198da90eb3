//! Each particle's SPH share α and grid share 1 − α.

use super::adjoint::operator::blend_weights;
use crate::math::Vector;
use crate::particles::Scheme;

/// Each particle's SPH share α and grid share 1 − α, fixed from one
/// configuration: 1/0 by scheme for a one-way coupling, the blend of an
/// adjoint one. Every stage reads the shares instead of asking the coupling.
#[derive(Default)]
pub struct Shares {
    /// α of every particle; empty while stale.
    pub alpha: Vec<f64>,
    /// The SPH share of every particle's row of the strain-rate operator:
    /// α, or 1 for a material point the grid holds next to SPH particles
    /// (see [`Shares::hold`]).
    pub row: Vec<f64>,
    /// α < 1: the particle has a grid row.
    pub grid_row: Vec<bool>,
    /// α > 0: the particle has an SPH row.
    pub sph_row: Vec<bool>,
    /// α = 1: the particle has no grid row.
    pub sph_only: Vec<bool>,
    /// The share of the particle the grid carries: 1 − α (the adjoint pass
    /// zeroes it for particles that do not reach an active node).
    pub grid_share: Vec<f64>,
    /// Some particle has an SPH share (α > 0).
    pub any_sph_share: bool,
    /// Some particle has a grid share (α < 1); if none, an adjoint pass has
    /// no grid rows, nothing scatters and the grid is skipped.
    pub any_grid_share: bool,
}

impl Shares {
    /// Whether the shares must be computed for `n` particles.
    pub fn stale(&self, n: usize) -> bool {
        self.alpha.len() != n
    }

    /// Compute the shares for positions `x` and schemes `scheme`, blended
    /// over `width` (m; 0 for a sharp switch).
    pub fn compute<const D: usize>(&mut self, x: &[Vector<D>], scheme: &[Scheme], width: f64, spacing: f64) {
        let n = x.len();
        self.alpha = blend_weights(x, scheme, width, spacing);
        for v in [&mut self.grid_row, &mut self.sph_row, &mut self.sph_only] {
            v.resize(n, false);
        }
        self.grid_share.resize(n, 0.0);
        for p in 0..n {
            self.grid_row[p] = self.alpha[p] < 1.0;
            self.sph_row[p] = self.alpha[p] > 0.0;
            self.sph_only[p] = !self.grid_row[p];
            self.grid_share[p] = 1.0 - self.alpha[p];
        }
        self.row.clone_from(&self.alpha);
        self.any_sph_share = self.alpha.iter().any(|&a| a > 0.0);
        self.any_grid_share = self.alpha.iter().any(|&a| a < 1.0);
    }

    /// Give the `held` particles SPH rows: they still move with the grid
    /// (their α is unchanged), but their strain rate is read from their SPH
    /// neighbours, as an SPH particle held by a prescribed velocity reads it.
    pub fn hold(&mut self, held: &[bool]) {
        for (p, _) in held.iter().enumerate().filter(|(_, h)| **h) {
            self.row[p] = 1.0;
            self.sph_row[p] = true;
        }
    }

    /// Reorder: the particle at place `order[k]` moves to place k.
    pub fn permute(&mut self, order: &[usize]) {
        use crate::particles::permute;
        permute(&mut self.alpha, order);
        permute(&mut self.row, order);
        permute(&mut self.grid_row, order);
        permute(&mut self.sph_row, order);
        permute(&mut self.sph_only, order);
        permute(&mut self.grid_share, order);
    }

    /// Mark the shares stale (recomputed at the next evaluation).
    pub fn clear(&mut self) {
        self.alpha.clear();
    }
}
