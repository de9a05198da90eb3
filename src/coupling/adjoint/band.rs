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
//! equations) in the initial configuration, and works for any dimension and
//! interface shape. The result is a fixed sparse operator added to the nominal
//! one at every evaluation, so forces stay its exact adjoint.
//!
//! With grid kinematics the correction reads the velocities particles move
//! with, w = K v (a material point's grid velocity), so it cannot see MPM's
//! null space either: rows are linear-exact in w, and the column conditions,
//! which are about forces on particles, are imposed on the routed operator
//! δg K (columns through Kᵀ).

use crate::math::{Matrix, Vector};
use crate::particles::Scheme;
use crate::sph::neighbors::NeighborList;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// A fixed sparse correction δg of the strain-rate operator.
#[derive(Clone, Debug, Default)]
pub struct BandCorrection<const D: usize> {
    /// The entries δgₚq by row p.
    rows: Compressed<D>,
    /// The same entries by column q.
    cols: Compressed<D>,
    /// What the solve achieved.
    pub report: CorrectionReport,
}

/// Sparse entries in compressed rows over every particle: those of particle
/// a are `start[a]..start[a + 1]`, each the other particle and δg. Most
/// particles have none; one row per particle lets the sums run as parallel
/// gathers, each particle's in one fixed order.
#[derive(Clone, Debug, Default)]
struct Compressed<const D: usize> {
    start: Vec<usize>,
    other: Vec<u32>,
    g: Vec<Vector<D>>,
}

impl<const D: usize> Compressed<D> {
    /// From entries (a, b, δg) sorted by a, for `n` particles.
    fn new(n: usize, entries: impl Iterator<Item = (u32, u32, Vector<D>)>) -> Self {
        let mut c = Self { start: vec![0; n + 1], other: Vec::new(), g: Vec::new() };
        for (a, b, g) in entries {
            c.start[a as usize + 1] += 1;
            c.other.push(b);
            c.g.push(g);
        }
        for a in 0..n {
            c.start[a + 1] += c.start[a];
        }
        c
    }

    /// Particle a's entries.
    #[inline]
    fn of(&self, a: usize) -> impl Iterator<Item = (usize, &Vector<D>)> {
        let r = self.start[a]..self.start[a + 1];
        self.other[r.clone()].iter().map(|&b| b as usize).zip(&self.g[r])
    }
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
    /// L_p += Σ_q v_q ⊗ δgₚq.
    pub fn add_velocity_gradient(&self, v: &[Vector<D>], l: &mut [Matrix<D>]) {
        if self.rows.g.is_empty() {
            return;
        }
        l.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, lp)| {
            for (q, g) in self.rows.of(p) {
                *lp += v[q] * g.transpose();
            }
        });
    }
    /// dv_q/dt −= (1/m_q) Σₚ Vₚ σₚ δgₚq, given `vs[p] = Vₚ σₚ`.
    pub fn add_forces(&self, vs: &[Matrix<D>], mass: &[f64], accel: &mut [Vector<D>]) {
        if self.cols.g.is_empty() {
            return;
        }
        accel.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(q, aq)| {
            let mut f = Vector::<D>::zeros();
            for (p, g) in self.cols.of(q) {
                f += vs[p] * g;
            }
            // One division per particle, not one per entry.
            *aq -= f / mass[q];
        });
    }
}

