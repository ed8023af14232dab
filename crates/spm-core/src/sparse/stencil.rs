//! [`StencilBlockCsr`]: a block matrix whose rows repeat a few stencils.
//!
//! On a uniform lattice a row's blocks depend only on where the row sits relative to the
//! faces: every interior row is one stencil (the same column offsets relative to the row and
//! the same block values), every row at a given depth under a face (and not near another)
//! another, and so on — a few hundred *classes* for the whole lattice. Each class is stored
//! once; a row of a class stores a 4-byte mark; rows that match no class are stored
//! explicitly. The product's kernel reads no column index for a class row
//! ([`super::lattice`]).

use super::block::BlockCsr;
use super::kernels::{prefetch, BlockSink, BlockValue, RowBlocks};
use super::kernels::{PREFETCH_AHEAD, ROWS};
pub use super::stencil_build::StencilBuilder;
use crate::{Par, Real};

/// Flag of a class row's mark in `row_map` (the class's index in the low bits); an explicit
/// row's mark is its index among the explicit rows.
pub(super) const CLASS: u32 = 1 << 31;

/// A block matrix whose rows that repeat a stencil (column offsets relative to the row and
/// block values) store only the stencil's index (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct StencilBlockCsr<T> {
    nrows: usize,
    ncols: usize,
    /// Class c's blocks are `class_ptr[c]..class_ptr[c + 1]` of `offsets` and `stencil`.
    class_ptr: Vec<usize>,
    /// Column offsets relative to the row, increasing within a class.
    offsets: Vec<i64>,
    /// The classes' blocks, rounded to `T` and held widened to `f64` (exactly): they are
    /// small and read for every class row, so they are kept in the form the kernel
    /// multiplies.
    stencil: Vec<[Real; 9]>,
    /// The same blocks by columns, each padded to 4 values (`[m₀ⱼ, m₁ⱼ, m₂ⱼ, 0]`): what the
    /// lattice kernel multiplies a class row outside a group with, the 3 sums in one register.
    columns: Vec<[[Real; 4]; 3]>,
    /// `CLASS | class`, or the row's index among the explicit rows.
    row_map: Vec<u32>,
    /// The explicit rows (`explicit_rows + 1` pointers).
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    blocks: Vec<[T; 9]>,
    /// Largest |stored − class| (or dropped negligible value) over the class rows, relative
    /// to max|L| (0 with tolerance 0).
    deviation: Real,
}

impl<T: BlockValue> StencilBlockCsr<T> {
    /// The rows of `a` (values rounded to `T`) in classes as [`StencilBuilder`] forms them
    /// (`tolerance` relative to max|L|, the rows fed in one chunk). `tolerance = 0` drops only
    /// zero blocks, which add exactly 0 to a finite product: the result is then the same bits
    /// as `a`'s.
    pub fn from_blocks(a: &BlockCsr, tolerance: Real, par: Par) -> Self {
        let mut b = StencilBuilder::new(a.nrows(), a.ncols(), tolerance);
        b.push(a, par);
        b.finish()
    }

    /// The arrays, as [`StencilBuilder::finish`] forms them.
    pub(super) fn from_parts(
        (nrows, ncols): (usize, usize),
        (class_ptr, offsets, stencil): (Vec<usize>, Vec<i64>, Vec<[Real; 9]>),
        row_map: Vec<u32>,
        (row_ptr, cols, blocks): (Vec<usize>, Vec<u32>, Vec<[T; 9]>),
        deviation: Real,
    ) -> Self {
        let columns = stencil
            .iter()
            .map(|m| std::array::from_fn(|j| [m[j], m[3 + j], m[6 + j], 0.0]))
            .collect();
        Self {
            nrows,
            ncols,
            class_ptr,
            offsets,
            stencil,
            columns,
            row_map,
            row_ptr,
            cols,
            blocks,
            deviation,
        }
    }

