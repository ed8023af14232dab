//! Storages of the stepping operator L that move fewer bytes per mat-vec than
//! [`BlockCsr`]'s 76 bytes per block (9 `f64` values and a `u32` column):
//!
//! - [`SymBlockCsr`]: a block that is exactly symmetric is stored as its 6 upper values
//!   (flagged in its column index), the others as 9 — 52 instead of 76 bytes per symmetric
//!   `f64` block, and the same products bit for bit (the kernel rebuilds the same 9 values);
//! - [`StencilBlockCsr`]: on a uniform lattice most rows are the same stencil (the same
//!   column offsets and block values, translated); those rows store nothing but a 4-byte
//!   mark, the stencil is stored once, the other rows explicitly. With tolerance 0 a row
//!   joins the stencil only when its blocks equal the stencil's bit for bit, so the product
//!   is the same bits as [`BlockCsr`]'s; the assembly's rounding makes interior rows differ
//!   by ~1e-14 of max|L|, so the run uses [`STENCIL_TOLERANCE`];
//! - either with `f32` values (`T = f32`), products accumulated in `f64`.
//!
//! [`StepMatrix`] is the one type the time stepping reads, whatever the storage.

use super::block::{BlockCsr, BlockCsrF32};
use super::kernels::{prefetch, product_rows, BlockSink, BlockValue, RowBlocks, PREFETCH_AHEAD};
pub use super::stencil::StencilBlockCsr;
use crate::{Par, Real};
use serde::{Deserialize, Serialize};

/// Flag bit of a symmetric block in [`SymBlockCsr`]'s column indices.
const SYM: u32 = 1 << 31;

/// Tolerance of `operators.storage = "stencil"`, relative to max|L|: the smallest power of
/// ten at which every interior row of the operators measured joins the stencil (the paper's
/// formulation at h/dx 1 and 1.5, galerkin at 0.7, 31³: rows repeat the stencil to 4e-15,
/// 2e-15 and 2.2e-14 of max|L|, rounding in the assembly; at 1e-14 some galerkin interior
/// rows stay explicit). Products change by at most this × max|L| × Σ|x| per row.
pub const STENCIL_TOLERANCE: Real = 1e-13;

/// How the stepping stores the 3×3 blocks of L (`operators.storage`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Storage {
    /// Every block as 9 values ([`BlockCsr`]).
    #[default]
    Blocks,
    /// Exactly symmetric blocks as 6 values ([`SymBlockCsr`]); the same products bit for bit.
    Symmetric,
    /// One shared stencil for the rows that repeat it to [`STENCIL_TOLERANCE`] × max|L|
    /// ([`StencilBlockCsr`]); the others stored as 9 values per block.
    Stencil,
}

impl Storage {
    /// The name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Blocks => "blocks",
            Self::Symmetric => "symmetric",
            Self::Stencil => "stencil",
        }
    }
}

/// A block matrix whose exactly symmetric blocks are stored as 6 values.
#[derive(Clone, Debug, PartialEq)]
pub struct SymBlockCsr<T> {
    nrows: usize,
    ncols: usize,
    /// Blocks of each row (`nrows + 1`).
    row_ptr: Vec<usize>,
    /// Column of each block, with [`SYM`] set for a 6-value block (not set when `uniform`).
    cols: Vec<u32>,
    /// First value of each row (`nrows + 1`); empty when `uniform` (row r starts at
    /// `6 row_ptr[r]`).
    val_ptr: Vec<usize>,
    /// Row-major 9 values, or the upper triangle `(0,0) (0,1) (0,2) (1,1) (1,2) (2,2)`.
    values: Vec<T>,
    /// Every block is symmetric: block j's values are `values[6j..6j + 6]` (no flag test).
    uniform: bool,
}

impl<T: BlockValue> SymBlockCsr<T> {
    /// The blocks of `a`, rounded to `T`; a block symmetric after rounding is stored as 6.
    ///
    /// # Panics
    /// If `a` has 2³¹ block columns or more (the flag bit would collide with a column).
    pub fn from_blocks(a: &BlockCsr) -> Self {
        assert!(
            a.ncols() < SYM as usize,
            "SymBlockCsr: {} block columns do not leave the flag bit free",
            a.ncols()
        );
        let (mut cols, mut values) = (Vec::with_capacity(a.nnz_blocks()), Vec::new());
        let mut val_ptr = Vec::with_capacity(a.nrows() + 1);
        val_ptr.push(0);
        for r in 0..a.nrows() {
            let (s, e) = (a.row_ptr()[r], a.row_ptr()[r + 1]);
            for (&c, b) in a.cols()[s..e].iter().zip(&a.blocks()[s..e]) {
                let t = b.map(T::from_real);
                if t[1] == t[3] && t[2] == t[6] && t[5] == t[7] {
                    cols.push(c | SYM);
                    values.extend_from_slice(&[t[0], t[1], t[2], t[4], t[5], t[8]]);
                } else {
                    cols.push(c);
                    values.extend_from_slice(&t);
                }
            }
            val_ptr.push(values.len());
        }
        let uniform = cols.iter().all(|&c| c & SYM != 0);
        if uniform {
            cols.iter_mut().for_each(|c| *c &= !SYM);
            val_ptr = Vec::new();
        }
        Self {
            nrows: a.nrows(),
            ncols: a.ncols(),
            row_ptr: a.row_ptr().to_vec(),
            cols,
            val_ptr,
            values,
            uniform,
        }
    }

