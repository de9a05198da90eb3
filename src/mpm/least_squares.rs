//! Least-squares nodal velocities: a node's velocity is the value at the node
//! of the linear field that best fits the velocities of the particles it
//! sees (weights m_p S_ip), not their weighted mean.
//!
//! The weighted mean Σ m S v / Σ m S is the field at the particles' centroid.
//! Inside a body on a regular lattice the centroid is the node, but at a free
//! surface it sits inside the body, half a cell or so from the node, so a
//! linear velocity field (a rotation, a uniform strain rate) gives the outer
//! nodes the wrong velocities and the surface particles a strain rate it does
//! not have: a rigidly spinning MPM body is strained at its surface. The fit
//! reproduces every linear field at every node (the Taylor least-squares
//! reconstruction of Wobbes et al., 2019), and is the mean wherever the
//! particles' first moment about the node vanishes (inside a lattice), so
//! interiors are unchanged.
//!
//! With weights wₚ = m_p S_ip and basis (1, x_p − xᵢ), the fit's value at the
//! node is vᵢ = Σₚ wₚ (αᵢ + βᵢ·(x_p − xᵢ)) v_p, where (αᵢ, βᵢ) = M⁻¹e₁ for
//! the moment matrix M = Σ wₚ (1, dx)(1, dx)ᵀ. Each point receives the exact
//! adjoint of that read, dv_p/dt = Σᵢ S_ip (αᵢ + βᵢ·(x_p − xᵢ)) fᵢ, so the
//! stress power still equals the work of the nodal forces (energy is kept by
//! the semi-discrete system) and, because the fit's first row gives
//! αᵢ Mᵢ + βᵢ·Σ w dx = 1, the nodal forces still sum to the particles' (momentum
//! is kept). With all weights equal to the mean's (β = 0, α = 1/Mᵢ) this is
//! plain MPM.
//!
//! In the adjoint couplings the fit is the grid's velocity rule everywhere
//! it appears: the grid rows of the strain-rate operator, the grid velocity
//! material points move with (grid kinematics) and its adjoint (SPH
//! reactions routed back through the grid with the same weights), and the
//! band correction, whose kinematics and column targets (pure MPM on all
//! particles) are then those of the fit. With the mean there, a rotating
//! coupled body strains at its band by several ρcv; with the fit it stays at
//! the centripetal stress.
//!
//! A node whose particles do not span a direction (a lone point in a cell,
//! one row of points) cannot fit a slope along it; a small penalty on the
//! slope, λ Mᵢ h², makes the fit fall back to the mean along that direction
//! instead of extrapolating, and leaves well-spanned fits exact to O(λ).
//!
//! Shape functions whose support reaches beyond the cell (GIMP: h + l_p)
//! are refused. A free surface's outer points sit exactly on the edge of the
//! next node line's support, so any motion gives those nodes a sliver of one
//! row of points, whose fit cannot see the normal slope: the surface is
//! strained at a rate that grows with the overlap, as badly as with the
//! mean. (Taking that slope from the particles' own gradients of the last
//! evaluation fixes the kinematics but breaks the adjoint, and the spinning
//! square of the hard cases then grows unstable with symplectic Euler and the
//! predictor–corrector.)

use super::GridState;
use super::nodal::{NodalVelocities, Transfer, prescribe};
use crate::grid::Grid;
use crate::math::{Matrix, Vector};
use rayon::prelude::*;

/// Penalty λ on the fitted slope, relative to Mᵢ h²: the fit treats a
/// spread of points below ~√λ h as none.
const SLOPE_PENALTY: f64 = 1e-6;

/// Weighted moments of a node's particles about the node.
#[derive(Clone, Copy, Debug)]
struct Moments<const D: usize> {
    /// Σ w dx.
    first: Vector<D>,
    /// Σ w dx dxᵀ.
    second: Matrix<D>,
    /// Σ w v dxᵀ.
    velocity: Matrix<D>,
}

impl<const D: usize> Moments<D> {
    fn zero() -> Self {
        Self { first: Vector::zeros(), second: Matrix::zeros(), velocity: Matrix::zeros() }
    }
}

impl<const D: usize> std::ops::AddAssign for Moments<D> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.first += o.first;
        self.second += o.second;
        self.velocity += o.velocity;
    }
}

/// Work buffers and per-node coefficients of the fit.
#[derive(Clone, Debug, Default)]
pub struct LeastSquares<const D: usize> {
    moments: Vec<Moments<D>>,
    patches: Vec<Vec<Moments<D>>>,
    /// (αᵢ, βᵢ) of every node.
    coef: Vec<(f64, Vector<D>)>,
}

