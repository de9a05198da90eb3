//! Particle-to-grid sums in parallel, with every node's sum formed in one fixed
//! order whatever the number of threads.
//!
//! A scatter (each particle adding into the nodes of its stencil) cannot be
//! split among threads without either races or an order of floating-point
//! additions that depends on scheduling. Here the grid's cells are cut into
//! blocks; particles are binned by the block of their cell (a stable counting
//! sort in global-id order, so they stay in id order inside a block); each block sums its own
//! particles into a private patch of nodes covering the block and the ring its
//! stencils reach, and the blocks run in parallel; the patches are then added
//! into the grid in block order. A node's sum is thus: over the blocks in
//! order, the sum of that block's particles in id order, wherever they are stored. The same order
//! serves P2G, the routed forces and the active-node marks.
//!
//! The binning also makes the memory access local: a block's particles touch
//! one small patch that stays in cache, whatever order the particles are stored in.

use crate::grid::Grid;
use crate::math::Vector;
use crate::shape::Stencil;
use rayon::prelude::*;
use std::ops::{AddAssign, Range};

/// Cells per block edge, by dimension: about 256 cells per block, so a patch
/// (the block plus the one-node ring and one more node a stencil reaches) fits
/// in the L1/L2 cache and costs little to merge (3-D merges 2.6 nodes per cell).
const fn block_cells(d: usize) -> usize {
    1 << block_shift(d)
}

/// log₂ of [`block_cells`]: a particle's block along an axis is its cell
/// shifted right, not divided (an integer division in the binning's
/// innermost loop cost three quarters of its time).
const fn block_shift(d: usize) -> u32 {
    match d {
        1 => 8,
        2 => 4,
        _ => 3,
    }
}

/// One non-empty block: the box of nodes its particles can touch and its
/// particles' range in [`Bins::order`].
#[derive(Clone, Debug)]
struct Block<const D: usize> {
    lo: [usize; D],
    dims: [usize; D],
    range: Range<usize>,
}

impl<const D: usize> Block<D> {
    fn nodes(&self) -> usize {
        self.dims.iter().product()
    }
    fn strides(&self) -> [usize; D] {
        let mut s = [1; D];
        for d in 1..D {
            s[d] = s[d - 1] * self.dims[d - 1];
        }
        s
    }
}

/// Particles binned by grid blocks, rebuilt at every rate evaluation.
#[derive(Clone, Debug)]
pub struct Bins<const D: usize> {
    blocks: Vec<Block<D>>,
    order: Vec<u32>,
    key: Vec<u32>,
    count: Vec<usize>,
    grid_dims: [usize; D],
}

impl<const D: usize> Default for Bins<D> {
    fn default() -> Self {
        Self { blocks: Vec::new(), order: Vec::new(), key: Vec::new(), count: Vec::new(), grid_dims: [0; D] }
    }
}

