//! Neighbour search through a cell index with cells of the kernel's support width.
//!
//! Particles are binned by a counting sort, and each particle's neighbours
//! are listed in ascending global id: one order whatever the thread count,
//! wherever the particles are stored and whenever the cell search last ran,
//! so sums over a list are bit-reproducible. Cost O(N).
//!
//! A Verlet list with a skin makes the binning rare: the cell search runs at
//! radius (1 + [`SKIN`]) h and is kept until some particle has moved half the
//! skin; in between, each evaluation only filters the kept candidate rows by
//! the true radius (in their stable order), which costs a distance per listed
//! pair. The lists that come out are exactly the pairs closer than the radius.

use crate::math::Vector;
use rayon::prelude::*;

/// Skin of the Verlet candidate lists, as a fraction of the search radius.
pub const SKIN: f64 = 0.15;

/// Neighbour lists in rows laid out like the Verlet candidate rows: the
/// neighbours of query `q` are `index[range(q)]`, the first entries of its
/// candidate row's slot (the rest of the slot is unused). Filtering a
/// candidate row in place this way costs one distance per candidate, where
/// packed rows would need a count and a second pass.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// One past the last neighbour of each row.
    end: Vec<usize>,
    /// Neighbour indices, in the candidate rows' slots.
    index: Vec<u32>,
    cell_of: Vec<usize>,
    order: Vec<u32>,
    cell_start: Vec<usize>,
    /// Work buffers (kept so that a search allocates nothing once sized).
    fill: Vec<usize>,
    counts: Vec<usize>,
    /// All-true flags of the one-sided build.
    all: Vec<bool>,
    verlet: Verlet,
}

/// The candidate rows at the skinned radius and what they were built for.
#[derive(Clone, Debug, Default)]
struct Verlet {
    start: Vec<usize>,
    index: Vec<u32>,
    /// Positions at the build, flattened (D per particle).
    x_ref: Vec<f64>,
    query: Vec<bool>,
    candidate: Vec<bool>,
    /// The `full` flags of a one-sided build (empty for a plain one).
    full: Vec<bool>,
    /// The ids of the build (empty: storage order).
    ids: Vec<u64>,
    radius: f64,
    builds: u64,
}

impl NeighborList {
    /// Neighbours of query `q`.
    #[inline]
    pub fn of(&self, q: usize) -> &[u32] {
        &self.index[self.range(q)]
    }

    /// Where the neighbours of query `q` are, in [`NeighborList::of`]'s
    /// storage and in any [`NeighborList::per_pair`] output.
    #[inline]
    pub fn range(&self, q: usize) -> std::ops::Range<usize> {
        self.verlet.start[q]..self.end[q]
    }

    /// A value for every listed pair, aligned with the lists' storage:
    /// `out[e] = f(a, b)` for entry e in [`NeighborList::range`]`(a)`,
    /// neighbour b of query a (in parallel over rows; `zero` fills new
    /// entries before they are written). For what several passes over the
    /// pairs would otherwise compute again, such as kernel gradients.
    pub fn per_pair<T: Send + Clone>(&self, out: &mut Vec<T>, zero: T, f: impl Fn(usize, usize) -> T + Sync) {
        out.resize(self.index.len(), zero);
        let n = self.end.len();
        fill_range(&self.verlet.start, 0, n, out, &mut [], &|a, row: &mut [T], _: &mut ()| {
            for (o, &b) in row.iter_mut().zip(self.of(a)) {
                *o = f(a, b as usize);
            }
        });
    }

    /// How many times the cell search has run (the rest were Verlet filters).
    pub fn searches(&self) -> u64 {
        self.verlet.builds
    }

    /// For every particle `a` with `query[a]`, list every other particle `b`
    /// with `candidate[b]` and |x_a − x_b| < radius. Non-query particles get
    /// empty rows. Rows are in a fixed order that depends on the positions at
    /// Rows list neighbours in ascending id, never in an order that depends
    /// on the thread count, the storage or the search: `ids` are the
    /// particles' global ids (`None`: storage is in id order,
    /// [`crate::particles::Particles::permuted_ids`]).
    pub fn build<const D: usize>(
        &mut self,
        x: &[Vector<D>],
        query: &[bool],
        candidate: &[bool],
        radius: f64,
        ids: Option<&[u64]>,
    ) {
        self.build_rule(x, query, candidate, &[], radius, ids);
    }

