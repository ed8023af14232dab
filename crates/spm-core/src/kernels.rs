//! The one block mat-vec kernel every storage of a 3×3-block operator goes through.
//!
//! A storage ([`crate::BlockCsr`], [`crate::BlockCsrF32`], [`crate::SymBlockCsr`],
//! [`crate::StencilBlockCsr`]) only says which blocks a row has, in which order
//! ([`RowBlocks`]); the arithmetic is here, once. So two storages that hand the same block
//! values in the same order give the same bits, and any storage gives the same bits at any
//! thread count (rows are split into fixed tasks, one writer per row).

use crate::{Par, Real};
use rayon::prelude::*;

/// Rows per rayon task in the mat-vec: large enough to amortise scheduling, small enough to
/// balance two to a few dozen threads. Results do not depend on it (one writer per row).
pub(crate) const ROWS_PER_TASK: usize = 256;

/// A value type of stored blocks: `f64`, or `f32` widened exactly to `f64` before each
/// product.
pub trait BlockValue: Copy + Into<Real> + Send + Sync + PartialEq + 'static {
    /// The nearest value of this type (`f32`: round to nearest).
    fn from_real(v: Real) -> Self;
}

impl BlockValue for f64 {
    #[inline]
    fn from_real(v: Real) -> Self {
        v
    }
}

impl BlockValue for f32 {
    #[inline]
    fn from_real(v: Real) -> Self {
        v as f32
    }
}

/// The blocks of each row of a block matrix, in storage order.
///
/// # Safety
/// Implementors guarantee that every column handed to `f` is below the matrix's `ncols`
/// (checked when the storage is built): the kernels read `x` without bounds checks.
pub(crate) unsafe trait RowBlocks: Sync {
    /// Calls `f(column, block)` for the blocks of row `a` (row-major blocks, as `f64`).
    fn for_each_block(&self, a: usize, f: impl FnMut(usize, [Real; 9]));

    /// The column offsets and blocks that rows `a..a + ROWS` all share, when they do (a
    /// stencil storage): the kernel then reads each block once for the ROWS rows. The blocks
    /// and their order must be those `for_each_block` hands for each of the rows.
    #[inline(always)]
    fn shared_rows(&self, _a: usize) -> Option<(&[i64], &[[Real; 9]])> {
        None
    }
}

/// Rows that [`kernel_one`] multiplies together when they share a stencil.
pub(crate) const ROWS: usize = 4;

/// Blocks ahead of the one being multiplied whose cache line is requested: the block
/// stream is read once, and the hardware prefetcher alone leaves the core waiting (the
/// paper's L at 63³, h/dx 1, one thread: 7.8 GB/s without, 9.2 / 10.1 / 12.2 / 12.0 GB/s
/// with 8 / 16 / 32 / 64–256 blocks ahead).
pub(crate) const PREFETCH_AHEAD: usize = 32;

/// Asks for the cache line of `v[i]` (a hint: it never faults, also past the end).
#[inline(always)]
pub(crate) fn prefetch<T>(v: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetching is a hint that never faults, whatever the address; SSE is part
    // of the x86_64 baseline.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>(v.as_ptr().wrapping_add(i) as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (v, i);
}

/// `x[i]` without a bounds check.
///
/// # Safety
/// `i < x.len()`: the kernels pass `3 c + j` (`j < 3`, or `3 k c + j` with `j < 3k`) for a
/// column `c < ncols` of a [`RowBlocks`] storage, and [`product_rows`] asserts
/// `x.len() == 3 k ncols`.
#[inline(always)]
unsafe fn at(x: &[Real], i: usize) -> Real {
    debug_assert!(i < x.len());
    *x.get_unchecked(i)
}

/// `Y = s · A X` for `k` cases stored dof-major (k = 1: interleaved 3-vectors): the lengths
/// checked, rows split over rayon tasks of [`ROWS_PER_TASK`] rows, one writer per row. The
/// factor `s` multiplies each finished row sum (`s = 1` leaves it exact).
#[allow(clippy::too_many_arguments)]
pub(crate) fn product_rows<A: RowBlocks>(
    what: &str,
    (nrows, ncols): (usize, usize),
    a: &A,
    x: &[Real],
    y: &mut [Real],
    k: usize,
    s: Real,
    par: Par,
) {
    assert!(k >= 1, "{what}::mul_multi: k must be >= 1");
    assert_eq!(x.len(), 3 * k * ncols, "{what}: x has the wrong length");
    assert_eq!(y.len(), 3 * k * nrows, "{what}: y has the wrong length");
    let rows = |first: usize, chunk: &mut [Real]| match k {
        1 => kernel_one(a, first, chunk, x, s),
        2 => kernel_fixed::<A, 2>(a, first, chunk, x, s),
        4 => kernel_fixed::<A, 4>(a, first, chunk, x, s),
        8 => kernel_fixed::<A, 8>(a, first, chunk, x, s),
        // (Groups of 8 cases per pass over a row were measured 1.5-2x slower at k = 16.)
        16 => kernel_fixed::<A, 16>(a, first, chunk, x, s),
        _ => kernel_multi(a, first, chunk, x, k, s),
    };
    match par {
        Par::Seq => rows(0, y),
        Par::Rayon => y
            .par_chunks_mut(3 * k * ROWS_PER_TASK)
            .enumerate()
            .for_each(|(t, chunk)| rows(t * ROWS_PER_TASK, chunk)),
    }
}