impl<const D: usize> Bins<D> {
    /// Bin the particles at `x` (every one of them; a particle off the grid
    /// goes to the nearest block and its stencil holds only nodes inside),
    /// each block's in id order: `by_id` lists the storage places in
    /// ascending id (`None`: storage is in id order,
    /// [`crate::particles::Particles::by_id`]).
    pub fn build(&mut self, grid: &Grid<D>, x: &[Vector<D>], by_id: Option<&[u32]>) {
        let (b, shift) = (block_cells(D), block_shift(D));
        let cells: [usize; D] = std::array::from_fn(|d| grid.dims[d].saturating_sub(1).max(1));
        let bdims: [usize; D] = std::array::from_fn(|d| cells[d].div_ceil(b));
        let nblocks: usize = bdims.iter().product();
        self.grid_dims = grid.dims;
        self.key.resize(x.len(), 0);
        let inv_dx = 1.0 / grid.dx;
        self.key.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, k)| {
            let mut id = 0;
            for d in (0..D).rev() {
                let s = crate::shape::floor_i64((x[p][d] - grid.origin[d]) * inv_dx);
                // `as` saturates (NaN → 0), so a wild position still gets a block.
                let c = (s.max(0) as usize).min(cells[d] - 1);
                id = id * bdims[d] + (c >> shift);
            }
            *k = id as u32;
        });
        self.count.clear();
        self.count.resize(nblocks + 1, 0);
        // Particles stored in lattice order share their block in runs: one
        // add per run, not a chain of increments of one counter.
        for (k, run) in runs(&self.key) {
            self.count[k as usize + 1] += run.len();
        }
        for i in 0..nblocks {
            self.count[i + 1] += self.count[i];
        }
        self.blocks.clear();
        for id in 0..nblocks {
            let range = self.count[id]..self.count[id + 1];
            if range.is_empty() {
                continue;
            }
            let mut rem = id;
            let mut lo = [0; D];
            let mut dims = [0; D];
            for d in 0..D {
                let cell0 = (rem % bdims[d]) * b;
                rem /= bdims[d];
                // A particle in cell c reaches nodes c − 1 ..= c + 2.
                lo[d] = cell0.saturating_sub(1);
                let hi = (cell0 + b + 1).min(grid.dims[d] - 1);
                dims[d] = hi - lo[d] + 1;
            }
            self.blocks.push(Block { lo, dims, range });
        }
        self.order.resize(x.len(), 0);
        let next = &mut self.count;
        if let Some(by_id) = by_id {
            for &p in by_id {
                let k = self.key[p as usize] as usize;
                self.order[next[k]] = p;
                next[k] += 1;
            }
            return;
        }
        for (k, run) in runs(&self.key) {
            let at = next[k as usize];
            next[k as usize] += run.len();
            for (o, p) in self.order[at..at + run.len()].iter_mut().zip(run) {
                *o = p as u32;
            }
        }
    }

    /// Add every particle's contributions into `out` (one entry per grid
    /// node, added to what it holds): particle `p` for which `particle(p)`
    /// gives `Some(q)` adds `node(&q, S_ip, ∇S_ip)` into each node `i` of its
    /// stencil. `zero` is the additive identity of `T`; `patches` is a
    /// reusable work buffer.
    pub fn scatter<T, Q>(
        &self,
        zero: T,
        stencils: &[Stencil<D>],
        patches: &mut Vec<Vec<T>>,
        out: &mut [T],
        particle: impl Fn(usize) -> Option<Q> + Sync,
        node: impl Fn(&Q, f64, &Vector<D>) -> T + Sync,
    ) where
        T: Copy + AddAssign + Send + Sync,
    {
        self.scatter_at(zero, stencils, patches, out, particle, |q, w, g, _| node(q, w, g));
    }

    /// [`Bins::scatter`] whose `node` also gets the node's multi-index on the
    /// grid (for sums of positions relative to the node).
    pub fn scatter_at<T, Q>(
        &self,
        zero: T,
        stencils: &[Stencil<D>],
        patches: &mut Vec<Vec<T>>,
        out: &mut [T],
        particle: impl Fn(usize) -> Option<Q> + Sync,
        node: impl Fn(&Q, f64, &Vector<D>, [usize; D]) -> T + Sync,
    ) where
        T: Copy + AddAssign + Send + Sync,
    {
        debug_assert_eq!(self.grid_dims.iter().product::<usize>(), out.len());
        self.scatter_with(zero, stencils, patches, particle, node, |g, src| {
            for (o, v) in out[g..g + src.len()].iter_mut().zip(src) {
                *o += *v;
            }
        });
    }

    /// The scatter of [`Bins::scatter_at`] with the merge left to the
    /// caller: `merge(g, row)` is called for each row of each block's patch,
    /// in block order, with `row[k]` the sum of that block's particles at
    /// grid node `g + k` (nodes along the first axis). A caller that keeps
    /// its sums in several arrays adds into them there, with no array of
    /// `T` in between.
    pub fn scatter_with<T, Q>(
        &self,
        zero: T,
        stencils: &[Stencil<D>],
        patches: &mut Vec<Vec<T>>,
        particle: impl Fn(usize) -> Option<Q> + Sync,
        node: impl Fn(&Q, f64, &Vector<D>, [usize; D]) -> T + Sync,
        mut merge: impl FnMut(usize, &[T]),
    ) where
        T: Copy + AddAssign + Send + Sync,
    {
        // Grown, never shrunk: a patch keeps its capacity for the next evaluation.
        if patches.len() < self.blocks.len() {
            patches.resize_with(self.blocks.len(), Vec::new);
        }
        patches[..self.blocks.len()].par_iter_mut().zip(&self.blocks).for_each(|(patch, blk)| {
            patch.clear();
            patch.resize(blk.nodes(), zero);
            let strides = blk.strides();
            for &p in &self.order[blk.range.clone()] {
                let p = p as usize;
                if let Some(q) = particle(p) {
                    stencils[p].for_each_in_at(blk.lo, strides, |i, w, g, k| patch[i] += node(&q, w, &g, k));
                }
            }
        });
        // Merge in block order: the order that makes the sums thread-independent.
        let mut gstride = [1; D];
        let dims = self.grid_dims;
        for d in 1..D {
            gstride[d] = gstride[d - 1] * dims[d - 1];
        }
        for (patch, blk) in patches.iter().zip(&self.blocks) {
            let rows = blk.nodes() / blk.dims[0];
            for r in 0..rows {
                // Global index of the row's first node.
                let mut rem = r;
                let mut g = blk.lo[0];
                for d in 1..D {
                    g += (blk.lo[d] + rem % blk.dims[d]) * gstride[d];
                    rem /= blk.dims[d];
                }
                merge(g, &patch[r * blk.dims[0]..(r + 1) * blk.dims[0]]);
            }
        }
    }
}

