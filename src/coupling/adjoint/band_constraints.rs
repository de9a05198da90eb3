//! The band correction's conditions: the nominal operator's sums, the
//! constraints on the band's entries and their least-norm fit, each row
//! then met exactly by its smallest change.

use super::band::{BandInput, Kinematics, NominalRow};
use super::band_solver::BandSystem;
use super::sparse::Rows;
use crate::math::{Matrix, Vector};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// The nominal operator's row sums and moments and its column sums, over
/// every row (in terms of v), and its entries that touch the band.
pub(super) struct Nominal<const D: usize> {
    entries: BTreeMap<(u32, u32), Vector<D>>,
    col_sum: Vec<Vector<D>>,
    trans: Vec<Vector<D>>,
    moment: Vec<Matrix<D>>,
}

/// Nominal rows formed at once (their entries are held until summed).
const ROWS_AT_ONCE: usize = 512;

impl<const D: usize> Nominal<D> {
    pub(super) fn of(inp: &BandInput<'_, D>, band: &[bool], rows: impl Fn(usize) -> NominalRow<D> + Sync) -> Self {
        let (n, h) = (inp.x.len(), inp.reach);
        let mut entries: BTreeMap<(u32, u32), Vector<D>> = BTreeMap::new();
        let mut col_sum = vec![Vector::<D>::zeros(); n];
        let mut trans = vec![Vector::<D>::zeros(); n];
        let mut moment = vec![Matrix::<D>::zeros(); n];
        // Rows are formed in parallel a chunk at a time and summed in row
        // order, so the sums keep their bits on any number of threads.
        let mut formed: Vec<NominalRow<D>> = Vec::new();
        for p in 0..n {
            if p % ROWS_AT_ONCE == 0 {
                let chunk = p..(p + ROWS_AT_ONCE).min(n);
                formed = chunk.into_par_iter().map(&rows).collect();
                formed.reverse();
            }
            let row = formed.pop().expect("a chunk holds every row of its range");
            trans[p] += row.prescribed.0;
            moment[p] += row.prescribed.1;
            for (q, g) in row.entries {
                let qu = q as usize;
                if g.amax() * h <= 1e-13 {
                    continue;
                }
                trans[p] += g;
                moment[p] += inp.x[qu] * g.transpose();
                col_sum[qu] += g * inp.volume[p];
                if band[p] || band[qu] {
                    entries.insert((p as u32, q), g);
                }
            }
            // A band row's own entry is the correction's to change even
            // where it cancels: SPH's −Σ g is zero in a symmetric
            // neighbourhood, and without it the last SPH particle before
            // material points that do not read it (the affine transfer's)
            // keeps one entry in its column, fixed by that row's
            // conditions, and no way to balance the force on it.
            if band[p] {
                entries.entry((p as u32, p as u32)).or_insert_with(Vector::zeros);
            }
        }
        Self { entries, col_sum, trans, moment }
    }
}

/// The correction's constraints on the band's entries: per row D
/// (translation) + D² (moment), then per constrained column D, with the
/// entries δg scaled by h and positions in units of h.
pub(super) struct Constraints<const D: usize> {
    pub keys: Vec<(u32, u32)>,
    rows: Vec<u32>,
    /// Constraint rows of the row conditions; `m` in all.
    nr: usize,
    pub m: usize,
    pub rhs: Vec<f64>,
    /// Per entry: row, translation weight t_q, scaled moment arm, scaled
    /// volume of the row particle, correction column.
    coef: Vec<(usize, f64, Vector<D>, f64, usize)>,
    per: usize,
    row_start: Vec<usize>,
    by_k: Vec<Vec<usize>>,
    kmap: Vec<Vec<(usize, f64)>>,
    kmap_t: Vec<Vec<(usize, f64)>>,
    /// The scalar constraint matrix and its preconditioner.
    system: BandSystem,
}

