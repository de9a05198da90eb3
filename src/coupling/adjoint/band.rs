//! The band correction of the [`crate::coupling::Consistent`] coupling.
//!
//! Write the coupled strain-rate operator as ε̇ₚ = sym Σ_q v_q ⊗ gₚq. Forces that
//! are its adjoint, F_q = −Σₚ Vₚ σₚ gₚq, conserve energy and momentum for any g.
//! Static consistency asks two more things of g:
//! - rows (patch test): Σ_q gₚq = 0 and Σ_q (x_q − xₚ) ⊗ gₚq = I, so a linear
//!   velocity gives its exact, uniform strain rate;
//! - columns (no ghost force): Σₚ Vₚ gₚq = 0 for every interior particle q, the
//!   discrete divergence theorem, so a uniform stress exerts no force. Near a
//!   free surface the sum is the boundary term; the target for every column is
//!   the column sum of pure MPM on the same particles over the free nodes
//!   (prescribed ones are in no row), which is zero inside
//!   and balances a surface traction exactly at the surface.
//!
//! Pure SPH (corrected gradient) and pure MPM satisfy both away from the band;
//! the sharp coupled operator breaks the column condition where the two meet.
//! The correction is the smallest change δg (least squares), restricted to the
//! entries that touch the band, that restores every row and column condition
//! there. It is one sparse linear solve (conjugate gradients on the normal
//! equations, preconditioned by a sparse Cholesky factor of the conditions'
//! Gram matrix) in the initial configuration, and works for any dimension
//! and interface shape. The result is a fixed sparse operator added to the
//! nominal one at every evaluation, so forces stay its exact adjoint.
//!
//! With grid kinematics the correction reads the velocities particles move
//! with, w = K v (a material point's grid velocity), so it cannot see MPM's
//! null space either: rows are linear-exact in w, and the column conditions,
//! which are about forces on particles, are imposed on the routed operator
//! δg K (columns through Kᵀ).

use super::band_constraints::{Constraints, Nominal, RowTarget, arm_vector, row_gram, row_lambda};
use super::sparse::Rows;
use crate::math::{Matrix, Vector};
use crate::particles::Scheme;
use crate::sph::neighbors::NeighborList;
use rayon::prelude::*;

/// A fixed sparse correction δg of the strain-rate operator.
#[derive(Clone, Debug, Default)]
pub struct BandCorrection<const D: usize> {
    /// The entries δgₚq by row p.
    rows: Rows<Vector<D>>,
    /// The same entries by column q.
    cols: Rows<Vector<D>>,
    /// The entries as the solve left them, by row (see [`BandCorrection::follow`]).
    solved: Vec<Vector<D>>,
    /// Each column entry's place among the row entries.
    from_row: Vec<usize>,
    /// The rows with entries, and each row entry's index among them.
    rows_with_entries: Vec<u32>,
    row_of: Vec<u32>,
    /// Per row with entries: how [`BandCorrection::follow`] maps its solved
    /// entries (the turn Fₚ⁻ᵀ and the moment fix λ).
    maps: Vec<(Matrix<D>, RowTarget<D>)>,
    /// The length the moment arms are measured in (m).
    reach: f64,
    /// The positions the solve saw.
    x0: Vec<Vector<D>>,
    /// What the solve achieved.
    pub report: CorrectionReport,
}

/// Figures of a band correction solve.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct CorrectionReport {
    /// Particles in the band.
    pub band: usize,
    /// Corrected operator entries.
    pub entries: usize,
    /// Row and column constraints imposed.
    pub constraints: usize,
    /// Largest scaled constraint violation before the correction.
    pub residual_before: f64,
    /// Largest scaled constraint violation after it.
    pub residual_after: f64,
    /// Conjugate-gradient iterations.
    pub iterations: usize,
}

