//! Construction of a [`Csr`] whose row lengths are known before its entries: the arrays are
//! allocated once at their final size and every row is written in place, so no per-row list
//! and no second copy of the matrix is ever held (the peak of an assembly is the matrix
//! itself). One writer per row: `Par::Rayon` writes the same bits as `Par::Seq`.

use super::csr::{Csr, CsrValue};
use crate::Par;
use rayon::prelude::*;
use std::ops::Range;

/// Rows per parallel task of [`fill_rows`]: large enough that a task outweighs its
/// scheduling, small enough that uneven rows balance over the threads.
const ROWS_PER_TASK: usize = 32;

/// The row pointers of rows of lengths `len(0), …, len(n − 1)` (n + 1 entries, from 0).
pub fn row_ptr_of(n: usize, len: impl Fn(usize) -> usize) -> Vec<usize> {
    let mut ptr = Vec::with_capacity(n + 1);
    let mut total = 0usize;
    ptr.push(0);
    for a in 0..n {
        total += len(a);
        ptr.push(total);
    }
    ptr
}

/// The arrays of a matrix under construction: the final row pointers, and the column and
/// value arrays at their final length, written row by row with [`fill_rows`].
pub struct RowFill<'a, V> {
    row_ptr: &'a [usize],
    cols: &'a mut [u32],
    values: &'a mut [V],
}