impl<const D: usize> Constraints<D> {
    pub(super) fn assemble(inp: &BandInput<'_, D>, nominal: &Nominal<D>) -> Self {
        let Nominal { entries, col_sum, trans, moment } = nominal;
        let h = inp.reach;
        let vref = inp.spacing.powi(D as i32);
        let keys: Vec<(u32, u32)> = entries.keys().copied().collect();
        let mut rows: Vec<u32> = keys.iter().map(|k| k.0).collect();
        rows.dedup();
        let row_index: BTreeMap<u32, usize> = rows.iter().enumerate().map(|(i, &p)| (p, i)).collect();
        // Correction columns q (in terms of w) and the rows of K they read.
        let mut kcols: Vec<u32> = keys.iter().map(|k| k.1).collect();
        kcols.sort_unstable();
        kcols.dedup();
        let kcol_index: BTreeMap<u32, usize> = kcols.iter().enumerate().map(|(i, &q)| (q, i)).collect();
        let kin: Vec<Kinematics<D>> = kcols
            .iter()
            .map(|&q| match inp.kinematics {
                Some(k) => k(q as usize),
                None => Kinematics::own(q as usize),
            })
            .collect();
        // Constrained columns r (in terms of v): every particle some K row reaches.
        let mut cols: Vec<u32> = kin.iter().flat_map(|k| k.free.iter().map(|e| e.0)).collect();
        cols.sort_unstable();
        cols.dedup();
        let col_index: BTreeMap<u32, usize> = cols.iter().enumerate().map(|(i, &q)| (q, i)).collect();
        let kmap: Vec<Vec<(usize, f64)>> =
            kin.iter().map(|k| k.free.iter().map(|&(c, w)| (col_index[&c], w)).collect()).collect();
        // Kinematic translation and position of each correction column:
        // w of v = Gx + c is G x̄_q + c t_q.
        let kin: Vec<(f64, Vector<D>)> = kin
            .iter()
            .map(|k| k.free.iter().fold(k.prescribed, |(t, x), &(c, w)| (t + w, x + inp.x[c as usize] * w)))
            .collect();
        // Constraint vector layout: per row D (translation) + D² (moment), then per column D.
        let nr = rows.len() * (D + D * D);
        let m = nr + cols.len() * D;
        let mut rhs = vec![0.0; m];
        // Rows: SPH rows are made linear-exact (their corrected gradient already
        // is, up to round-off); grid rows keep their moments, which are those of
        // pure MPM (one-sided at a free surface, exact inside).
        for (i, &p) in rows.iter().enumerate() {
            let p = p as usize;
            if !inp.exact_rows[p] {
                continue;
            }
            let base = i * (D + D * D);
            // Scaled: u = δg·h, positions in units of h.
            for j in 0..D {
                rhs[base + j] = -trans[p][j] * h;
            }
            let mom = moment[p] - inp.x[p] * trans[p].transpose();
            for d in 0..D {
                for j in 0..D {
                    let target = if d == j { 1.0 } else { 0.0 };
                    rhs[base + D + d * D + j] = target - mom[(d, j)];
                }
            }
        }
        for (k, &q) in cols.iter().enumerate() {
            for j in 0..D {
                rhs[nr + k * D + j] = (inp.column_target[q as usize][j] - col_sum[q as usize][j]) * h / vref;
            }
        }
        // Per entry: row, translation weight t_q, scaled moment arm (x̄_q − x_p t_q)/h,
        // scaled volume of the row particle, correction column.
        let coef: Vec<(usize, f64, Vector<D>, f64, usize)> = keys
            .iter()
            .map(|&(p, q)| {
                let pu = p as usize;
                let k = kcol_index[&q];
                let (t, xq) = kin[k];
                (row_index[&p], t, (xq - inp.x[pu] * t) / h, inp.volume[pu] / vref, k)
            })
            .collect();
        let nk = kcols.len();
        // A: entries → constraints; Aᵀ: constraints → entries. Both are gathers
        // (each output summed by one task, in a fixed order), so the solve is
        // parallel and gives the same bits on any number of threads.
        let per = D + D * D;
        let mut row_start = vec![0usize; rows.len() + 1];
        for &(ri, ..) in &coef {
            row_start[ri + 1] += 1;
        }
        for i in 0..rows.len() {
            row_start[i + 1] += row_start[i];
        }
        let mut by_k: Vec<Vec<usize>> = vec![Vec::new(); nk];
        for (e, c) in coef.iter().enumerate() {
            by_k[c.4].push(e);
        }
        let mut kmap_t: Vec<Vec<(usize, f64)>> = vec![Vec::new(); cols.len()];
        for (k, r) in kmap.iter().enumerate() {
            for &(ci, w) in r {
                kmap_t[ci].push((k, w));
            }
        }
        let system = scalar_system(rows.len(), &coef, &row_start, &by_k, &kmap, &kmap_t);
        Self { keys, rows, nr, m, rhs, coef, per, row_start, by_k, kmap, kmap_t, system }
    }

