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

use super::sparse::Rows;
use crate::math::Vector;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};
use rayon::prelude::*;

/// The constraint matrix B, its transpose and the preconditioner.
pub(super) struct BandSystem {
    b: Rows<f64>,
    bt: Rows<f64>,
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
    pub fn new(b: Rows<f64>, n: usize) -> Self {
        let bt = b.transpose(n).0;
        let pre = Preconditioner::new(&b, &bt);
        Self { b, bt, pre }
    }

    /// No system: [`BandSystem::solve`] always returns None.
    pub fn unpreconditioned() -> Self {
        Self { b: Rows::default(), bt: Rows::default(), pre: None }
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
    fn new(b: &Rows<f64>, bt: &Rows<f64>) -> Option<Self> {
        let m = b.rows();
        let bbt = normal_matrix(b, bt);
        let mut lower = Vec::with_capacity(bbt.col.len() / 2 + m);
        let mut diagonal = Vec::with_capacity(m);
        for i in 0..m {
            for (j, v) in bbt.row(i).filter(|&(j, _)| j >= i) {
                if j == i {
                    diagonal.push(lower.len());
                }
                lower.push(Triplet::new(j, i, *v));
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
fn normal_matrix(b: &Rows<f64>, bt: &Rows<f64>) -> Rows<f64> {
    let m = b.rows();
    let rows: Vec<Vec<(u32, f64)>> = (0..m)
        .into_par_iter()
        .with_min_len(64)
        .map_init(
            || (vec![0.0; m], vec![false; m]),
            |(acc, seen), i| {
                let mut touched: Vec<u32> = Vec::new();
                for (e, &bie) in b.row(i) {
                    for (j, &bje) in bt.row(e) {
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
    Rows::from_rows(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// A random sparse B (columns increasing in each row) whose last rows
    /// are sums of two earlier ones, so B Bᵀ is singular as the band's is.
    fn dependent_rows(m: usize, n: usize, dependent: usize) -> Vec<Vec<(u32, f64)>> {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut rows: Vec<Vec<(u32, f64)>> = (0..m)
            .map(|_| {
                let mut cols: Vec<u32> = (0..5).map(|_| (next() % n as u64) as u32).collect();
                cols.sort_unstable();
                cols.dedup();
                cols.into_iter().map(|j| (j, (next() % 2001) as f64 / 1000.0 - 1.0)).collect()
            })
            .collect();
        for k in 0..dependent {
            let mut sum = DMatrix::<f64>::zeros(1, n);
            for &(j, v) in rows[k].iter().chain(&rows[k + 1]) {
                sum[j as usize] += v;
            }
            rows.push((0..n).filter(|&j| sum[j] != 0.0).map(|j| (j as u32, sum[j])).collect());
        }
        rows
    }

    fn dense(rows: &[Vec<(u32, f64)>], n: usize) -> DMatrix<f64> {
        let mut b = DMatrix::zeros(rows.len(), n);
        for (i, row) in rows.iter().enumerate() {
            for &(j, v) in row {
                b[(i, j as usize)] = v;
            }
        }
        b
    }

    #[test]
    fn the_preconditioned_solve_finds_the_least_norm_solution_of_consistent_dependent_conditions() {
        let (m, n) = (40, 90);
        let rows = dependent_rows(m, n, 4);
        let b = dense(&rows, n);
        let system = BandSystem::new(Rows::from_rows(rows.clone()), n);
        // A right-hand side B x that the conditions can meet, two components.
        let x: Vec<Vector<2>> =
            (0..n).map(|e| Vector::<2>::new((e as f64 * 0.37).sin(), (e as f64 * 0.11).cos())).collect();
        let mut rhs = vec![0.0; rows.len() * 2];
        for j in 0..2 {
            let r = &b * nalgebra::DVector::from_iterator(n, x.iter().map(|v| v[j]));
            for i in 0..rows.len() {
                rhs[i * 2 + j] = r[i];
            }
        }
        let (u, iterations) = system.solve::<2>(&rhs).expect("consistent conditions are met");
        let pinv = b.clone().pseudo_inverse(1e-12).unwrap();
        for j in 0..2 {
            let r = nalgebra::DVector::from_iterator(rows.len(), (0..rows.len()).map(|i| rhs[i * 2 + j]));
            let uj = nalgebra::DVector::from_iterator(n, u.iter().map(|v| v[j]));
            let least_norm = &pinv * &r;
            assert!((&b * &uj - &r).norm() <= 1e-12 * r.norm(), "component {j}: conditions missed");
            assert!(
                (&uj - &least_norm).norm() <= 1e-9 * least_norm.norm(),
                "component {j}: not the least-norm solution ({:e} off)",
                (&uj - &least_norm).norm() / least_norm.norm()
            );
        }
        // The factor makes the operator's spectrum cluster at one.
        assert!(iterations <= 10, "{iterations} iterations");
    }

    #[test]
    fn conditions_that_cannot_all_be_met_are_left_to_the_caller() {
        let n = 90;
        let mut rows = dependent_rows(40, n, 0);
        rows.push(rows[3].clone());
        let b = dense(&rows, n);
        let system = BandSystem::new(Rows::from_rows(rows.clone()), n);
        let x = nalgebra::DVector::from_fn(n, |e, _| (e as f64).sin());
        let mut rhs: Vec<f64> = (&b * x).iter().copied().collect();
        // The copy of row 3 asks for another value: no u meets both.
        *rhs.last_mut().unwrap() += 1.0;
        assert!(system.solve::<1>(&rhs).is_none());
    }

    #[test]
    fn a_transpose_keeps_every_entry_and_its_place() {
        let rows = dependent_rows(30, 50, 3);
        let a = Rows::from_rows(rows.clone());
        let (t, from) = a.transpose(50);
        let (back, _) = t.transpose(a.rows());
        assert_eq!((&back.start, &back.col, &back.val), (&a.start, &a.col, &a.val));
        for j in 0..t.rows() {
            for (e, (i, &v)) in (t.start[j]..t.start[j + 1]).zip(t.row(j)) {
                assert_eq!((a.val[from[e]], a.row(i).any(|(c, _)| c == j)), (v, true));
            }
        }
    }
}
