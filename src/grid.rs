//! The MPM background grid: a regular lattice of nodes with spacing `dx`.
//!
//! The grid never moves. Nodes are numbered with the first axis fastest:
//! `n = i₀ + N₀ (i₁ + N₁ i₂)`. The same cell width is the SPH smoothing length,
//! so the grid's cells also bin particles for the SPH neighbour search.

use crate::error::Error;
use crate::math::Vector;

/// A regular grid of nodes `origin + i·dx`, `0 ≤ i_d < dims[d]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid<const D: usize> {
    /// Position of node (0, …, 0) (m).
    pub origin: Vector<D>,
    /// Cell width (m); also the SPH support radius h.
    pub dx: f64,
    /// Number of nodes along each axis.
    pub dims: [usize; D],
}

impl<const D: usize> Grid<D> {
    /// A grid whose nodes cover the box `[lo, hi]` (rounded outwards to whole cells).
    pub fn covering(lo: Vector<D>, hi: Vector<D>, dx: f64) -> Result<Self, Error> {
        if !(dx > 0.0 && dx.is_finite()) {
            return Err(Error::invalid("grid.dx", format!("must be positive and finite, got {dx}")));
        }
        let mut dims = [0usize; D];
        for d in 0..D {
            if !(hi[d] > lo[d]) {
                return Err(Error::invalid(
                    "grid.extent",
                    format!("upper bound {} must exceed lower bound {} on axis {d}", hi[d], lo[d]),
                ));
            }
            // A tiny tolerance keeps a box that is an exact multiple of dx from gaining a cell.
            let cells = ((hi[d] - lo[d]) / dx - 1e-9).ceil().max(1.0) as usize;
            dims[d] = cells + 1;
        }
        Ok(Self { origin: lo, dx, dims })
    }

    /// Total number of nodes.
    pub fn num_nodes(&self) -> usize {
        self.dims.iter().product()
    }

    /// Linear index of a multi-index.
    #[inline]
    pub fn index(&self, multi: [usize; D]) -> usize {
        let mut n = 0;
        for d in (0..D).rev() {
            n = n * self.dims[d] + multi[d];
        }
        n
    }

    /// Multi-index of a linear index.
    #[inline]
    pub fn multi(&self, mut n: usize) -> [usize; D] {
        let mut m = [0; D];
        for d in 0..D {
            m[d] = n % self.dims[d];
            n /= self.dims[d];
        }
        m
    }

    /// Position of a node.
    #[inline]
    pub fn node_position(&self, n: usize) -> Vector<D> {
        self.node_at(self.multi(n))
    }

    /// Position of the node of multi-index `k` (what the transfer loops
    /// have at hand, without a division).
    #[inline]
    pub fn node_at(&self, k: [usize; D]) -> Vector<D> {
        let mut x = self.origin;
        for d in 0..D {
            x[d] += k[d] as f64 * self.dx;
        }
        x
    }

    /// Upper corner of the grid.
    pub fn upper(&self) -> Vector<D> {
        let mut x = self.origin;
        for d in 0..D {
            x[d] += (self.dims[d] - 1) as f64 * self.dx;
        }
        x
    }
}