    /// Number of block rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Stored blocks, and how many of them are symmetric (6 values).
    pub fn blocks(&self) -> (usize, usize) {
        let sym = if self.uniform {
            self.cols.len()
        } else {
            self.cols.iter().filter(|&&c| c & SYM != 0).count()
        };
        (self.cols.len(), sym)
    }
    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<T>()
            + self.cols.len() * 4
            + (self.row_ptr.len() + self.val_ptr.len()) * std::mem::size_of::<usize>()
    }
}

// SAFETY: the columns are validated (< ncols) when the storage is built.
unsafe impl<T: BlockValue> RowBlocks for SymBlockCsr<T> {
    #[inline(always)]
    fn for_each_block(&self, a: usize, f: &mut impl BlockSink) {
        let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
        let v = &self.values;
        if self.uniform {
            let vals = &v[6 * s..6 * e];
            for (j, (&c, u)) in self.cols[s..e].iter().zip(vals.chunks_exact(6)).enumerate() {
                prefetch(v, 6 * (s + j + PREFETCH_AHEAD));
                let u: [Real; 6] = std::array::from_fn(|i| u[i].into());
                f.block(
                    c as usize,
                    [u[0], u[1], u[2], u[1], u[3], u[4], u[2], u[4], u[5]],
                );
            }
            return;
        }
        let mut p = self.val_ptr[a];
        for &c in &self.cols[s..e] {
            if c & SYM != 0 {
                let u: [Real; 6] = std::array::from_fn(|i| v[p + i].into());
                f.block(
                    (c & !SYM) as usize,
                    [u[0], u[1], u[2], u[1], u[3], u[4], u[2], u[4], u[5]],
                );
                p += 6;
            } else {
                f.block(c as usize, std::array::from_fn(|i| v[p + i].into()));
                p += 9;
            }
        }
    }
}

/// The stepping operator L in the storage and precision a scene asks for
/// (`operators.storage`, `operators.precision`).
#[derive(Clone, Debug, PartialEq)]
pub enum StepMatrix {
    F64(BlockCsr),
    F32(BlockCsrF32),
    Sym64(SymBlockCsr<f64>),
    Sym32(SymBlockCsr<f32>),
    Stencil64(StencilBlockCsr<f64>),
    Stencil32(StencilBlockCsr<f32>),
}

impl StepMatrix {
    /// `a` in `storage`, with `f32` values when `f32` is set (the stencil with
    /// [`STENCIL_TOLERANCE`]).
    pub fn build(a: &BlockCsr, storage: Storage, f32: bool, par: Par) -> Self {
        match (storage, f32) {
            (Storage::Blocks, false) => Self::F64(a.clone()),
            (Storage::Blocks, true) => Self::F32(BlockCsrF32::from_f64(a)),
            (Storage::Symmetric, false) => Self::Sym64(SymBlockCsr::from_blocks(a)),
            (Storage::Symmetric, true) => Self::Sym32(SymBlockCsr::from_blocks(a)),
            (Storage::Stencil, false) => {
                Self::Stencil64(StencilBlockCsr::from_blocks(a, STENCIL_TOLERANCE, par))
            }
            (Storage::Stencil, true) => {
                Self::Stencil32(StencilBlockCsr::from_blocks(a, STENCIL_TOLERANCE, par))
            }
        }
    }

    /// Number of block rows.
    pub fn nrows(&self) -> usize {
        match self {
            Self::F64(m) => m.nrows(),
            Self::F32(m) => m.nrows(),
            Self::Sym64(m) => m.nrows(),
            Self::Sym32(m) => m.nrows(),
            Self::Stencil64(m) => m.nrows(),
            Self::Stencil32(m) => m.nrows(),
        }
    }