impl<V: CsrValue> Csr<V> {
    /// Allocates a matrix of pattern size `row_ptr` (row `a` holds
    /// `row_ptr[a + 1] − row_ptr[a]` entries), its values `zero` until `fill` writes them
    /// (through [`fill_rows`]), and validates the result.
    ///
    /// # Panics
    /// If a written row's columns are not strictly increasing or out of range (a caller bug).
    pub fn from_filled(
        ncols: usize,
        row_ptr: Vec<usize>,
        zero: V,
        fill: impl FnOnce(&mut RowFill<'_, V>),
    ) -> Self {
        let nnz = row_ptr[row_ptr.len() - 1];
        Self::from_pattern_filled(ncols, row_ptr, vec![0u32; nnz], zero, fill)
    }

    /// [`Csr::from_filled`] with the columns known too: `cols` (laid out by `row_ptr`) is
    /// handed to `fill` as written, which may leave it so and write the values only.
    ///
    /// # Panics
    /// If `cols` does not match `row_ptr`, or as [`Csr::from_filled`].
    pub fn from_pattern_filled(
        ncols: usize,
        row_ptr: Vec<usize>,
        mut cols: Vec<u32>,
        zero: V,
        fill: impl FnOnce(&mut RowFill<'_, V>),
    ) -> Self {
        let nrows = row_ptr.len() - 1;
        let nnz = row_ptr[nrows];
        assert_eq!(cols.len(), nnz, "{}::from_pattern_filled: columns", V::NAME);
        let mut values = vec![zero; nnz];
        fill(&mut RowFill {
            row_ptr: &row_ptr,
            cols: &mut cols,
            values: &mut values,
        });
        Self::try_from_parts(nrows, ncols, row_ptr, cols, values)
            .unwrap_or_else(|e| panic!("{}::from_filled: {e}", V::NAME))
    }
}

/// Writes the rows `rows` of `target`: `write(scratch, a, cols, values)` fills row `a`'s
/// slices (exactly its length, columns strictly increasing), with one `scratch` (from
/// `init`) per task; rows in parallel with `Par::Rayon`, each written by one call.
pub fn fill_rows<V, S, I, W>(
    target: &mut RowFill<'_, V>,
    rows: Range<usize>,
    par: Par,
    init: I,
    write: W,
) where
    V: CsrValue,
    I: Fn() -> S + Sync + Send,
    W: Fn(&mut S, usize, &mut [u32], &mut [V]) + Sync + Send,
{
    let ptr = target.row_ptr;
    let (start, end) = (ptr[rows.start], ptr[rows.end]);
    let mut cols = &mut target.cols[start..end];
    let mut values = &mut target.values[start..end];
    // Disjoint slices of ROWS_PER_TASK rows each, cut in row order.
    let mut tasks = Vec::with_capacity(rows.len().div_ceil(ROWS_PER_TASK));
    let mut first = rows.start;
    while first < rows.end {
        let last = (first + ROWS_PER_TASK).min(rows.end);
        let len = ptr[last] - ptr[first];
        let (c, c_rest) = std::mem::take(&mut cols).split_at_mut(len);
        let (v, v_rest) = std::mem::take(&mut values).split_at_mut(len);
        tasks.push((first..last, c, v));
        (cols, values) = (c_rest, v_rest);
        first = last;
    }
    let run = |scratch: &mut S, (range, mut c, mut v): (Range<usize>, &mut [u32], &mut [V])| {
        for a in range {
            let len = ptr[a + 1] - ptr[a];
            let (rc, c_rest) = std::mem::take(&mut c).split_at_mut(len);
            let (rv, v_rest) = std::mem::take(&mut v).split_at_mut(len);
            write(scratch, a, rc, rv);
            (c, v) = (c_rest, v_rest);
        }
    };
    match par {
        Par::Seq => {
            let mut scratch = init();
            tasks.into_iter().for_each(|t| run(&mut scratch, t));
        }
        Par::Rayon => tasks.into_par_iter().for_each_init(init, run),
    }
}

impl<V: CsrValue> Csr<V> {
    /// Assembles a matrix row by row when the row lengths are known first: row `a` has
    /// `len(a)` entries, which `write(scratch, a, cols, values)` writes (columns strictly
    /// increasing) into the final arrays ([`Csr::from_filled`], [`fill_rows`]).
    pub fn from_sized_rows<S, L, I, W>(
        nrows: usize,
        ncols: usize,
        par: Par,
        zero: V,
        len: L,
        init: I,
        write: W,
    ) -> Self
    where
        L: Fn(usize) -> usize,
        I: Fn() -> S + Sync + Send,
        W: Fn(&mut S, usize, &mut [u32], &mut [V]) + Sync + Send,
    {
        Self::from_filled(ncols, row_ptr_of(nrows, len), zero, |t| {
            fill_rows(t, 0..nrows, par, init, write)
        })
    }
}

/// Writes the rows `rows` of one array laid out by `row_ptr`: `out` holds the entries
/// `row_ptr[rows.start]..row_ptr[rows.end]`, and `write(scratch, a, slice)` fills row `a`'s
/// (exactly its length), with one `scratch` (from `init`) per task, in parallel with
/// `Par::Rayon`.
pub fn fill_slices<T, S, I, W>(
    row_ptr: &[usize],
    rows: Range<usize>,
    out: &mut [T],
    par: Par,
    init: I,
    write: W,
) where
    T: Send,
    I: Fn() -> S + Sync + Send,
    W: Fn(&mut S, usize, &mut [T]) + Sync + Send,
{
    let base = row_ptr[rows.start];
    assert_eq!(
        out.len(),
        row_ptr[rows.end] - base,
        "fill_slices: wrong length"
    );
    let mut rest = out;
    let mut tasks = Vec::with_capacity(rows.len().div_ceil(ROWS_PER_TASK));
    let mut first = rows.start;
    while first < rows.end {
        let last = (first + ROWS_PER_TASK).min(rows.end);
        let (chunk, r) = std::mem::take(&mut rest).split_at_mut(row_ptr[last] - row_ptr[first]);
        tasks.push((first..last, chunk));
        rest = r;
        first = last;
    }
    let run = |scratch: &mut S, (range, mut chunk): (Range<usize>, &mut [T])| {
        for a in range {
            let (row, r) = std::mem::take(&mut chunk).split_at_mut(row_ptr[a + 1] - row_ptr[a]);
            write(scratch, a, row);
            chunk = r;
        }
    };
    match par {
        Par::Seq => {
            let mut scratch = init();
            tasks.into_iter().for_each(|t| run(&mut scratch, t));
        }
        Par::Rayon => tasks.into_par_iter().for_each_init(init, run),
    }
}