impl<const D: usize> BandCorrection<D> {
    /// Carry the correction to the configuration `x`. Each row's entries
    /// are gradients: they turn and stretch with the row's neighbourhood,
    /// δgₚq = Fₚ⁻ᵀ δgₚq(solved), with Fₚ the least-squares deformation
    /// gradient of the row's particles from the solve's configuration (so a
    /// row's column sums turn as the surface elements they balance do, and
    /// a rotated body meets no ghost force). Then each row is made
    /// moment-free in `x`, Σ_q δgₚq = 0 and Σ_q (x_q − xₚ) ⊗ δgₚq = 0, by the
    /// smallest change: for a nominal operator that reads linear fields
    /// exactly in every configuration (the affine transfer's) this is what
    /// the solve asked of the rows, kept as the body moves, so the band
    /// strains nothing under a rigid or linear motion and its forces exert
    /// no torque.
    pub fn follow(&mut self, x: &[Vector<D>]) {
        if self.solved.is_empty() {
            return;
        }
        let (start, other, solved, reach, x0) = (&self.rows.start, &self.rows.col, &self.solved, self.reach, &self.x0);
        let arm = |p: usize, e: usize| (1.0, (x[other[e] as usize] - x[p]) / reach);
        self.maps.resize(self.rows_with_entries.len(), (Matrix::zeros(), RowTarget::zeros()));
        self.maps.par_iter_mut().zip(&self.rows_with_entries).with_min_len(64).for_each(|(map, &p)| {
            let p = p as usize;
            let es = start[p]..start[p + 1];
            let (mut a, mut b) = (Matrix::<D>::zeros(), Matrix::<D>::zeros());
            for e in es.clone() {
                let q = other[e] as usize;
                let d0 = x0[q] - x0[p];
                a += d0 * d0.transpose();
                b += (x[q] - x[p]) * d0.transpose();
            }
            let turn = a
                .try_inverse()
                .and_then(|ai| (b * ai).try_inverse())
                .map(|fi| fi.transpose())
                .filter(|m| m.iter().all(|c| c.is_finite()))
                .unwrap_or_else(Matrix::identity);
            let gram = row_gram(es.clone().map(|e| arm(p, e)));
            let carried = es.clone().map(|e| turn * solved[e]);
            *map = (turn, row_lambda(&gram, es.map(|e| arm(p, e)), carried, &RowTarget::<D>::zeros()));
        });
        let (maps, row_of, with) = (&self.maps, &self.row_of, &self.rows_with_entries);
        self.rows.val.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(e, g)| {
            let (turn, lambda) = &maps[row_of[e] as usize];
            *g = turn * solved[e] + lambda.transpose() * arm_vector(arm(with[row_of[e] as usize] as usize, e));
        });
        let (from_row, g) = (&self.from_row, &self.rows.val);
        self.cols.val.par_iter_mut().zip(from_row).with_min_len(crate::PAR_MIN_LEN).for_each(|(c, &e)| *c = g[e]);
    }

    /// L_p += Σ_q v_q ⊗ δgₚq.
    pub fn add_velocity_gradient(&self, v: &[Vector<D>], l: &mut [Matrix<D>]) {
        if self.rows.val.is_empty() {
            return;
        }
        l.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, lp)| {
            for (q, g) in self.rows.row(p) {
                *lp += v[q] * g.transpose();
            }
        });
    }
    /// dv_q/dt −= (1/m_q) Σₚ Vₚ σₚ δgₚq, given `vs[p] = Vₚ σₚ`.
    pub fn add_forces(&self, vs: &[Matrix<D>], mass: &[f64], accel: &mut [Vector<D>]) {
        if self.cols.val.is_empty() {
            return;
        }
        accel.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(q, aq)| {
            let mut f = Vector::<D>::zeros();
            for (p, g) in self.cols.row(q) {
                f += vs[p] * g;
            }
            // One division per particle, not one per entry.
            *aq -= f / mass[q];
        });
    }
}

/// Everything the solve needs to know about the particles.
pub struct BandInput<'a, const D: usize> {
    /// Storage places in ascending id (`None`: storage is in id order): the
    /// solve runs in id order, so its bits do not depend on storage.
    pub by_id: Option<&'a [u32]>,
    /// Positions (initial configuration).
    pub x: &'a [Vector<D>],
    /// Volumes.
    pub volume: &'a [f64],
    /// Schemes.
    pub scheme: &'a [Scheme],
    /// Reach of one row of the operator: 2(dx + l_p) for MPM rows.
    pub reach: f64,
    /// Particle spacing (volume scale and length unit of the solve).
    pub spacing: f64,
    /// Target column sums Σₚ Vₚ gₚq: those of the pure-MPM operator on the same
    /// particles, zero inside the body and the boundary term at a free surface.
    pub column_target: &'a [Vector<D>],
    /// Rows to make linear-exact (the others keep their moments).
    pub exact_rows: &'a [bool],
    /// The correction reads kinematic velocities w = K v instead of v (see
    /// [`crate::coupling::AdjointForm::grid_kinematics`]): `Some(k)` gives row q
    /// of K; `None` for K = I. Rows keep the linear-exactness in
    /// terms of w; columns are constrained in terms of v, through Kᵀ.
    pub kinematics: Option<&'a (dyn Fn(usize) -> Kinematics<D> + Sync)>,
}

