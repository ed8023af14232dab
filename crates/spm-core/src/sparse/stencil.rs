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
use crate::{Par, Real};
use rayon::prelude::*;
use std::collections::HashMap;

/// Flag of a class row's mark in `row_map` (the class's index in the low bits); an explicit
/// row's mark is its index among the explicit rows.
const CLASS: u32 = 1 << 31;

/// Candidate classes kept per pattern of column offsets: a row that matches none of them
/// (and finds the list full) is stored explicitly.
const CANDIDATES_PER_PATTERN: usize = 4096;

/// Rows a class needs to be kept (fewer: its rows are stored explicitly, where one copy of
/// the blocks costs no more than the class would).
const MIN_CLASS_ROWS: usize = 2;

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
    /// The rows of `a` (values rounded to `T`), with `bound = tolerance × max|a|`: a block
    /// whose values are all within `bound` of 0 is *negligible*; rows are grouped by the
    /// pattern of column offsets of their other blocks, and within a pattern (rows in order)
    /// a row joins the first class whose values it matches within `bound`, or founds a new
    /// one (its own values; at most 4096 per pattern); classes of
    /// fewer than 2 rows are dropped, their rows stored explicitly, and the
    /// classes numbered by their first row. `tolerance = 0` drops only zero blocks, which
    /// add exactly 0 to a finite product: the result is then the same bits as `a`'s.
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
        let (class_of, founders, deviation) = classes::<T>(a, bound, par);
        // The kept classes, numbered by their founding row.
        let mut count = vec![0usize; founders.len()];
        for c in class_of.iter().flatten() {
            count[*c] += 1;
        }
        let mut number = vec![u32::MAX; founders.len()];
        let mut kept: Vec<(usize, usize)> = founders
            .iter()
            .enumerate()
            .filter(|(c, _)| count[*c] >= MIN_CLASS_ROWS)
            .map(|(c, &r)| (r, c))
            .collect();
        kept.sort_unstable();
        let (mut class_ptr, mut offsets, mut stencil) = (vec![0], Vec::new(), Vec::new());
        for (i, &(r, c)) in kept.iter().enumerate() {
            number[c] = i as u32;
            for (o, b) in significant::<T>(a, r, bound) {
                offsets.push(o);
                stencil.push(b.map(|v| T::from_real(v).into()));
            }
            class_ptr.push(offsets.len());
        }
        let mut row_map = Vec::with_capacity(n);
        let mut row_ptr = vec![0];
        let (mut cols, mut blocks) = (Vec::new(), Vec::new());
        let mut dev = 0.0_f64;
        for r in 0..n {
            match class_of[r].map(|c| number[c]) {
                Some(k) if k != u32::MAX => {
                    dev = dev.max(deviation[r]);
                    row_map.push(CLASS | k);
                }
                _ => {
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
            class_ptr,
            offsets,
            stencil,
            row_map,
            row_ptr,
            cols,
            blocks,
            deviation: if scale > 0.0 { dev / scale } else { 0.0 },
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
    /// The class that rows `a..a + len` all have, when they do.
    #[inline]
    pub fn run_class(&self, a: usize, len: usize) -> Option<usize> {
        let m = self.row_map[a];
        (m & CLASS != 0 && self.row_map[a + 1..a + len].iter().all(|&v| v == m))
            .then_some((m & !CLASS) as usize)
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
            + self.class_ptr.len() * std::mem::size_of::<usize>()
            + self.blocks.len() * std::mem::size_of::<[T; 9]>()
            + self.row_map.len() * 4
            + self.row_ptr.len() * std::mem::size_of::<usize>()
            + self.cols.len() * 4
    }
}

/// The non-negligible blocks of row r (as rounded to `T`) with their column offsets.
fn significant<T: BlockValue>(
    a: &BlockCsr,
    r: usize,
    bound: Real,
) -> impl Iterator<Item = (i64, &[Real; 9])> + '_ {
    let (s, e) = (a.row_ptr()[r], a.row_ptr()[r + 1]);
    a.cols()[s..e]
        .iter()
        .zip(&a.blocks()[s..e])
        .filter(move |(_, b)| b.iter().any(|&v| !(T::from_real(v).into().abs() <= bound)))
        .map(move |(&c, b)| (c as i64 - r as i64, b))
}

/// Each row's class among the candidates (module docs of [`StencilBlockCsr::from_blocks`]),
/// the founding row of each candidate, and each row's deviation from its class. Patterns
/// are processed in parallel, the rows of one pattern in order (deterministic).
fn classes<T: BlockValue>(
    a: &BlockCsr,
    bound: Real,
    par: Par,
) -> (Vec<Option<usize>>, Vec<usize>, Vec<Real>) {
    let n = a.nrows();
    // FNV-1a of the offsets of the non-negligible blocks: groups rows by pattern (the
    // values are compared per row). (Not the assembled pattern: blocks at exactly the
    // support's reach come and go with the rounding of the positions.)
    let hash = |r: usize| {
        significant::<T>(a, r, bound).fold(0xcbf2_9ce4_8422_2325_u64, |h, (o, _)| {
            (h ^ o as u64).wrapping_mul(0x0000_0100_0000_01b3)
        })
    };
    let hashes: Vec<u64> = match par {
        Par::Seq => (0..n).map(hash).collect(),
        Par::Rayon => (0..n).into_par_iter().map(hash).collect(),
    };
    let mut groups: HashMap<u64, Vec<usize>> = HashMap::new();
    for (r, &h) in hashes.iter().enumerate() {
        groups.entry(h).or_default().push(r);
    }
    let mut groups: Vec<Vec<usize>> = groups.into_values().collect();
    groups.sort_unstable_by_key(|g| g[0]);
    // Within a pattern: (row, Some((candidate, deviation))) in row order.
    // Each row with its candidate and deviation, when it has one.
    type Assigned = Vec<(usize, Option<(usize, Real)>)>;
    let assign = |rows: &Vec<usize>| -> (Vec<usize>, Assigned) {
        let mut founders: Vec<usize> = Vec::new();
        let mut out = Vec::with_capacity(rows.len());
        // The class the previous row joined is tried first (rows of a class come in runs),
        // then the others in founding order; a mismatch is usually seen at the first block.
        let mut last = 0;
        for &r in rows {
            let try_one = |k: usize| deviation::<T>(a, r, founders[k], bound).map(|d| (k, d));
            let hit = (last < founders.len())
                .then(|| try_one(last))
                .flatten()
                .or_else(|| (0..founders.len()).filter(|&k| k != last).find_map(try_one));
            if let Some((k, _)) = hit {
                last = k;
            }
            let got = match hit {
                Some(h) => Some(h),
                None if founders.len() < CANDIDATES_PER_PATTERN => {
                    founders.push(r);
                    last = founders.len() - 1;
                    Some((last, 0.0))
                }
                None => None,
            };
            out.push((r, got));
        }
        (founders, out)
    };
    let per: Vec<_> = match par {
        Par::Seq => groups.iter().map(assign).collect(),
        Par::Rayon => groups.par_iter().map(assign).collect(),
    };
    let mut class_of = vec![None; n];
    let mut deviations = vec![0.0; n];
    let mut founders = Vec::new();
    for (f, rows) in per {
        let base = founders.len();
        founders.extend(f);
        for (r, got) in rows {
            if let Some((k, d)) = got {
                class_of[r] = Some(base + k);
                deviations[r] = d;
            }
        }
    }
    (class_of, founders, deviations)
}

/// Whether row `r` of `a` matches the class founded by row `f` (the same pattern of
/// non-negligible offsets, values within `bound` once rounded to `T`): then its largest
/// deviation (or dropped negligible value), else `None`.
fn deviation<T: BlockValue>(a: &BlockCsr, r: usize, f: usize, bound: Real) -> Option<Real> {
    let mut class = significant::<T>(a, f, bound);
    let (s, e) = (a.row_ptr()[r], a.row_ptr()[r + 1]);
    let mut dev = 0.0_f64;
    let mut next = class.next();
    for (&c, b) in a.cols()[s..e].iter().zip(&a.blocks()[s..e]) {
        let o = c as i64 - r as i64;
        let t = b.map(T::from_real);
        match next {
            Some((fo, fb)) if fo == o => {
                for (v, w) in t.iter().zip(fb) {
                    dev = dev.max(((*v).into() - T::from_real(*w).into()).abs());
                }
                next = class.next();
            }
            _ => dev = dev.max(t.iter().fold(0.0, |m, &v| m.max(v.into().abs()))),
        }
        if !(dev <= bound) {
            return None;
        }
    }
    next.is_none().then_some(dev)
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