    /// Every particle is a query and a candidate, but a pair is listed only if
    /// one of the two is `full`: rows of `full` particles list all their
    /// neighbours, the other rows only their `full` neighbours. This is what
    /// a sum over pairs needs when a pair of two non-`full` particles adds
    /// nothing (two material points in an adjoint coupling), at the cost of
    /// the pairs that do.
    pub fn build_one_sided<const D: usize>(
        &mut self,
        x: &[Vector<D>],
        full: &[bool],
        radius: f64,
        ids: Option<&[u64]>,
    ) {
        assert_eq!(full.len(), x.len(), "one `full` flag per particle");
        let mut all = std::mem::take(&mut self.all);
        all.resize(x.len(), true);
        self.build_rule(x, &all, &all, full, radius, ids);
        self.all = all;
    }

    /// The candidate rows of [`NeighborList::build`] alone, without the
    /// filter by the true radius: row `q` ([`NeighborList::candidates`])
    /// holds every neighbour closer than `radius` and some farther ones, in
    /// the order the filtered row would have. For a single pass over the
    /// pairs that computes the distance anyway (the plain SPH sums): its own
    /// test `r² < radius²` then keeps exactly the filtered pairs, and the
    /// filter's pass is saved. The filtered rows ([`NeighborList::of`]) are
    /// gone until the next `build` (asking for one panics).
    pub fn build_candidates<const D: usize>(
        &mut self,
        x: &[Vector<D>],
        query: &[bool],
        candidate: &[bool],
        radius: f64,
        ids: Option<&[u64]>,
    ) {
        self.verlet_rows(x, query, candidate, &[], radius, ids);
        self.end.clear();
    }

    /// Candidates of query `q` after [`NeighborList::build_candidates`] (or
    /// any build): a superset of [`NeighborList::of`]`(q)` in the same order.
    #[inline]
    pub fn candidates(&self, q: usize) -> &[u32] {
        &self.verlet.index[self.verlet.start[q]..self.verlet.start[q + 1]]
    }

    /// Keep the Verlet candidate rows for `radius`, or search again when a
    /// particle has moved half the skin or the flags changed.
    fn verlet_rows<const D: usize>(
        &mut self,
        x: &[Vector<D>],
        query: &[bool],
        candidate: &[bool],
        full: &[bool],
        radius: f64,
        ids: Option<&[u64]>,
    ) {
        let skin = SKIN * radius;
        let v = &self.verlet;
        let valid = v.radius == radius + skin
            && v.x_ref.len() == D * x.len()
            && v.query == query
            && v.candidate == candidate
            && v.full == full
            && v.ids == ids.unwrap_or_default()
            && {
                // Two particles each moving less than skin/2 stay inside the candidate radius.
                let lim = 0.25 * skin * skin;
                x.par_iter()
                    .with_min_len(crate::PAR_MIN_LEN)
                    .enumerate()
                    .all(|(p, xp)| (0..D).map(|d| (xp[d] - v.x_ref[D * p + d]).powi(2)).sum::<f64>() < lim)
            };
        if !valid {
            self.search(x, query, candidate, full, radius + skin, ids);
            let v = &mut self.verlet;
            v.x_ref.clear();
            v.x_ref.extend(x.iter().flat_map(|p| p.iter().copied()));
            v.query.clear();
            v.query.extend_from_slice(query);
            v.candidate.clear();
            v.candidate.extend_from_slice(candidate);
            v.full.clear();
            v.full.extend_from_slice(full);
            v.ids.clear();
            v.ids.extend_from_slice(ids.unwrap_or_default());
            v.radius = radius + skin;
            v.builds += 1;
        }
    }