    /// A: entries → constraints. A and Aᵀ are gathers (each output summed by
    /// one task, in a fixed order), so the solve is parallel and gives the
    /// same bits on any number of threads.
    pub(super) fn apply_a(&self, u: &[Vector<D>], out: &mut [f64]) {
        let (row_out, col_out) = out.split_at_mut(self.nr);
        row_out.par_chunks_mut(self.per).enumerate().with_min_len(64).for_each(|(ri, o)| {
            o.iter_mut().for_each(|x| *x = 0.0);
            for e in self.row_start[ri]..self.row_start[ri + 1] {
                let (_, t, dx, _, _) = self.coef[e];
                for j in 0..D {
                    o[j] += t * u[e][j];
                    for d in 0..D {
                        o[D + d * D + j] += dx[d] * u[e][j];
                    }
                }
            }
        });
        let c: Vec<Vector<D>> = self
            .by_k
            .par_iter()
            .with_min_len(64)
            .map(|es| es.iter().fold(Vector::<D>::zeros(), |acc, &e| acc + u[e] * self.coef[e].3))
            .collect();
        col_out.par_chunks_mut(D).zip(self.kmap_t.par_iter()).with_min_len(64).for_each(|(o, ks)| {
            o.iter_mut().for_each(|x| *x = 0.0);
            for &(k, w) in ks {
                for j in 0..D {
                    o[j] += w * c[k][j];
                }
            }
        });
    }

    /// Aᵀ: constraints → entries.
    fn apply_at(&self, lam: &[f64], out: &mut [Vector<D>]) {
        let mu: Vec<Vector<D>> = self
            .kmap
            .par_iter()
            .with_min_len(64)
            .map(|r| {
                let mut m = Vector::<D>::zeros();
                for &(ci, w) in r {
                    for j in 0..D {
                        m[j] += w * lam[self.nr + ci * D + j];
                    }
                }
                m
            })
            .collect();
        out.par_iter_mut().zip(self.coef.par_iter()).with_min_len(256).for_each(|(o, &(ri, t, dx, vol, k))| {
            let base = ri * self.per;
            let mut u = Vector::<D>::zeros();
            for j in 0..D {
                u[j] = t * lam[base + j];
                for d in 0..D {
                    u[j] += dx[d] * lam[base + D + d * D + j];
                }
            }
            *o = u + mu[k] * vol;
        });
    }

    /// The entries δg and the iterations taken: the least-squares fit of
    /// every condition, then each row's conditions restored exactly by the
    /// smallest change of that row (a no-op, to round-off, when the
    /// fit met them). A rigid or linear motion must strain the band as it
    /// strains the body whether or not every column condition can be met
    /// too (a free surface crossing the band, a region thinner than the band
    /// as re-typing leaves behind): left in the compromise, the misfit would
    /// strain a uniformly moving body at a rate ~ misfit · |v| / h and let
    /// the forces on a turning body exert a torque.
    ///
    /// The fit is the least-norm δg that meets every condition, found by
    /// the preconditioned solve ([`BandSystem::solve`]). Where the
    /// conditions cannot all be met, the least-squares solution of the
    /// nearly dependent ones has large entries; there the fit is CGLS from
    /// zero stopped where the misfit stops falling, which fits only the
    /// well-determined combinations.
    pub(super) fn solve(&self) -> (Vec<Vector<D>>, usize) {
        let (mut u, iterations) = match self.system.solve::<D>(&self.scalar_rhs()) {
            Some(met) => met,
            None => {
                let apply = |y: &[Vector<D>], out: &mut [f64]| self.apply_a(y, out);
                let apply_t = |r: &[f64], out: &mut [Vector<D>]| self.apply_at(r, out);
                cgls(self.keys.len(), &self.rhs, apply, apply_t)
            }
        };
        self.meet_rows(&self.row_grams(), &mut u);
        (u, iterations)
    }

    /// The right-hand sides in the scalar system's layout: per scalar
    /// constraint (each row's translation and D moments, then each column)
    /// its D components.
    fn scalar_rhs(&self) -> Vec<f64> {
        let per = self.per;
        let mut out = Vec::with_capacity(self.m);
        for ri in 0..self.rows.len() {
            out.extend_from_slice(&self.rhs[ri * per..ri * per + D]);
            for d in 0..D {
                out.extend_from_slice(&self.rhs[ri * per + D + d * D..ri * per + D + (d + 1) * D]);
            }
        }
        out.extend_from_slice(&self.rhs[self.nr..]);
        out
    }

    /// The pseudo-inverse of every row's Gram matrix (see [`least_change`]).
    fn row_grams(&self) -> Vec<nalgebra::Matrix4<f64>> {
        (0..self.rows.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|ri| row_gram((self.row_start[ri]..self.row_start[ri + 1]).map(|e| (self.coef[e].1, self.coef[e].2))))
            .collect()
    }