/// Rows `first..first + y.len()/3` of `s · A x` into `y`.
#[inline]
fn kernel_one<A: RowBlocks>(a: &A, first: usize, y: &mut [Real], x: &[Real], s: Real) {
    let rows = y.len() / 3;
    let mut r = 0;
    while r < rows {
        if r + ROWS <= rows {
            if let Some((offsets, blocks)) = a.shared_rows(first + r) {
                // ROWS rows at once, each summed in the order of its own blocks (the same
                // bits as row by row), each shared block loaded once.
                let mut acc = [[0.0; 3]; ROWS];
                let a0 = (first + r) as i64;
                for (&o, m) in offsets.iter().zip(blocks) {
                    let base = 3 * (a0 + o) as usize;
                    // SAFETY: the columns a0 + o + j (j < ROWS) are those of the rows' own
                    // blocks, < ncols (RowBlocks), and x.len() == 3 ncols (asserted).
                    let xs: &[Real] = unsafe { x.get_unchecked(base..base + 3 * ROWS) };
                    for j in 0..ROWS {
                        let (x0, x1, x2) = (xs[3 * j], xs[3 * j + 1], xs[3 * j + 2]);
                        acc[j][0] += m[0] * x0 + m[1] * x1 + m[2] * x2;
                        acc[j][1] += m[3] * x0 + m[4] * x1 + m[5] * x2;
                        acc[j][2] += m[6] * x0 + m[7] * x1 + m[8] * x2;
                    }
                }
                for j in 0..ROWS {
                    for i in 0..3 {
                        y[3 * (r + j) + i] = acc[j][i] * s;
                    }
                }
                r += ROWS;
                continue;
            }
        }
        let out = &mut y[3 * r..3 * r + 3];
        let (mut y0, mut y1, mut y2) = (0.0, 0.0, 0.0);
        a.for_each_block(first + r, |c, m| {
            let c = 3 * c;
            // SAFETY: c / 3 < ncols (RowBlocks) and x.len() == 3 ncols (asserted).
            let (x0, x1, x2) = unsafe { (at(x, c), at(x, c + 1), at(x, c + 2)) };
            y0 += m[0] * x0 + m[1] * x1 + m[2] * x2;
            y1 += m[3] * x0 + m[4] * x1 + m[5] * x2;
            y2 += m[6] * x0 + m[7] * x1 + m[8] * x2;
        });
        out[0] = y0 * s;
        out[1] = y1 * s;
        out[2] = y2 * s;
        r += 1;
    }
}

/// [`kernel_one`] for `K` cases stored dof-major, the row's sums in registers (arrays of
/// compile-time length, which the compiler keeps in vector registers); case q is summed
/// exactly as [`kernel_one`] sums it.
#[inline]
fn kernel_fixed<A: RowBlocks, const K: usize>(
    a: &A,
    first: usize,
    y: &mut [Real],
    x: &[Real],
    s: Real,
) {
    for (r, out) in y.chunks_exact_mut(3 * K).enumerate() {
        let mut acc = [[0.0; K]; 3];
        a.for_each_block(first + r, |c, m| {
            let base = 3 * K * c;
            // SAFETY: c < ncols (RowBlocks) and x.len() == 3 K ncols (asserted).
            let xs: &[Real] = unsafe { x.get_unchecked(base..base + 3 * K) };
            for q in 0..K {
                let (x0, x1, x2) = (xs[q], xs[K + q], xs[2 * K + q]);
                acc[0][q] += m[0] * x0 + m[1] * x1 + m[2] * x2;
                acc[1][q] += m[3] * x0 + m[4] * x1 + m[5] * x2;
                acc[2][q] += m[6] * x0 + m[7] * x1 + m[8] * x2;
            }
        });
        for i in 0..3 {
            for q in 0..K {
                out[i * K + q] = acc[i][q] * s;
            }
        }
    }
}

/// [`kernel_one`] for any `k` cases stored dof-major; each row accumulates in place in its
/// own slice of y (no scratch per call), and case q is summed exactly as [`kernel_one`]
/// sums it.
fn kernel_multi<A: RowBlocks>(a: &A, first: usize, y: &mut [Real], x: &[Real], k: usize, s: Real) {
    for (r, out) in y.chunks_exact_mut(3 * k).enumerate() {
        out.iter_mut().for_each(|v| *v = 0.0);
        let (y0, rest) = out.split_at_mut(k);
        let (y1, y2) = rest.split_at_mut(k);
        a.for_each_block(first + r, |c, m| {
            let base = 3 * k * c;
            let (x0, rest) = x[base..base + 3 * k].split_at(k);
            let (x1, x2) = rest.split_at(k);
            for q in 0..k {
                y0[q] += m[0] * x0[q] + m[1] * x1[q] + m[2] * x2[q];
                y1[q] += m[3] * x0[q] + m[4] * x1[q] + m[5] * x2[q];
                y2[q] += m[6] * x0[q] + m[7] * x1[q] + m[8] * x2[q];
            }
        });
        out.iter_mut().for_each(|v| *v *= s);
    }
}