/// The runs of equal keys, in order: (key, the indices of the run).
fn runs(key: &[u32]) -> impl Iterator<Item = (u32, Range<usize>)> + '_ {
    let mut p = 0;
    std::iter::from_fn(move || {
        let &k = key.get(p)?;
        let start = p;
        p += 1;
        while key.get(p) == Some(&k) {
            p += 1;
        }
        Some((k, start..p))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::{Gimp, ShapeFn};

    /// Random points over a grid and a little beyond it, their GIMP stencils,
    /// and the block scatter of their weights and weighted gradients against
    /// the plain serial scatter: equal to round-off, and the same bits on 1
    /// and 2 threads.
    fn matches_serial<const D: usize>(cells: usize) {
        let grid = Grid::<D>::covering(Vector::repeat(0.0), Vector::repeat(cells as f64 * 0.1), 0.1).unwrap();
        let mut seed = 99u64;
        let mut u = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let x: Vec<Vector<D>> =
            (0..3000).map(|_| Vector::from_fn(|_, _| -0.05 + (cells as f64 * 0.1 + 0.1) * u())).collect();
        let lp = Vector::<D>::repeat(0.025);
        let stencils: Vec<Stencil<D>> = x
            .iter()
            .map(|p| {
                let mut st = Stencil::default();
                Gimp.stencil(&grid, p, &lp, &mut st);
                st
            })
            .collect();
        let n = grid.num_nodes();
        let mut serial = vec![Vector::<D>::zeros(); n];
        for (p, st) in stencils.iter().enumerate() {
            for (i, w, g) in st.iter() {
                serial[i] += g * (w * (1.0 + p as f64));
            }
        }
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut bins = Bins::default();
                bins.build(&grid, &x, None);
                let (mut patches, mut out) = (Vec::new(), vec![Vector::<D>::zeros(); n]);
                bins.scatter(
                    Vector::zeros(),
                    &stencils,
                    &mut patches,
                    &mut out,
                    |p| Some(1.0 + p as f64),
                    |&c, w, g| g * (w * c),
                );
                out
            })
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one, two, "{D}-D: the sums depend on the thread count");
        let scale = serial.iter().map(|v| v.amax()).fold(0.0, f64::max);
        for (a, b) in one.iter().zip(&serial) {
            assert!((a - b).amax() <= 1e-13 * scale, "{D}-D: block sum {a} against serial {b}");
        }
    }

    /// The binning is a stable sort by block: particles in lattice order
    /// (long runs of one block) and scattered ones (runs of one) alike.
    #[test]
    fn binning_is_a_stable_sort_by_block() {
        let grid = Grid::<2>::covering(Vector::repeat(0.0), Vector::repeat(6.0), 0.1).unwrap();
        let mut x: Vec<Vector<2>> = (0..3600)
            .map(|i| Vector::<2>::from([0.05 + 0.1 * (i % 60) as f64, 0.05 + 0.1 * (i / 60) as f64]))
            .collect();
        let mut seed = 7u64;
        for _ in 0..500 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            x.push(Vector::<2>::from([6.0 * u, 6.0 * (1.0 - u * u)]));
        }
        let mut bins = Bins::default();
        bins.build(&grid, &x, None);
        let mut expected: Vec<u32> = (0..x.len() as u32).collect();
        expected.sort_by_key(|&p| bins.key[p as usize]);
        assert_eq!(bins.order, expected);
        let in_blocks: usize = bins.blocks.iter().map(|b| b.range.len()).sum();
        assert_eq!(in_blocks, x.len());
    }

    #[test]
    fn block_sums_match_the_serial_scatter_on_any_thread_count() {
        matches_serial::<1>(700);
        matches_serial::<2>(40);
        matches_serial::<3>(12);
    }
}