    /// Change every row's entries `u` by the smallest amount that meets its
    /// conditions.
    fn meet_rows(&self, grams: &[nalgebra::Matrix4<f64>], u: &mut [Vector<D>]) {
        let (row_start, coef, rhs, per) = (&self.row_start, &self.coef, &self.rhs, self.per);
        let fixes: Vec<Vec<Vector<D>>> = (0..self.rows.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|ri| {
                let es = row_start[ri]..row_start[ri + 1];
                let mut target = RowTarget::<D>::zeros();
                for j in 0..D {
                    target[(0, j)] = rhs[ri * per + j];
                    for d in 0..D {
                        target[(1 + d, j)] = rhs[ri * per + D + d * D + j];
                    }
                }
                let arms = es.clone().map(|e| (coef[e].1, coef[e].2));
                least_change(&grams[ri], arms, es.map(|e| u[e]), &target)
            })
            .collect();
        for (ri, fix) in fixes.into_iter().enumerate() {
            for (e, f) in (row_start[ri]..row_start[ri + 1]).zip(fix) {
                u[e] += f;
            }
        }
    }
}

/// The most plain iterations' worth of work that forming B Bᵀ may cost.
/// A band that is thin in conditions (a curve in 2-D) costs a few dozen
/// and saves thousands; where every entry reaches hundreds of columns (a
/// 3-D band under grid kinematics) B Bᵀ and its factor fill up, cost more
/// time and memory than the plain iterations, and the solve goes without.
const PRODUCT_IN_ITERATIONS: f64 = 64.0;

/// The scalar constraint matrix B (the same for every velocity component):
/// per row its translation Σ_e t_e u_e and moments Σ_e dx_e u_e, then per
/// column Σ w vol u over the entries of the correction columns that read it.
fn scalar_system<const D: usize>(
    rows: usize,
    coef: &[(usize, f64, Vector<D>, f64, usize)],
    row_start: &[usize],
    by_k: &[Vec<usize>],
    kmap: &[Vec<(usize, f64)>],
    kmap_t: &[Vec<(usize, f64)>],
) -> BandSystem {
    // Each entry's column of B holds its row's 1 + D conditions and the
    // columns its kinematics reach; forming B Bᵀ costs the sum of their
    // squares, one plain iteration the sum of their lengths.
    let per_entry = |c: &(usize, f64, Vector<D>, f64, usize)| (1 + D + kmap[c.4].len()) as f64;
    let nnz: f64 = coef.iter().map(per_entry).sum();
    let product: f64 = coef.iter().map(|c| per_entry(c).powi(2)).sum();
    if product > PRODUCT_IN_ITERATIONS * nnz {
        return BandSystem::unpreconditioned();
    }
    let mut b: Vec<Vec<(u32, f64)>> = Vec::with_capacity(rows * (1 + D) + kmap_t.len());
    for ri in 0..rows {
        let es = row_start[ri]..row_start[ri + 1];
        b.push(es.clone().map(|e| (e as u32, coef[e].1)).collect());
        for d in 0..D {
            b.push(es.clone().map(|e| (e as u32, coef[e].2[d])).collect());
        }
    }
    b.par_extend(kmap_t.par_iter().map(|ks| {
        let mut row: Vec<(u32, f64)> =
            ks.iter().flat_map(|&(k, w)| by_k[k].iter().map(move |&e| (e as u32, w * coef[e].3))).collect();
        row.sort_unstable_by_key(|e| e.0);
        row
    }));
    BandSystem::new(Rows::from_rows(b), coef.len())
}

