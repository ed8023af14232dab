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
use super::kernels::{prefetch, product_rows, BlockSink, BlockValue, RowBlocks};
use super::kernels::{PREFETCH_AHEAD, ROWS};
use crate::{Par, Real};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Flag bit of a symmetric block in [`SymBlockCsr`]'s column indices.
const SYM: u32 = 1 << 31;
/// Row mark of a stencil row in [`StencilBlockCsr`].
const STENCIL_ROW: u32 = u32::MAX;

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

/// A block matrix whose rows that repeat one stencil (column offsets relative to the row and
/// block values) are stored once.
#[derive(Clone, Debug, PartialEq)]
pub struct StencilBlockCsr<T> {
    nrows: usize,
    ncols: usize,
    /// Column offsets of the stencil relative to its row, increasing.
    offsets: Vec<i64>,
    /// The stencil's blocks, rounded to `T` and held widened to `f64` (exactly): it is small
    /// and read for every stencil row, so it is kept in the form the kernel multiplies.
    stencil: Vec<[Real; 9]>,
    /// [`STENCIL_ROW`], or the row's index among the explicit rows.
    row_map: Vec<u32>,
    /// The explicit rows (`explicit_rows + 1` pointers).
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    blocks: Vec<[T; 9]>,
    /// Largest |stored − stencil| (or dropped negligible value) over the rows that use the
    /// stencil, relative to max|L| (0 with tolerance 0).
    deviation: Real,
}

impl<T: BlockValue> StencilBlockCsr<T> {
    /// The rows of `a` (values rounded to `T`), with `bound = tolerance × max|a|`: a block
    /// whose values are all within `bound` of 0 is *negligible*; the stencil is the most
    /// frequent pattern of column offsets of the other blocks, with the values of the middle
    /// row of that pattern; a row whose non-negligible blocks have the stencil's offsets and
    /// values within `bound` of the stencil's uses it, every other row is stored explicitly
    /// (all its blocks). `tolerance = 0` drops only zero blocks, which add exactly 0 to a
    /// finite product: the result is then the same bits as `a`'s.
    pub fn from_blocks(a: &BlockCsr, tolerance: Real, par: Par) -> Self {
        let n = a.nrows();
        let block_max = |b: &[Real; 9]| b.iter().fold(0.0_f64, |m, &v| m.max(v.abs()));
        let scale = match par {
            Par::Seq => a.blocks().iter().map(block_max).fold(0.0, f64::max),
            Par::Rayon => a
                .blocks()
                .par_iter()
                .map(block_max)
                .reduce(|| 0.0, f64::max),
        };
        let bound = tolerance * scale;
        let (offsets, stencil) = Self::stencil_of(a, bound, par);
        // Per row: None (explicit) or Some(largest deviation from the stencil).
        let matches = |r: usize| Self::deviation_of(a, r, &offsets, &stencil, bound);
        let found: Vec<Option<Real>> = match par {
            Par::Seq => (0..n).map(matches).collect(),
            Par::Rayon => (0..n).into_par_iter().map(matches).collect(),
        };
        let mut row_map = Vec::with_capacity(n);
        let mut row_ptr = vec![0];
        let (mut cols, mut blocks) = (Vec::new(), Vec::new());
        let mut deviation = 0.0_f64;
        for (r, m) in found.iter().enumerate() {
            match m {
                Some(d) => {
                    deviation = deviation.max(*d);
                    row_map.push(STENCIL_ROW);
                }
                None => {
                    let (s, e) = (a.row_ptr()[r], a.row_ptr()[r + 1]);
                    row_map.push((row_ptr.len() - 1) as u32);
                    cols.extend_from_slice(&a.cols()[s..e]);
                    blocks.extend(a.blocks()[s..e].iter().map(|b| b.map(T::from_real)));
                    row_ptr.push(cols.len());
                }
            }
        }
        Self {
            nrows: n,
            ncols: a.ncols(),
            offsets,
            stencil,
            row_map,
            row_ptr,
            cols,
            blocks,
            deviation: if scale > 0.0 { deviation / scale } else { 0.0 },
        }
    }