    /// [`NeighborList::build`] with the pair rule of
    /// [`NeighborList::build_one_sided`] when `full` is not empty.
    fn build_rule<const D: usize>(
        &mut self,
        x: &[Vector<D>],
        query: &[bool],
        candidate: &[bool],
        full: &[bool],
        radius: f64,
        ids: Option<&[u64]>,
    ) {
        self.verlet_rows(x, query, candidate, full, radius, ids);
        let v = &self.verlet;
        let n = x.len();
        let r2 = radius * radius;
        self.index.resize(v.index.len(), 0);
        self.end.resize(n, 0);
        fill_range(&v.start, 0, n, &mut self.index, &mut self.end, &|a, row: &mut [u32], end: &mut usize| {
            // Branch-free: every candidate is written at the next free place
            // and kept by advancing it (about a quarter of the candidates
            // fail, unpredictably).
            let mut k = 0;
            let xa = x[a];
            for (i, &b) in v.index[v.start[a]..v.start[a + 1]].iter().enumerate() {
                // k ≤ i always; the min tells the compiler the slot is in the row.
                row[k.min(i)] = b;
                k += usize::from((xa - x[b as usize]).norm_squared() < r2);
            }
            *end = v.start[a] + k;
        });
    }

    /// The cell search at `radius` into the Verlet rows.
    fn search<const D: usize>(
        &mut self,
        x: &[Vector<D>],
        query: &[bool],
        candidate: &[bool],
        full: &[bool],
        radius: f64,
        ids: Option<&[u64]>,
    ) {
        let n = x.len();
        self.verlet.start.clear();
        self.verlet.index.clear();
        if n == 0 {
            self.verlet.start.push(0);
            return;
        }
        let table = CellTable::fit(x, radius);
        let (cell_coord, linear, dims) = (|p: &Vector<D>| table.coord(p), |c| table.linear(c), table.dims);
        let n_cells: usize = dims.iter().product();
        self.cell_of.clear();
        self.cell_of.extend(x.iter().map(|p| linear(cell_coord(p))));
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.clear();
        self.order.resize(n, 0);
        let fill = &mut self.fill;
        fill.clone_from(&self.cell_start);
        for (p, &c) in self.cell_of.iter().enumerate() {
            self.order[fill[c]] = p as u32;
            fill[c] += 1;
        }
        let r2 = radius * radius;
        let every_pair = full.is_empty();
        let (order, cell_start) = (&self.order, &self.cell_start);
        let visit = |a: usize, f: &mut dyn FnMut(u32)| {
            let c = cell_coord(&x[a]);
            let span = 3usize.pow(D as u32);
            for k in 0..span {
                let mut rem = k;
                let mut nc = [0usize; D];
                let mut inside = true;
                for d in 0..D {
                    let off = (rem % 3) as i64 - 1;
                    rem /= 3;
                    let v = c[d] as i64 + off;
                    if v < 0 || v >= dims[d] as i64 {
                        inside = false;
                        break;
                    }
                    nc[d] = v as usize;
                }
                if !inside {
                    continue;
                }
                let cell = linear(nc);
                for &b in &order[cell_start[cell]..cell_start[cell + 1]] {
                    let bu = b as usize;
                    let listed = candidate[bu] && (every_pair || full[a] || full[bu]);
                    if bu != a && listed && (x[a] - x[bu]).norm_squared() < r2 {
                        f(b);
                    }
                }
            }
        };
        let (start, index) = (&mut self.verlet.start, &mut self.verlet.index);
        let count = |a: usize| {
            let mut k = 0;
            if query[a] {
                visit(a, &mut |_| k += 1);
            }
            k
        };
        fill_rows(start, index, &mut self.counts, n, count, |a, row| {
            if query[a] {
                let mut k = 0;
                visit(a, &mut |b| {
                    row[k] = b;
                    k += 1;
                });
                // Cell by cell the order would depend on where the cell
                // table starts, which moves with the particles.
                match ids {
                    Some(id) => row.sort_unstable_by_key(|&b| id[b as usize]),
                    None => row.sort_unstable(),
                }
            }
        });
    }
}

/// The cells of a search: a box over the points, cut into cells at least
/// one search radius wide.
struct CellTable<const D: usize> {
    lo: Vector<D>,
    cell: f64,
    dims: [usize; D],
}