/// Everything the solve needs to know about the particles.
pub struct BandInput<'a, const D: usize> {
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
pub fn solve<const D: usize>(inp: &BandInput<'_, D>, rows: impl Fn(usize) -> NominalRow<D>) -> BandCorrection<D> {
    let n = inp.x.len();
    let all = vec![true; n];
    let mut nl = NeighborList::default();
    nl.build(inp.x, &all, &all, inp.reach);
    let band: Vec<bool> = (0..n).map(|p| nl.of(p).iter().any(|&q| inp.scheme[q as usize] != inp.scheme[p])).collect();
    if !band.iter().any(|&b| b) {
        return BandCorrection::default();
    }
    let h = inp.reach;
    let sys = Constraints::assemble(inp, &Nominal::of(inp, &band, rows));
    let residual_before = sys.rhs.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let (mut u, iterations) = sys.cgls();
    sys.restore_translations(&mut u);
    let (keys, m, rhs) = (&sys.keys, sys.m, &sys.rhs);
    let mut check = vec![0.0; m];
    sys.apply_a(&u, &mut check);
    let residual_after = check.iter().zip(rhs.iter()).fold(0.0f64, |a, (c, r)| a.max((c - r).abs()));
    let mut by_row: Vec<(u32, u32, Vector<D>)> =
        keys.iter().zip(&u).filter(|(_, u)| u.amax() > 0.0).map(|(&(p, q), u)| (p, q, u / h)).collect();
    by_row.sort_by_key(|e| (e.0, e.1));
    let mut by_col = by_row.clone();
    by_col.sort_by_key(|e| (e.1, e.0));
    BandCorrection {
        rows: Compressed::new(n, by_row.iter().copied()),
        cols: Compressed::new(n, by_col.iter().map(|&(p, q, g)| (q, p, g))),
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

/// The nominal operator's row sums and moments and its column sums, over
/// every row (in terms of v), and its entries that touch the band.
struct Nominal<const D: usize> {
    entries: BTreeMap<(u32, u32), Vector<D>>,
    col_sum: Vec<Vector<D>>,
    trans: Vec<Vector<D>>,
    moment: Vec<Matrix<D>>,
}

impl<const D: usize> Nominal<D> {
    fn of(inp: &BandInput<'_, D>, band: &[bool], rows: impl Fn(usize) -> NominalRow<D>) -> Self {
        let (n, h) = (inp.x.len(), inp.reach);
        let mut entries: BTreeMap<(u32, u32), Vector<D>> = BTreeMap::new();
        let mut col_sum = vec![Vector::<D>::zeros(); n];
        let mut trans = vec![Vector::<D>::zeros(); n];
        let mut moment = vec![Matrix::<D>::zeros(); n];
        for p in 0..n {
            let row = rows(p);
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
        }
        Self { entries, col_sum, trans, moment }
    }
}

/// The correction's constraints on the band's entries: per row D
/// (translation) + D² (moment), then per constrained column D, with the
/// entries δg scaled by h and positions in units of h.
struct Constraints<const D: usize> {
    keys: Vec<(u32, u32)>,
    rows: Vec<u32>,
    /// Constraint rows of the row conditions; `m` in all.
    nr: usize,
    m: usize,
    rhs: Vec<f64>,
    /// Per entry: row, translation weight t_q, scaled moment arm, scaled
    /// volume of the row particle, correction column.
    coef: Vec<(usize, f64, Vector<D>, f64, usize)>,
    per: usize,
    row_start: Vec<usize>,
    by_k: Vec<Vec<usize>>,
    kmap: Vec<Vec<(usize, f64)>>,
    kmap_t: Vec<Vec<(usize, f64)>>,
}

impl<const D: usize> Constraints<D> {
    fn assemble(inp: &BandInput<'_, D>, nominal: &Nominal<D>) -> Self {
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
        Self { keys, rows, nr, m, rhs, coef, per, row_start, by_k, kmap, kmap_t }
    }

    /// A: entries → constraints. A and Aᵀ are gathers (each output summed by
    /// one task, in a fixed order), so the solve is parallel and gives the
    /// same bits on any number of threads.
    fn apply_a(&self, u: &[Vector<D>], out: &mut [f64]) {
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

    /// CGLS on the constraints: the entries δg and the iterations taken.
    fn cgls(&self) -> (Vec<Vector<D>>, usize) {
        let (m, rhs) = (self.m, &self.rhs);
        // CGLS: conjugate gradients on the normal equations AᵀA δ = Aᵀr, started
        // from zero. For consistent constraints it converges to the least-norm δ
        // that satisfies them all; for inconsistent ones (a band crowded by free
        // surfaces) to the least-squares compromise, and never diverges.
        let ne = self.keys.len();
        let mut u = vec![Vector::<D>::zeros(); ne];
        let mut r = rhs.clone();
        let mut sdir = vec![Vector::<D>::zeros(); ne];
        self.apply_at(&r, &mut sdir);
        let mut pdir = sdir.clone();
        let norm2 = |v: &[Vector<D>]| v.iter().map(|x| x.norm_squared()).sum::<f64>();
        let mut gamma = norm2(&sdir);
        let g0 = gamma.sqrt().max(f64::MIN_POSITIVE);
        let mut q = vec![0.0; m];
        let mut iterations = 0;
        // ‖r‖² falls monotonically. Constraints that cannot all be met leave it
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
            self.apply_a(&pdir, &mut q);
            let qq: f64 = q.iter().map(|x| x * x).sum();
            if qq <= 0.0 {
                break;
            }
            let alpha = gamma / qq;
            for e in 0..ne {
                u[e] += pdir[e] * alpha;
            }
            for i in 0..m {
                r[i] -= alpha * q[i];
            }
            self.apply_at(&r, &mut sdir);
            let gamma_new = norm2(&sdir);
            let beta = gamma_new / gamma;
            for e in 0..ne {
                pdir[e] = sdir[e] + pdir[e] * beta;
            }
            gamma = gamma_new;
            iterations = it + 1;
        }
        (u, iterations)
    }

    /// Restore each row's translation condition exactly (see below).
    fn restore_translations(&self, u: &mut [Vector<D>]) {
        let (rows, row_start, coef, rhs, per) = (&self.rows, &self.row_start, &self.coef, &self.rhs, self.per);
        // A translation must strain nothing and the forces must sum to zero,
        // whether or not every constraint could be met: when they cannot (a
        // region thinner than the band, as re-typing leaves behind) the
        // compromise spreads its misfit over the row sums too, and a uniform
        // motion then strains the body at a rate ~ misfit · |v| / h. So each
        // row's translation condition is restored exactly, by the smallest change
        // of that row (a no-op, to round-off, when the solve converged).
        for ri in 0..rows.len() {
            let es = row_start[ri]..row_start[ri + 1];
            let (mut sum, mut tt) = (Vector::<D>::zeros(), 0.0);
            for e in es.clone() {
                sum += u[e] * coef[e].1;
                tt += coef[e].1 * coef[e].1;
            }
            if tt > 0.0 {
                // The row's translation target (zero for rows that keep their moments).
                let target = Vector::<D>::from_fn(|j, _| rhs[ri * per + j]);
                let fix = (sum - target) / tt;
                for e in es {
                    u[e] -= fix * coef[e].1;
                }
            }
        }
    }
}