    /// Number of block rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Number of block columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Number of classes.
    pub fn classes(&self) -> usize {
        self.class_ptr.len() - 1
    }
    /// The class of row `a`, if it has one.
    #[inline]
    pub fn class_of(&self, a: usize) -> Option<usize> {
        let m = self.row_map[a];
        (m & CLASS != 0).then_some((m & !CLASS) as usize)
    }
    /// Class c: its column offsets relative to the row and its blocks (widened to `f64`).
    #[inline]
    pub fn class(&self, c: usize) -> (&[i64], &[[Real; 9]]) {
        let (s, e) = (self.class_ptr[c], self.class_ptr[c + 1]);
        (&self.offsets[s..e], &self.stencil[s..e])
    }
    /// Class c's column offsets and its blocks by padded columns (`columns`).
    #[inline]
    pub(super) fn class_columns(&self, c: usize) -> (&[i64], &[[[Real; 4]; 3]]) {
        let (s, e) = (self.class_ptr[c], self.class_ptr[c + 1]);
        (&self.offsets[s..e], &self.columns[s..e])
    }
    /// How many rows from `a` on (at most `max`) have row a's class: 0 for an explicit row.
    #[inline]
    pub fn run_len(&self, a: usize, max: usize) -> usize {
        let m = self.row_map[a];
        if m & CLASS == 0 {
            return 0;
        }
        self.row_map[a..a + max]
            .iter()
            .take_while(|&&v| v == m)
            .count()
    }
    /// The class that rows `a..a + len` all have, when they do.
    #[inline]
    pub fn run_class(&self, a: usize, len: usize) -> Option<usize> {
        let m = self.row_map[a];
        (m & CLASS != 0 && self.row_map[a + 1..a + len].iter().all(|&v| v == m))
            .then_some((m & !CLASS) as usize)
    }
    /// Blocks the matrix represents: each class row its class's, the explicit rows theirs.
    pub fn nnz_blocks(&self) -> usize {
        let class: usize = (0..self.nrows)
            .filter_map(|a| self.class_of(a))
            .map(|c| self.class_ptr[c + 1] - self.class_ptr[c])
            .sum();
        class + self.cols.len()
    }
    /// Rows of the largest class (the interior stencil of a lattice).
    pub fn stencil_rows(&self) -> usize {
        let mut count = vec![0usize; self.classes()];
        for a in 0..self.nrows {
            if let Some(c) = self.class_of(a) {
                count[c] += 1;
            }
        }
        count.into_iter().max().unwrap_or(0)
    }
    /// Rows that have a class.
    pub fn class_rows(&self) -> usize {
        self.nrows - (self.row_ptr.len() - 1)
    }
    /// Blocks of the largest class.
    pub fn stencil_len(&self) -> usize {
        (0..self.classes())
            .map(|c| self.class_ptr[c + 1] - self.class_ptr[c])
            .max()
            .unwrap_or(0)
    }
    /// Largest |stored − class| (or dropped negligible value) of a class row, relative to
    /// max|L|.
    pub fn deviation(&self) -> Real {
        self.deviation
    }
    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.offsets.len() * 8
            + self.stencil.len() * std::mem::size_of::<[Real; 9]>()
            + self.columns.len() * std::mem::size_of::<[[Real; 4]; 3]>()
            + self.class_ptr.len() * std::mem::size_of::<usize>()
            + self.blocks.len() * std::mem::size_of::<[T; 9]>()
            + self.row_map.len() * 4
            + self.row_ptr.len() * std::mem::size_of::<usize>()
            + self.cols.len() * 4
    }
}

// SAFETY: the columns are validated (< ncols) when the storage is built: a class row's
// columns a + o are those of its own blocks (within `bound` of them), and explicit rows
// keep `a`'s validated columns.
unsafe impl<T: BlockValue> RowBlocks for StencilBlockCsr<T> {
    #[inline(always)]
    fn for_each_block(&self, a: usize, f: &mut impl BlockSink) {
        let e = self.row_map[a];
        if e & CLASS != 0 {
            let (offsets, stencil) = self.class((e & !CLASS) as usize);
            for (&o, b) in offsets.iter().zip(stencil) {
                f.block((a as i64 + o) as usize, *b);
            }
        } else {
            let e = e as usize;
            let (s, t) = (self.row_ptr[e], self.row_ptr[e + 1]);
            for (j, (&c, b)) in self.cols[s..t].iter().zip(&self.blocks[s..t]).enumerate() {
                prefetch(&self.blocks, s + j + PREFETCH_AHEAD);
                f.block(c as usize, b.map(Into::into));
            }
        }
    }

    #[inline(always)]
    fn shared_rows(&self, a: usize) -> Option<(&[i64], &[[Real; 9]])> {
        self.run_class(a, ROWS).map(|c| self.class(c))
    }
}