impl<const D: usize> CellTable<D> {
    fn fit(x: &[Vector<D>], radius: f64) -> Self {
        let n = x.len();
        let mut lo = x[0];
        let mut hi = x[0];
        for p in x {
            for d in 0..D {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        // A body blown apart (or a non-finite position, which the step then
        // reports) would ask for a huge cell table, so cells widen until the
        // table has at most 8n + 64 entries: the search stays correct, only
        // slower.
        let limit = (8 * n + 64) as f64;
        let mut cell = radius;
        loop {
            let total: f64 = (0..D).map(|d| ((hi[d] - lo[d]) / cell).floor() + 1.0).product();
            if total.is_finite() && total <= limit {
                break;
            }
            cell = if total.is_finite() { cell * 2.0 } else { f64::MAX };
            if cell == f64::MAX {
                break;
            }
        }
        let mut dims = [1usize; D];
        for d in 0..D {
            let k = ((hi[d] - lo[d]) / cell).floor();
            dims[d] = if k.is_finite() { k as usize + 1 } else { 1 };
        }
        Self { lo, cell, dims }
    }

    /// The cell holding `p`, clamped to the table.
    #[inline]
    fn coord(&self, p: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for d in 0..D {
            // `as usize` maps NaN and negatives to 0.
            c[d] = (((p[d] - self.lo[d]) / self.cell).floor() as usize).min(self.dims[d] - 1);
        }
        c
    }

    /// The linear index of a cell.
    #[inline]
    fn linear(&self, c: [usize; D]) -> usize {
        let mut k = 0;
        for d in (0..D).rev() {
            k = k * self.dims[d] + c[d];
        }
        k
    }
}

/// Compressed rows: `count(a)` entries for row `a`, written by `fill(a, row)`;
/// both run in parallel over rows, each row written by one call, so the result
/// does not depend on the thread count.
fn fill_rows(
    start: &mut Vec<usize>,
    index: &mut Vec<u32>,
    counts: &mut Vec<usize>,
    n: usize,
    count: impl Fn(usize) -> usize + Sync,
    fill: impl Fn(usize, &mut [u32]) + Sync,
) {
    counts.resize(n, 0);
    counts.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(a, c)| *c = count(a));
    start.clear();
    start.reserve(n + 1);
    start.push(0);
    for c in counts.iter() {
        let last = *start.last().expect("start is never empty");
        start.push(last + c);
    }
    index.resize(start[n], 0);
    fill_range(start, 0, n, index, &mut [], &|a, row: &mut [u32], _: &mut ()| fill(a, row));
}

/// Rows `lo..hi`, whose entries are `index` (the slice from `start[lo]`) and
/// whose per-row values are `per_row` (from row `lo`; empty for none), split
/// in halves and filled in parallel (no list of row slices to allocate).
fn fill_range<T: Send, R: Send + Default>(
    start: &[usize],
    lo: usize,
    hi: usize,
    index: &mut [T],
    per_row: &mut [R],
    fill: &(impl Fn(usize, &mut [T], &mut R) + Sync),
) {
    if hi - lo <= crate::PAR_MIN_LEN {
        let mut rest = index;
        for a in lo..hi {
            let (row, tail) = rest.split_at_mut(start[a + 1] - start[a]);
            match per_row.get_mut(a - lo) {
                Some(r) => fill(a, row, r),
                None => fill(a, row, &mut R::default()),
            }
            rest = tail;
        }
        return;
    }
    let mid = lo + (hi - lo) / 2;
    let (left, right) = index.split_at_mut(start[mid] - start[lo]);
    let (pl, pr) = per_row.split_at_mut((mid - lo).min(per_row.len()));
    rayon::join(|| fill_range(start, lo, mid, left, pl, fill), || fill_range(start, mid, hi, right, pr, fill));
}

/// Pairing (the tensile instability) as one number: the smallest ratio, over
/// the particles `who`, of a particle's nearest-neighbour distance (among
/// `who`, within `h`) in `x` to the one in `reference`. 1 when nothing has
/// moved closer; a pair clumping together drives it towards 0. The
/// reference, not the lattice spacing, because cells cut by a curved
/// surface start closer than a spacing.
pub fn nearest_neighbour_ratio<const D: usize>(x: &[Vector<D>], reference: &[Vector<D>], who: &[bool], h: f64) -> f64 {
    let nearest = |x: &[Vector<D>]| -> Vec<f64> {
        let mut nl = NeighborList::default();
        nl.build(x, who, who, h, None);
        (0..x.len())
            .map(|p| {
                if !who[p] {
                    return f64::INFINITY;
                }
                nl.of(p).iter().map(|&b| (x[p] - x[b as usize]).norm()).fold(f64::INFINITY, f64::min)
            })
            .collect()
    };
    let (now, initial) = (nearest(x), nearest(reference));
    (0..x.len())
        .filter(|&p| who[p] && initial[p].is_finite())
        .map(|p| now[p] / initial[p])
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in [0, 1) from a fixed seed (a 64-bit LCG).
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn matches_all_pairs_search() {
        let mut rnd = uniform(7);
        let x: Vec<Vector<2>> = (0..500).map(|_| Vector::<2>::new(rnd(), 0.5 * rnd())).collect();
        let query: Vec<bool> = (0..500).map(|i| i % 3 != 0).collect();
        let mut nl = NeighborList::default();
        let cand: Vec<bool> = (0..500).map(|i| i % 5 != 1).collect();
        nl.build(&x, &query, &cand, 0.07, None);
        for a in 0..x.len() {
            let mut got: Vec<u32> = nl.of(a).to_vec();
            got.sort();
            let want: Vec<u32> = if query[a] {
                (0..x.len() as u32)
                    .filter(|&b| b as usize != a && cand[b as usize] && (x[a] - x[b as usize]).norm() < 0.07)
                    .collect()
            } else {
                vec![]
            };
            assert_eq!(got, want, "particle {a}");
        }
    }

    /// A one-sided build lists exactly the pairs with a `full` member, and
    /// keeps doing so through the Verlet filter as particles move.
    #[test]
    fn one_sided_lists_pairs_with_a_full_member() {
        let mut rnd = uniform(5);
        let n = 600;
        let radius = 0.06;
        let mut x: Vec<Vector<2>> = (0..n).map(|_| Vector::<2>::new(rnd(), rnd())).collect();
        let full: Vec<bool> = x.iter().map(|p| p[0] < 0.4).collect();
        let mut nl = NeighborList::default();
        for step in 0..4 {
            nl.build_one_sided(&x, &full, radius, None);
            for a in 0..n {
                let mut got: Vec<u32> = nl.of(a).to_vec();
                got.sort();
                let want: Vec<u32> = (0..n as u32)
                    .filter(|&b| {
                        let b = b as usize;
                        b != a && (full[a] || full[b]) && (x[a] - x[b]).norm() < radius
                    })
                    .collect();
                assert_eq!(got, want, "step {step}, particle {a}");
            }
            for p in x.iter_mut() {
                *p += Vector::<2>::new(rnd() - 0.5, rnd() - 0.5) * (0.1 * SKIN * radius);
            }
        }
        // Rows of particles far from every full one are empty.
        assert!((0..n).any(|a| x[a][0] > 0.6 && nl.of(a).is_empty()));
    }

    /// Kept candidate rows stay exact as particles move by less and by more
    /// than half the skin, and when the flags change.
    #[test]
    fn verlet_rows_stay_exact_under_motion() {
        let mut rnd = uniform(11);
        let n = 400;
        let radius = 0.08;
        let mut x: Vec<Vector<2>> = (0..n).map(|_| Vector::<2>::new(rnd(), rnd())).collect();
        let mut nl = NeighborList::default();
        let all = vec![true; n];
        for step in 0..12 {
            let query: Vec<bool> = if step < 8 { all.clone() } else { (0..n).map(|i| i % 2 == 0).collect() };
            nl.build(&x, &query, &all, radius, None);
            for a in 0..n {
                let mut got: Vec<u32> = nl.of(a).to_vec();
                got.sort();
                let want: Vec<u32> = if query[a] {
                    (0..n as u32).filter(|&b| b as usize != a && (x[a] - x[b as usize]).norm() < radius).collect()
                } else {
                    vec![]
                };
                assert_eq!(got, want, "step {step}, particle {a}");
            }
            // Small moves most steps, a large one every fourth.
            let amp = if step % 4 == 3 { 0.5 * radius } else { 0.02 * SKIN * radius };
            for p in x.iter_mut() {
                *p += Vector::<2>::new(rnd() - 0.5, rnd() - 0.5) * amp;
            }
        }
        assert!(nl.searches() < 12, "the skin saved no search ({} searches)", nl.searches());
    }
}