/// How the velocity a particle is read at depends on the particle
/// velocities: w_q = Σ_r K_qr v_r over free particles, plus what prescribed
/// velocities (held nodes) give.
#[derive(Clone, Debug)]
pub struct Kinematics<const D: usize> {
    /// The entries (r, K_qr) on free particle velocities.
    pub free: Vec<(u32, f64)>,
    /// The prescribed part's weight and weighted position, (Σ K, Σ K x): what
    /// it would read of a linear field were the held nodes to follow it.
    /// A patch test is about such a field, so rows count this part as
    /// theirs; no force reaches it, so it is in no column condition.
    pub prescribed: (f64, Vector<D>),
}

impl<const D: usize> Kinematics<D> {
    /// A particle read at its own velocity.
    pub fn own(q: usize) -> Self {
        Self { free: vec![(q as u32, 1.0)], prescribed: (0.0, Vector::zeros()) }
    }
}

/// Row p of the nominal operator, L_p = Σ_q v_q ⊗ gₚq + (prescribed part).
#[derive(Clone, Debug)]
pub struct NominalRow<const D: usize> {
    /// The entries (q, gₚq) on free particle velocities.
    pub entries: Vec<(u32, Vector<D>)>,
    /// The prescribed part's translation Σ g t and moment Σ x ⊗ g (see
    /// [`Kinematics::prescribed`]).
    pub prescribed: (Vector<D>, Matrix<D>),
}

/// Compute the correction. `rows(p)` must return row p of the nominal operator.
pub fn solve<const D: usize>(
    inp: &BandInput<'_, D>,
    rows: impl Fn(usize) -> NominalRow<D> + Sync,
) -> BandCorrection<D> {
    let Some(at) = inp.by_id else { return solve_in_order(inp, rows) };
    // Every sum of the solve follows particle order: solve with particles
    // renamed by their rank in id order, entries in rank order, and name
    // the result's rows and columns back.
    let mut rank = vec![0u32; at.len()];
    for (r, &p) in at.iter().enumerate() {
        rank[p as usize] = r as u32;
    }
    fn gather<T: Copy>(v: &[T], at: &[u32]) -> Vec<T> {
        at.iter().map(|&p| v[p as usize]).collect()
    }
    fn ranked<T>(entries: Vec<(u32, T)>, rank: &[u32]) -> Vec<(u32, T)> {
        let mut e: Vec<_> = entries.into_iter().map(|(q, v)| (rank[q as usize], v)).collect();
        e.sort_by_key(|e| e.0);
        e
    }
    let kinematics = inp.kinematics.map(|k| {
        let rank = &rank;
        move |r: usize| {
            let mut row = k(at[r] as usize);
            row.free = ranked(std::mem::take(&mut row.free), rank);
            row
        }
    });
    let (x, volume) = (gather(inp.x, at), gather(inp.volume, at));
    let (scheme, column_target, exact_rows) =
        (gather(inp.scheme, at), gather(inp.column_target, at), gather(inp.exact_rows, at));
    let by_rank = BandInput {
        by_id: None,
        x: &x,
        volume: &volume,
        scheme: &scheme,
        reach: inp.reach,
        spacing: inp.spacing,
        column_target: &column_target,
        exact_rows: &exact_rows,
        kinematics: kinematics.as_ref().map(|k| k as &(dyn Fn(usize) -> Kinematics<D> + Sync)),
    };
    let c = solve_in_order(&by_rank, |r| {
        let mut row = rows(at[r] as usize);
        row.entries = ranked(std::mem::take(&mut row.entries), &rank);
        row
    });
    c.relabel(at, inp.x)
}

