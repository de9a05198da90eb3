//! Sparse matrices in compressed rows, for the band correction and its solve.

use rayon::prelude::*;

/// Entries in compressed rows: row i's are `start[i]..start[i + 1]`, each a
/// column and a value, in a fixed order within a row (increasing columns as
/// built). One row per output
/// lets a product run as a parallel gather, each output summed by one task
/// in one fixed order, so its bits do not depend on the thread count.
#[derive(Clone, Debug)]
pub(super) struct Rows<T> {
    /// Row i's entries are `start[i]..start[i + 1]`.
    pub start: Vec<usize>,
    /// Their columns.
    pub col: Vec<u32>,
    /// Their values.
    pub val: Vec<T>,
}

impl<T> Default for Rows<T> {
    fn default() -> Self {
        Self { start: vec![0], col: Vec::new(), val: Vec::new() }
    }
}

impl<T: Copy + Send + Sync> Rows<T> {
    /// From entries (row, column, value) sorted by row, for `rows` rows.
    pub fn from_sorted(rows: usize, entries: impl Iterator<Item = (u32, u32, T)>) -> Self {
        let mut c = Self { start: vec![0; rows + 1], col: Vec::new(), val: Vec::new() };
        for (i, j, v) in entries {
            c.start[i as usize + 1] += 1;
            c.col.push(j);
            c.val.push(v);
        }
        for i in 0..rows {
            c.start[i + 1] += c.start[i];
        }
        c
    }

    /// From rows given as (column, value) lists.
    pub fn from_rows(rows: Vec<Vec<(u32, T)>>) -> Self {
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

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.start.len() - 1
    }

    /// Row i's entries as (column, value).
    #[inline]
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, &T)> {
        let r = self.start[i]..self.start[i + 1];
        self.col[r.clone()].iter().map(|&c| c as usize).zip(&self.val[r])
    }

    /// The transpose, with `cols` rows, and each of its entries' place in
    /// `self`. Within a row of the transpose, entries keep `self`'s row order.
    pub fn transpose(&self, cols: usize) -> (Self, Vec<usize>) {
        let mut start = vec![0usize; cols + 1];
        for &j in &self.col {
            start[j as usize + 1] += 1;
        }
        for j in 0..cols {
            start[j + 1] += start[j];
        }
        let mut fill = start.clone();
        let (mut col, mut from) = (vec![0u32; self.col.len()], vec![0usize; self.col.len()]);
        for i in 0..self.rows() {
            for e in self.start[i]..self.start[i + 1] {
                let j = self.col[e] as usize;
                col[fill[j]] = i as u32;
                from[fill[j]] = e;
                fill[j] += 1;
            }
        }
        let val = from.iter().map(|&e| self.val[e]).collect();
        (Self { start, col, val }, from)
    }
}

impl<T: Copy + Send + Sync> Rows<T> {
    /// Rows and columns renamed i → `at[i]` (a permutation), each row
    /// keeping the order of its entries; with each new entry's place in `self`.
    pub fn relabel(&self, at: &[u32]) -> (Self, Vec<usize>) {
        let n = self.rows();
        let mut old_row = vec![0usize; n];
        for (r, &p) in at.iter().enumerate() {
            old_row[p as usize] = r;
        }
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        let mut from = Vec::with_capacity(self.col.len());
        for &r in &old_row {
            from.extend(self.start[r]..self.start[r + 1]);
            start.push(from.len());
        }
        let col = from.iter().map(|&e| at[self.col[e] as usize]).collect();
        let val = from.iter().map(|&e| self.val[e]).collect();
        (Self { start, col, val }, from)
    }
}

impl Rows<f64> {
    /// out = self · u.
    pub fn apply(&self, u: &[f64], out: &mut [f64]) {
        out.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, o)| {
            *o = self.row(i).map(|(j, v)| v * u[j]).sum();
        });
    }
}