    /// Blocks of L the storage represents (a class row counts its class's blocks).
    pub fn nnz_blocks(&self) -> usize {
        match self {
            Self::F64(m) => m.nnz_blocks(),
            Self::F32(m) => m.nnz_blocks(),
            Self::Sym64(m) => m.blocks().0,
            Self::Sym32(m) => m.blocks().0,
            Self::Stencil64(m) => m.nnz_blocks(),
            Self::Stencil32(m) => m.nnz_blocks(),
        }
    }

    /// Gershgorin's bound max_r Σ_c |L_rc| over the scalar rows (each block's three values of
    /// a row summed, then the blocks in storage order: for [`BlockCsr`] the same bits as a
    /// loop over its rows).
    pub fn gershgorin(&self) -> Real {
        fn of<M: RowBlocks>(m: &M, n: usize) -> Real {
            let mut max = 0.0_f64;
            for a in 0..n {
                let mut s = [0.0_f64; 3];
                m.for_each_block(a, &mut |_: usize, b: [Real; 9]| {
                    for (i, v) in s.iter_mut().enumerate() {
                        *v += b[3 * i].abs() + b[3 * i + 1].abs() + b[3 * i + 2].abs();
                    }
                });
                max = s.iter().fold(max, |m, &v| m.max(v));
            }
            max
        }
        let n = self.nrows();
        match self {
            Self::F64(m) => of(m, n),
            Self::F32(m) => of(m, n),
            Self::Sym64(m) => of(m, n),
            Self::Sym32(m) => of(m, n),
            Self::Stencil64(m) => of(m, n),
            Self::Stencil32(m) => of(m, n),
        }
    }

    /// Bytes held by the arrays (what one mat-vec reads, besides the vectors).
    pub fn bytes(&self) -> usize {
        match self {
            Self::F64(m) => m.bytes(),
            Self::F32(m) => m.bytes(),
            Self::Sym64(m) => m.bytes(),
            Self::Sym32(m) => m.bytes(),
            Self::Stencil64(m) => m.bytes(),
            Self::Stencil32(m) => m.bytes(),
        }
    }

    /// The storage's name and precision, as in scene files (`"symmetric f32"`).
    pub fn describe(&self) -> &'static str {
        match self {
            Self::F64(_) => "blocks f64",
            Self::F32(_) => "blocks f32",
            Self::Sym64(_) => "symmetric f64",
            Self::Sym32(_) => "symmetric f32",
            Self::Stencil64(_) => "stencil f64",
            Self::Stencil32(_) => "stencil f32",
        }
    }

    /// A one-line account of the storage: blocks stored, the symmetric or stencil share.
    pub fn summary(&self) -> String {
        match self {
            Self::Sym64(m) => {
                let (b, s) = m.blocks();
                format!("{s} of {b} blocks symmetric (6 values)")
            }
            Self::Sym32(m) => {
                let (b, s) = m.blocks();
                format!("{s} of {b} blocks symmetric (6 values)")
            }
            Self::Stencil64(m) => stencil_summary(m),
            Self::Stencil32(m) => stencil_summary(m),
            Self::F64(m) => format!("{} blocks of 9 values", m.nnz_blocks()),
            Self::F32(m) => format!("{} blocks of 9 values", m.nnz_blocks()),
        }
    }

    /// `Y = s · L X` for `k` cases stored dof-major (as [`BlockCsr::mul_multi_scaled`]).
    pub fn mul_multi_scaled(&self, x: &[Real], y: &mut [Real], k: usize, s: Real, par: Par) {
        let n = self.nrows();
        match self {
            Self::F64(m) => m.mul_multi_scaled(x, y, k, s, par),
            Self::F32(m) => m.mul_multi_scaled(x, y, k, s, par),
            Self::Sym64(m) => product_rows("SymBlockCsr", (n, m.ncols), m, x, y, k, s, par),
            Self::Sym32(m) => product_rows("SymBlockCsr", (n, m.ncols), m, x, y, k, s, par),
            Self::Stencil64(m) if k == 1 => super::lattice::lattice_product(m, x, y, s, par),
            Self::Stencil32(m) if k == 1 => super::lattice::lattice_product(m, x, y, s, par),
            Self::Stencil64(m) => {
                product_rows("StencilBlockCsr", (n, m.ncols()), m, x, y, k, s, par)
            }
            Self::Stencil32(m) => {
                product_rows("StencilBlockCsr", (n, m.ncols()), m, x, y, k, s, par)
            }
        }
    }
}

fn stencil_summary<T: BlockValue>(m: &StencilBlockCsr<T>) -> String {
    format!(
        "{} of {} rows in {} stencil classes (the largest: {} rows of {} blocks), {} rows explicit",
        m.class_rows(),
        m.nrows(),
        m.classes(),
        m.stencil_rows(),
        m.stencil_len(),
        m.nrows() - m.class_rows()
    )
}
