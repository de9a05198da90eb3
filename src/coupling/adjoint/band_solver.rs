//! The band correction's least-norm solve, preconditioned.
//!
//! The conditions are the same for every velocity component, so the solve
//! is D problems with one scalar matrix B (constraints × entries): the
//! least-norm u with B u = r. Plain conjugate gradients on the normal
//! equations need iterations in proportion to the band's length (its
//! slowest multiplier modes run along the whole band). Here a sparse
//! Cholesky factor of M⁻¹ = B Bᵀ + εI (faer's, in its minimum-degree
//! order) preconditions them: conjugate gradients on Bᵀ M B u = Bᵀ M r from
//! zero. That operator's eigenvalues σ²/(σ² + ε) crowd at one, and since M
//! is a function of B Bᵀ, the solution is B's least-norm one, the same as
//! without M. The band is thin (a curve in 2-D, a surface in 3-D), so the
//! factor stays sparse. Conditions that cannot all be met are left to the
//! caller: their least-squares solution is not what the band wants.

use crate::math::Vector;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};
use rayon::prelude::*;

/// A sparse matrix in compressed rows.
#[derive(Clone, Debug, Default)]
pub(super) struct Csr {
    /// Row i's entries are `start[i]..start[i + 1]`.
    pub start: Vec<usize>,
    /// Their columns, increasing within a row.
    pub col: Vec<u32>,
    /// Their values.
    pub val: Vec<f64>,
}

impl Csr {
    fn rows(&self) -> usize {
        self.start.len() - 1
    }

    fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.start[i]..self.start[i + 1];
        self.col[r.clone()].iter().map(|&c| c as usize).zip(self.val[r].iter().copied())
    }

    /// From rows given as (column, value) lists, columns increasing.
    pub fn from_rows(rows: Vec<Vec<(u32, f64)>>) -> Self {
        let mut c = Self { start: Vec::with_capacity(rows.len() + 1), col: Vec::new(), val: Vec::new() };
        c.start.push(0);
        for row in rows {
            for (j, v) in row {
                c.col.push(j);
                c.val.push(v);
            }
            c.start.push(c.col.len());
        }
        c
    }

    /// The transpose, with `ncols` rows.
    fn transpose(&self, ncols: usize) -> Self {
        let mut start = vec![0usize; ncols + 1];
        for &j in &self.col {
            start[j as usize + 1] += 1;
        }
        for j in 0..ncols {
            start[j + 1] += start[j];
        }
        let mut fill = start.clone();
        let (mut col, mut val) = (vec![0u32; self.col.len()], vec![0.0; self.col.len()]);
        for i in 0..self.rows() {
            for (j, v) in self.row(i) {
                col[fill[j]] = i as u32;
                val[fill[j]] = v;
                fill[j] += 1;
            }
        }
        Self { start, col, val }
    }

    /// out = self · u, each output summed by one task in a fixed order.
    fn apply(&self, u: &[f64], out: &mut [f64]) {
        out.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, o)| {
            *o = self.row(i).map(|(j, v)| v * u[j]).sum();
        });
    }
}

/// The constraint matrix B, its transpose and the preconditioner.
pub(super) struct BandSystem {
    b: Csr,
    bt: Csr,
    pre: Option<Preconditioner>,
}

/// ε over the largest diagonal of B Bᵀ: small, so a few iterations reach
/// round-off, and large enough for the factor to form.
const EPS: f64 = 1e-10;

/// The Cholesky factor of B Bᵀ + εI.
struct Preconditioner {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    scratch: std::sync::Mutex<MemBuffer>,
}

impl BandSystem {
    /// From B (constraints × `n` entries).
    pub fn new(b: Csr, n: usize) -> Self {
        let bt = b.transpose(n);
        let pre = Preconditioner::new(&b, &bt);
        Self { b, bt, pre }
    }

    /// No system: [`BandSystem::solve`] always returns None.
    pub fn unpreconditioned() -> Self {
        Self {
            b: Csr { start: vec![0], ..Default::default() },
            bt: Csr { start: vec![0], ..Default::default() },
            pre: None,
        }
    }

    /// The least-norm solution of B u = r for each velocity component,
    /// `rhs` constraint-major (D per constraint), and the largest iteration
    /// count; None if some component's conditions cannot all be met to
    /// round-off (or no factor formed).
    pub fn solve<const D: usize>(&self, rhs: &[f64]) -> Option<(Vec<Vector<D>>, usize)> {
        self.pre.as_ref()?;
        let (m, n) = (self.b.rows(), self.bt.rows());
        let mut u = vec![Vector::<D>::zeros(); n];
        let mut iterations = 0;
        for j in 0..D {
            let r: Vec<f64> = (0..m).map(|i| rhs[i * D + j]).collect();
            let (uj, it) = self.solve_one(&r)?;
            for (ue, x) in u.iter_mut().zip(uj) {
                ue[j] = x;
            }
            iterations = iterations.max(it);
        }
        Some((u, iterations))
    }

    /// y = Bᵀ M B x (M = I without a preconditioner).
    fn normal(&self, x: &[f64], y: &mut [f64], scratch: &mut [f64]) {
        self.b.apply(x, scratch);
        self.precondition(scratch);
        self.bt.apply(scratch, y);
    }

    fn precondition(&self, z: &mut [f64]) {
        if let Some(p) = &self.pre {
            p.solve(z);
        }
    }