/// [`solve`] for particles stored in id order.
fn solve_in_order<const D: usize>(
    inp: &BandInput<'_, D>,
    rows: impl Fn(usize) -> NominalRow<D> + Sync,
) -> BandCorrection<D> {
    let n = inp.x.len();
    let all = vec![true; n];
    let mut nl = NeighborList::default();
    nl.build(inp.x, &all, &all, inp.reach, None);
    let band: Vec<bool> = (0..n).map(|p| nl.of(p).iter().any(|&q| inp.scheme[q as usize] != inp.scheme[p])).collect();
    if !band.iter().any(|&b| b) {
        return BandCorrection::default();
    }
    let h = inp.reach;
    let sys = Constraints::assemble(inp, &Nominal::of(inp, &band, rows));
    let residual_before = sys.rhs.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let (u, iterations) = sys.solve();
    let (keys, m, rhs) = (&sys.keys, sys.m, &sys.rhs);
    let mut check = vec![0.0; m];
    sys.apply_a(&u, &mut check);
    let residual_after = check.iter().zip(rhs.iter()).fold(0.0f64, |a, (c, r)| a.max((c - r).abs()));
    let mut by_row: Vec<(u32, u32, Vector<D>)> =
        keys.iter().zip(&u).filter(|(_, u)| u.amax() > 0.0).map(|(&(p, q), u)| (p, q, u / h)).collect();
    by_row.sort_by_key(|e| (e.0, e.1));
    let rows = Rows::from_sorted(n, by_row.iter().copied());
    let (cols, from_row) = rows.transpose(n);
    let (rows_with_entries, row_of) = rows_with_entries(&rows);
    BandCorrection {
        rows,
        cols,
        solved: by_row.iter().map(|e| e.2).collect(),
        from_row,
        rows_with_entries,
        row_of,
        maps: Vec::new(),
        reach: h,
        x0: inp.x.to_vec(),
        report: CorrectionReport {
            band: band.iter().filter(|&&b| b).count(),
            entries: by_row.len(),
            constraints: m,
            residual_before,
            residual_after,
            iterations,
        },
    }
}

/// The rows with entries, and each entry's index among them.
fn rows_with_entries<T: Copy + Send + Sync>(rows: &Rows<T>) -> (Vec<u32>, Vec<u32>) {
    let mut with = Vec::new();
    let mut row_of = Vec::with_capacity(rows.col.len());
    for p in 0..rows.rows() {
        let k = rows.start[p + 1] - rows.start[p];
        if k > 0 {
            row_of.extend(std::iter::repeat_n(with.len() as u32, k));
            with.push(p as u32);
        }
    }
    (with, row_of)
}

impl<const D: usize> BandCorrection<D> {
    /// Storage reordered: the particle at place `order[k]` is now at k.
    pub(crate) fn permute(self, order: &[usize]) -> Self {
        if self.x0.is_empty() {
            return self;
        }
        let mut place = vec![0u32; order.len()];
        for (k, &p) in order.iter().enumerate() {
            place[p] = k as u32;
        }
        let x0: Vec<Vector<D>> = order.iter().map(|&p| self.x0[p]).collect();
        self.relabel(&place, &x0)
    }

    /// The correction with particle i renamed `at[i]` (a permutation), at
    /// positions `x` (the solve's, renamed): each row and column keeps the
    /// order of its entries, so every sum over them keeps its bits.
    fn relabel(self, at: &[u32], x: &[Vector<D>]) -> Self {
        let (rows, from) = self.rows.relabel(at);
        let mut to = vec![0usize; from.len()];
        for (e, &o) in from.iter().enumerate() {
            to[o] = e;
        }
        let (cols, from_col) = self.cols.relabel(at);
        let from_row = from_col.iter().map(|&o| to[self.from_row[o]]).collect();
        let (rows_with_entries, row_of) = rows_with_entries(&rows);
        Self {
            solved: from.iter().map(|&e| self.solved[e]).collect(),
            rows,
            cols,
            from_row,
            rows_with_entries,
            row_of,
            maps: Vec::new(),
            reach: self.reach,
            x0: x.to_vec(),
            report: self.report,
        }
    }
}
