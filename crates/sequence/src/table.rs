//! A table of `rows x cols` cells (the choice model's count and log tables), stored as a plain
//! array while small and as a hash of the cells that were set when large, so that a large
//! catalog's tables grow with the pairs training saw, not with objects^2.
//!
//! A cell never set reads as its column's `absent` value (0 for counts; for a log table, the
//! log of an unseen cell, which depends on the column only). Both storages give the same
//! values; the array is only faster to read.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Tables with at most this many cells are stored as an array (8 MB of `f64`).
pub const DENSE_CELLS: usize = 1 << 20;

#[derive(Debug, Clone, PartialEq)]
pub struct Table<T> {
    rows: usize,
    cols: usize,
    cells: Cells<T>,
    /// Per column: what a cell never set holds.
    absent: Vec<T>,
}

#[derive(Debug, Clone, PartialEq)]
enum Cells<T> {
    Dense(Vec<T>),
    /// Keyed by `row * cols + col`.
    Sparse(HashMap<u64, T, BuildHasherDefault<CellHasher>>),
}

/// A multiplicative hash of a cell's key (SipHash would cost more than the lookup).
#[derive(Default)]
pub struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        let h = self.0.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        h ^ (h >> 32)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8) | b as u64;
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }
}

impl<T: Copy> Table<T> {
    /// Every cell `absent`.
    pub fn new(rows: usize, cols: usize, absent: T) -> Table<T> {
        Table::with_absent(rows, cols, vec![absent; cols])
    }

    /// Every cell of column `c` `absent[c]`.
    pub fn with_absent(rows: usize, cols: usize, absent: Vec<T>) -> Table<T> {
        let cells = if rows * cols <= DENSE_CELLS {
            Cells::Dense((0..rows * cols).map(|i| absent[i % cols]).collect())
        } else {
            Cells::Sparse(HashMap::default())
        };
        Table {
            rows,
            cols,
            cells,
            absent,
        }
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    #[inline]
    pub fn get(&self, r: usize, c: usize) -> T {
        let i = r * self.cols + c;
        match &self.cells {
            Cells::Dense(v) => v[i],
            Cells::Sparse(h) => h.get(&(i as u64)).copied().unwrap_or(self.absent[c]),
        }
    }

    #[inline]
    pub fn get_mut(&mut self, r: usize, c: usize) -> &mut T {
        let i = r * self.cols + c;
        match &mut self.cells {
            Cells::Dense(v) => &mut v[i],
            Cells::Sparse(h) => h.entry(i as u64).or_insert(self.absent[c]),
        }
    }

    #[inline]
    pub fn set(&mut self, r: usize, c: usize, v: T) {
        *self.get_mut(r, c) = v;
    }

    /// The cells that may differ from `absent` (every cell of an array), row by row:
    /// `(row, col, value)`.
    pub fn cells(&self) -> Vec<(usize, usize, T)> {
        let cols = self.cols.max(1);
        match &self.cells {
            Cells::Dense(v) => v
                .iter()
                .enumerate()
                .map(|(i, &x)| (i / cols, i % cols, x))
                .collect(),
            Cells::Sparse(h) => {
                let mut keys: Vec<u64> = h.keys().copied().collect();
                keys.sort_unstable();
                keys.into_iter()
                    .map(|k| {
                        let i = k as usize;
                        (i / cols, i % cols, h[&k])
                    })
                    .collect()
            }
        }
    }

    /// Cells stored (set, or all of an array): what the table costs in memory.
    pub fn stored(&self) -> usize {
        match &self.cells {
            Cells::Dense(v) => v.len(),
            Cells::Sparse(h) => h.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_large_table_stores_only_the_cells_set_and_reads_the_same_as_a_small_one() {
        let big = DENSE_CELLS + 1;
        let mut small: Table<u32> = Table::with_absent(3, 4, vec![7, 8, 9, 10]);
        let mut large: Table<u32> = Table::with_absent(big, 4, vec![7, 8, 9, 10]);
        for t in [&mut small, &mut large] {
            t.set(2, 1, 5);
            *t.get_mut(0, 3) += 1;
        }
        assert_eq!(large.stored(), 2);
        assert_eq!(small.stored(), 12);
        for (r, c) in [(0, 0), (0, 3), (2, 1), (2, 2)] {
            assert_eq!(small.get(r, c), large.get(r, c), "{r} {c}");
        }
        assert_eq!(large.get(0, 3), 11);
        assert_eq!(large.cells(), vec![(0, 3, 11), (2, 1, 5)]);
        assert_eq!(small.cells()[3], (0, 3, 11));
    }
}