    /// One component: conjugate gradients on Bᵀ M B u = Bᵀ M r from zero,
    /// None unless they meet the conditions to round-off. M's round-off (it
    /// inverts a nearly singular matrix) keeps the normal residual from
    /// falling far, so the iterations watch the misfit ‖B u − r‖ itself and
    /// return the iterate with the least once it is at round-off of r; they
    /// give up when a window of iterations has not lowered it by a tenth.
    fn solve_one(&self, rhs: &[f64]) -> Option<(Vec<f64>, usize)> {
        let (m, n) = (self.b.rows(), self.bt.rows());
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let round_off = 1e-24 * dot(rhs, rhs);
        let mut scratch = rhs.to_vec();
        self.precondition(&mut scratch);
        let mut res = vec![0.0; n];
        self.bt.apply(&scratch, &mut res);
        let mut u = vec![0.0; n];
        let mut p = res.clone();
        let mut w = vec![0.0; n];
        let mut gamma = dot(&res, &res);
        let mut bu = vec![0.0; m];
        let (mut best, mut best_misfit, mut best_it) = (u.clone(), dot(rhs, rhs), 0);
        const WINDOW: usize = 10;
        let mut misfit_window = f64::INFINITY;
        for it in 1..=100 * WINDOW {
            if best_misfit <= 1e-4 * round_off || gamma <= 0.0 {
                break;
            }
            self.normal(&p, &mut w, &mut scratch);
            let pw = dot(&p, &w);
            if pw <= 0.0 {
                break;
            }
            let alpha = gamma / pw;
            u.iter_mut().zip(&p).for_each(|(x, d)| *x += alpha * d);
            res.iter_mut().zip(&w).for_each(|(x, d)| *x -= alpha * d);
            let gamma_new = dot(&res, &res);
            let beta = gamma_new / gamma;
            p.iter_mut().zip(&res).for_each(|(x, d)| *x = d + beta * *x);
            gamma = gamma_new;
            self.b.apply(&u, &mut bu);
            let misfit: f64 = bu.iter().zip(rhs).map(|(a, b)| (a - b) * (a - b)).sum();
            if misfit < best_misfit {
                best.copy_from_slice(&u);
                (best_misfit, best_it) = (misfit, it);
            }
            if it % WINDOW == 0 {
                if best_misfit > 0.1 * misfit_window {
                    break;
                }
                misfit_window = best_misfit;
            }
        }
        (best_misfit <= round_off).then_some((best, best_it))
    }
}

impl Preconditioner {
    /// Factor B Bᵀ + εI (in faer's minimum-degree order) with ε = [`EPS`]
    /// times the largest diagonal: B Bᵀ is singular, the conditions being
    /// dependent. ε is raised if round-off leaves a pivot non-positive; None
    /// if no factor forms. Sequential, so the factor's bits do not depend on
    /// the thread count.
    fn new(b: &Csr, bt: &Csr) -> Option<Self> {
        let m = b.rows();
        let bbt = normal_matrix(b, bt);
        let mut lower = Vec::with_capacity(bbt.col.len() / 2 + m);
        let mut diagonal = Vec::with_capacity(m);
        for i in 0..m {
            for (j, v) in bbt.row(i).filter(|&(j, _)| j >= i) {
                if j == i {
                    diagonal.push(lower.len());
                }
                lower.push(Triplet::new(j, i, v));
            }
        }
        let scale = diagonal.iter().map(|&d| lower[d].val).fold(0.0, f64::max);

        if m == 0 || diagonal.len() != m || scale <= 0.0 {
            return None;
        }
        let pattern = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &lower).ok()?;
        let symbolic =
            factorize_symbolic_cholesky(pattern.symbolic(), Side::Lower, SymmetricOrdering::Amd, Default::default())
                .ok()?;
        let mut buffer = MemBuffer::try_new(
            symbolic
                .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
                .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq)),
        )
        .ok()?;
        let mut values = vec![0.0; symbolic.len_val()];
        for eps in [EPS, 1e3 * EPS] {
            let mut shifted = lower.clone();
            for &d in &diagonal {
                shifted[d].val += eps * scale;
            }
            let a = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &shifted).ok()?;
            let factor = symbolic.factorize_numeric_llt::<f64>(
                &mut values,
                a.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut buffer),
                Default::default(),
            );
            if factor.is_ok() {
                return Some(Self { symbolic, values, scratch: std::sync::Mutex::new(buffer) });
            }
        }
        None
    }

    /// z ← (B Bᵀ + εI)⁻¹ z.
    fn solve(&self, z: &mut [f64]) {
        let mut buffer = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        let llt = LltRef::new(&self.symbolic, &self.values);
        let rhs = MatMut::from_column_major_slice_mut(z, z.len(), 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut buffer));
    }
}

/// B Bᵀ, every row's entries summed in one fixed order.
fn normal_matrix(b: &Csr, bt: &Csr) -> Csr {
    let m = b.rows();
    let rows: Vec<Vec<(u32, f64)>> = (0..m)
        .into_par_iter()
        .with_min_len(64)
        .map_init(
            || (vec![0.0; m], vec![false; m]),
            |(acc, seen), i| {
                let mut touched: Vec<u32> = Vec::new();
                for (e, bie) in b.row(i) {
                    for (j, bje) in bt.row(e) {
                        if !seen[j] {
                            seen[j] = true;
                            touched.push(j as u32);
                        }
                        acc[j] += bie * bje;
                    }
                }
                touched.sort_unstable();
                touched
                    .into_iter()
                    .map(|j| {
                        let v = std::mem::take(&mut acc[j as usize]);
                        seen[j as usize] = false;
                        (j, v)
                    })
                    .collect()
            },
        )
        .collect();
    Csr::from_rows(rows)
}