/// CGLS (conjugate gradients on the normal equations AᵀA y = Aᵀr, from zero)
/// for `n` unknowns, A by `apply` and Aᵀ by `apply_t`: the least-norm y that
/// meets consistent equations, or the least-squares compromise of
/// inconsistent ones (never diverging). The solution and the iterations taken.
fn cgls<const D: usize>(
    n: usize,
    rhs: &[f64],
    apply: impl Fn(&[Vector<D>], &mut [f64]),
    apply_t: impl Fn(&[f64], &mut [Vector<D>]),
) -> (Vec<Vector<D>>, usize) {
    let m = rhs.len();
    let mut u = vec![Vector::<D>::zeros(); n];
    let mut r = rhs.to_vec();
    let mut sdir = vec![Vector::<D>::zeros(); n];
    apply_t(&r, &mut sdir);
    let mut pdir = sdir.clone();
    let norm2 = |v: &[Vector<D>]| v.iter().map(|x| x.norm_squared()).sum::<f64>();
    let mut gamma = norm2(&sdir);
    let g0 = gamma.sqrt().max(f64::MIN_POSITIVE);
    let mut q = vec![0.0; m];
    let mut iterations = 0;
    // ‖r‖² falls monotonically. Equations that cannot all be met leave it
    // on a plateau, the least-squares misfit, which the normal residual
    // approaches only slowly: stop when a window of iterations has lowered
    // it by less than a part in 10⁶.
    const WINDOW: usize = 100;
    let mut rr_window = f64::INFINITY;
    for it in 0..(20 * m).max(200) {
        if gamma.sqrt() <= 1e-14 * g0 {
            break;
        }
        if it % WINDOW == 0 {
            let rr: f64 = r.iter().map(|x| x * x).sum();
            if rr > (1.0 - 1e-6) * rr_window {
                break;
            }
            rr_window = rr;
        }
        apply(&pdir, &mut q);
        let qq: f64 = q.iter().map(|x| x * x).sum();
        if qq <= 0.0 {
            break;
        }
        let alpha = gamma / qq;
        u.par_iter_mut().zip(&pdir).with_min_len(4096).for_each(|(u, p)| *u += p * alpha);
        r.par_iter_mut().zip(&q).with_min_len(4096).for_each(|(r, q)| *r -= alpha * q);
        apply_t(&r, &mut sdir);
        let gamma_new = norm2(&sdir);
        let beta = gamma_new / gamma;
        pdir.par_iter_mut().zip(&sdir).with_min_len(4096).for_each(|(p, s)| *p = s + *p * beta);
        gamma = gamma_new;
        iterations = it + 1;
    }
    (u, iterations)
}

/// A row's targets: translation (row 0) and moment (rows 1..=D) by component.
pub(super) type RowTarget<const D: usize> = nalgebra::SMatrix<f64, 4, D>;

/// The row vectors a_e = (t_e, dx_e) of a row's conditions, padded to four.
pub(super) fn arm_vector<const D: usize>((t, dx): (f64, Vector<D>)) -> nalgebra::Vector4<f64> {
    nalgebra::Vector4::from_fn(|k, _| {
        if k == 0 {
            t
        } else if k <= D {
            dx[k - 1]
        } else {
            0.0
        }
    })
}

/// The pseudo-inverse of Σ_e a_e a_eᵀ over a row's arms (zero for a row
/// without weight; directions the arms do not span are left out).
pub(super) fn row_gram<const D: usize>(arms: impl Iterator<Item = (f64, Vector<D>)>) -> nalgebra::Matrix4<f64> {
    let mut gram = nalgebra::Matrix4::<f64>::zeros();
    for arm in arms {
        let ae = arm_vector(arm);
        gram += ae * ae.transpose();
    }
    let scale = gram.amax();
    (scale > 0.0).then(|| gram.pseudo_inverse(1e-12 * scale).ok()).flatten().unwrap_or_else(nalgebra::Matrix4::zeros)
}

/// The smallest change of a row's entries u_e (weights t_e, moment arms
/// dx_e) after which Σ_e t_e u_e is `target` row 0 and Σ_e dx_e ⊗ u_e its
/// rows 1..=D: component j changes by a_e · λ_j, a_e = (t_e, dx_e), with
/// λ_j = `gram` (the pseudo-inverse of Σ_e a_e a_eᵀ, [`row_gram`]) times the misfit.
fn least_change<const D: usize>(
    gram: &nalgebra::Matrix4<f64>,
    arms: impl Iterator<Item = (f64, Vector<D>)> + Clone,
    u: impl Iterator<Item = Vector<D>>,
    target: &RowTarget<D>,
) -> Vec<Vector<D>> {
    let lambda = row_lambda(gram, arms.clone(), u, target);
    arms.map(|arm| lambda.transpose() * arm_vector(arm)).collect()
}

/// The λ of [`least_change`] (one column per velocity component).
pub(super) fn row_lambda<const D: usize>(
    gram: &nalgebra::Matrix4<f64>,
    arms: impl Iterator<Item = (f64, Vector<D>)>,
    u: impl Iterator<Item = Vector<D>>,
    target: &RowTarget<D>,
) -> RowTarget<D> {
    let mut misfit = *target;
    for (arm, ue) in arms.zip(u) {
        misfit -= arm_vector(arm) * ue.transpose();
    }
    gram * misfit
}