    /// The stencil of `a` for the bound of negligible values: the most frequent pattern of
    /// column offsets of the non-negligible blocks of a row (ties to the pattern that starts
    /// first), with the values of the middle row of that pattern (rounded to `T`, widened).
    fn stencil_of(a: &BlockCsr, bound: Real, par: Par) -> (Vec<i64>, Vec<[Real; 9]>) {
        let n = a.nrows();
        let significant = |r: usize| {
            let (s, e) = (a.row_ptr()[r], a.row_ptr()[r + 1]);
            a.cols()[s..e]
                .iter()
                .zip(&a.blocks()[s..e])
                .filter(move |(_, b)| b.iter().any(|&v| !(T::from_real(v).into().abs() <= bound)))
                .map(move |(&c, b)| (c as i64 - r as i64, b))
        };
        // FNV-1a of the offsets: groups rows by pattern (equality is checked by the caller).
        let hash = |r: usize| {
            significant(r).fold(0xcbf2_9ce4_8422_2325_u64, |h, (o, _)| {
                (h ^ o as u64).wrapping_mul(0x0000_0100_0000_01b3)
            })
        };
        let hashes: Vec<u64> = match par {
            Par::Seq => (0..n).map(hash).collect(),
            Par::Rayon => (0..n).into_par_iter().map(hash).collect(),
        };
        let mut groups: HashMap<u64, (usize, usize)> = HashMap::new();
        for (r, &h) in hashes.iter().enumerate() {
            groups.entry(h).or_insert((0, r)).0 += 1;
        }
        // The largest group; ties go to the one that starts first (deterministic).
        let best = groups
            .values()
            .max_by(|x, y| x.0.cmp(&y.0).then(y.1.cmp(&x.1)))
            .copied();
        match best {
            Some((count, first)) => {
                let h = hashes[first];
                let middle = (first..n)
                    .filter(|&r| hashes[r] == h)
                    .nth(count / 2)
                    .expect("the group has count members");
                significant(middle)
                    .map(|(o, b)| (o, b.map(|v| T::from_real(v).into())))
                    .unzip()
            }
            None => (Vec::new(), Vec::new()),
        }
    }

    /// Whether row `r` of `a` uses the stencil: its non-negligible blocks have the
    /// stencil's offsets and values within `bound` of the stencil's; then the largest
    /// deviation (or dropped negligible value), else `None`.
    fn deviation_of(
        a: &BlockCsr,
        r: usize,
        offsets: &[i64],
        stencil: &[[Real; 9]],
        bound: Real,
    ) -> Option<Real> {
        if stencil.is_empty() {
            return None;
        }
        let (s, e) = (a.row_ptr()[r], a.row_ptr()[r + 1]);
        let mut dev = 0.0_f64;
        let mut j = 0;
        for (&c, b) in a.cols()[s..e].iter().zip(&a.blocks()[s..e]) {
            let o = c as i64 - r as i64;
            let t = b.map(T::from_real);
            if j < offsets.len() && offsets[j] == o {
                for (v, w) in t.iter().zip(&stencil[j]) {
                    dev = dev.max(((*v).into() - *w).abs());
                }
                j += 1;
            } else {
                dev = dev.max(t.iter().fold(0.0, |m, &v| m.max(v.into().abs())));
            }
            if !(dev <= bound) {
                return None;
            }
        }
        (j == offsets.len()).then_some(dev)
    }

    /// Number of block rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Rows that use the stencil.
    pub fn stencil_rows(&self) -> usize {
        self.nrows - (self.row_ptr.len() - 1)
    }
    /// Blocks of the stencil.
    pub fn stencil_len(&self) -> usize {
        self.stencil.len()
    }
    /// Largest |stored − stencil| (or dropped negligible value) of a stencil row, relative to
    /// max|L|.
    pub fn deviation(&self) -> Real {
        self.deviation
    }
    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.offsets.len() * 8
            + self.stencil.len() * std::mem::size_of::<[Real; 9]>()
            + self.blocks.len() * std::mem::size_of::<[T; 9]>()
            + self.row_map.len() * 4
            + self.row_ptr.len() * std::mem::size_of::<usize>()
            + self.cols.len() * 4
    }
}

// SAFETY: the columns are validated (< ncols) when the storage is built.
unsafe impl<T: BlockValue> RowBlocks for StencilBlockCsr<T> {
    #[inline(always)]
    fn for_each_block(&self, a: usize, f: &mut impl BlockSink) {
        let e = self.row_map[a];
        if e == STENCIL_ROW {
            for (&o, b) in self.offsets.iter().zip(&self.stencil) {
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
        self.row_map[a..a + ROWS]
            .iter()
            .all(|&m| m == STENCIL_ROW)
            .then_some((&self.offsets[..], &self.stencil[..]))
    }
}

/// The stepping operator L in the storage and precision a scene asks for
/// (`operators.storage`, `operators.precision`).
#[derive(Clone, Debug)]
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
            Self::Stencil64(m) => product_rows("StencilBlockCsr", (n, m.ncols), m, x, y, k, s, par),
            Self::Stencil32(m) => product_rows("StencilBlockCsr", (n, m.ncols), m, x, y, k, s, par),
        }
    }
}

fn stencil_summary<T: BlockValue>(m: &StencilBlockCsr<T>) -> String {
    format!(
        "{} of {} rows share a stencil of {} blocks, {} rows explicit",
        m.stencil_rows(),
        m.nrows(),
        m.stencil_len(),
        m.nrows() - m.stencil_rows()
    )
}