/// λ h² of the slope penalty (per unit nodal mass).
pub(crate) fn slope_penalty<const D: usize>(grid: &Grid<D>) -> f64 {
    SLOPE_PENALTY * grid.dx * grid.dx
}

/// (αᵢ, βᵢ) = M⁻¹e₁ of a node with mass `m` = Σ w, first moment Σ w dx and
/// second moment Σ w dx dxᵀ, by the Schur complement of the slope block
/// (the slope penalised by `penalty`·m).
pub(crate) fn coefficients<const D: usize>(
    m: f64,
    first: &Vector<D>,
    second: &Matrix<D>,
    penalty: f64,
) -> (f64, Vector<D>) {
    let s2 = second + Matrix::<D>::identity() * (penalty * m);
    let z = s2.cholesky().map_or(Vector::zeros(), |ch| ch.solve(first));
    let alpha = 1.0 / (m - first.dot(&z));
    (alpha, z * -alpha)
}

#[inline]
fn node_position<const D: usize>(grid: &Grid<D>, k: [usize; D]) -> Vector<D> {
    grid.origin + Vector::<D>::from_fn(|d, _| k[d] as f64 * grid.dx)
}

/// In place of the mean after [`super::p2g`]: nodal velocities from the
/// fit, then the boundary conditions; `accel` holds each node's force (zero
/// below the cut-off and in prescribed components), which G2P weighs by the
/// fit's adjoint S (α + β·dx) fᵢ. The fit's velocity is not a nodal momentum
/// over a mass, so it never fuses a kick.
impl<const D: usize> NodalVelocities<D> for LeastSquares<D> {
    fn solve(
        &mut self,
        state: &mut GridState<D>,
        tr: &Transfer<'_, D>,
        v: &[Vector<D>],
        mass: &[f64],
        kick: Option<f64>,
    ) {
        debug_assert!(kick.is_none(), "a kick is never fused with the least-squares fit");
        let n = state.mass.len();
        self.moments.clear();
        self.moments.resize(n, Moments::zero());
        self.coef.clear();
        self.coef.resize(n, (0.0, Vector::zeros()));
        let (grid, scatter, x) = (tr.grid, tr.scatter, tr.x);
        let penalty = slope_penalty(grid);
        state.bins().scatter_at(
            Moments::zero(),
            tr.stencils,
            &mut self.patches,
            &mut self.moments,
            |p| scatter[p].then(|| (mass[p], x[p], v[p])),
            |&(m, x, v), w, _, k| {
                let dx = x - node_position(grid, k);
                let wdx = dx * (m * w);
                Moments { first: wdx, second: wdx * dx.transpose(), velocity: v * wdx.transpose() }
            },
        );
        let GridState { mass, momentum, force, velocity, accel, active, .. } = state;
        let cutoff = tr.mass_cutoff;
        velocity
            .par_iter_mut()
            .zip(accel.par_iter_mut())
            .zip(self.coef.par_iter_mut())
            .enumerate()
            .with_min_len(crate::PAR_MIN_LEN)
            .for_each(|(i, ((v, a), c))| {
                let m = mass[i];
                if !(active[i] && m > 0.0) {
                    (*v, *a, *c) = (Vector::zeros(), Vector::zeros(), (0.0, Vector::zeros()));
                    return;
                }
                let mo = &self.moments[i];
                let (alpha, beta) = coefficients(m, &mo.first, &mo.second, penalty);
                // vᵢ = α pᵢ + (Σ w v dxᵀ) β is the fit's value at the node.
                *c = (alpha, beta);
                *v = momentum[i] * alpha + mo.velocity * beta;
                *a = if m > cutoff { force[i] } else { Vector::zeros() };
            });
        prescribe(tr, None, velocity, accel);
    }

    fn per_mass(&self) -> bool {
        false
    }

    /// S_ip (αᵢ + βᵢ·(x_p − xᵢ)): the weight of node i's force on the
    /// particle, and (times m_p) of the particle's velocity in vᵢ.
    #[inline]
    fn weight(&self, tr: &Transfer<'_, D>, p: usize, i: usize, w: f64, k: [usize; D]) -> f64 {
        let (alpha, beta) = self.coef[i];
        w * (alpha + beta.dot(&(tr.x[p] - node_position(tr.grid, k))))
    }
}
