//! The one block mat-vec kernel every storage of a 3×3-block operator goes through.
//!
//! A storage ([`super::BlockCsr`], [`super::BlockCsrF32`], [`super::SymBlockCsr`],
//! [`super::StencilBlockCsr`]) only says which blocks a row has, in which order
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
    /// Calls `f.block(column, block)` for the blocks of row `a` (row-major blocks, as
    /// `f64`).
    fn for_each_block(&self, a: usize, f: &mut impl BlockSink);

    /// The column offsets and blocks that rows `a..a + ROWS` all share, when they do (a
    /// stencil storage): the kernel then reads each block once for the ROWS rows. The blocks
    /// and their order must be those `for_each_block` hands for each of the rows.
    #[inline(always)]
    fn shared_rows(&self, _a: usize) -> Option<(&[i64], &[[Real; 9]])> {
        None
    }
}

/// What receives the blocks of a row: a closure `FnMut(column, block)`, or a kernel's own
/// accumulator whose `block` is always inlined into the storage's loop (a closure is inlined
/// only when LLVM judges it small: the 8-case closure was not, and the 8-case mat-vec ran
/// 3× slower than with its sums inlined).
pub(crate) trait BlockSink {
    fn block(&mut self, c: usize, m: [Real; 9]);
}

impl<F: FnMut(usize, [Real; 9])> BlockSink for F {
    #[inline(always)]
    fn block(&mut self, c: usize, m: [Real; 9]) {
        self(c, m)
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
    let avx2 = has_avx2();
    let rows = |first: usize, chunk: &mut [Real]| match k {
        1 => kernel_one(a, first, chunk, x, s),
        2 => fixed::<A, 2>(avx2, a, first, chunk, x, s),
        4 => fixed::<A, 4>(avx2, a, first, chunk, x, s),
        8 => fixed::<A, 8>(avx2, a, first, chunk, x, s),
        // (Groups of 8 cases per pass over a row were measured 1.5-2x slower at k = 16.)
        16 => fixed::<A, 16>(avx2, a, first, chunk, x, s),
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

/// Whether the kernels of several cases run their AVX2 copy: the CPU has AVX2 and
/// `SPM_NO_AVX2` is not set (to time or test the baseline code). Checked once.
pub(crate) fn has_avx2() -> bool {
    static AVX2: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVX2.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx2") && std::env::var_os("SPM_NO_AVX2").is_none()
        }
        #[cfg(not(target_arch = "x86_64"))]
        false
    })
}

/// [`kernel_fixed`], in its AVX2 copy when `avx2` (16 registers of 4 values instead of
/// SSE2's 16 of 2, so that the 3K sums stay in registers; the paper's L at 63³, h/dx 1.5,
/// two threads: k = 8 in 0.22–0.26 s with SSE2, 0.15 s with AVX2; k = 16 0.42–0.47 s and
/// 0.26–0.29 s). AVX2 without FMA: each lane
/// multiplies and adds as SSE2 does, in the same order, so the bits are the same (tested).
#[inline(always)]
fn fixed<A: RowBlocks, const K: usize>(
    avx2: bool,
    a: &A,
    first: usize,
    y: &mut [Real],
    x: &[Real],
    s: Real,
) {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: the CPU has AVX2 (has_avx2).
        unsafe { kernel_fixed_avx2::<A, K>(a, first, y, x, s) };
        return;
    }
    let _ = avx2;
    kernel_fixed_baseline::<A, K>(a, first, y, x, s)
}

/// [`kernel_fixed`] for the x86_64 baseline (a function of its own per K).
#[inline(never)]
fn kernel_fixed_baseline<A: RowBlocks, const K: usize>(
    a: &A,
    first: usize,
    y: &mut [Real],
    x: &[Real],
    s: Real,
) {
    kernel_fixed::<A, K>(a, first, y, x, s)
}

/// [`kernel_fixed`] compiled for AVX2 (a function of its own per K).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
fn kernel_fixed_avx2<A: RowBlocks, const K: usize>(
    a: &A,
    first: usize,
    y: &mut [Real],
    x: &[Real],
    s: Real,
) {
    kernel_fixed::<A, K>(a, first, y, x, s)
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
        a.for_each_block(first + r, &mut |c: usize, m: [Real; 9]| {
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
/// exactly as [`kernel_one`] sums it. (Always inlined, so that [`kernel_fixed_avx2`]
/// compiles it for AVX2.)
#[inline(always)]
fn kernel_fixed<A: RowBlocks, const K: usize>(
    a: &A,
    first: usize,
    y: &mut [Real],
    x: &[Real],
    s: Real,
) {
    for (r, out) in y.chunks_exact_mut(3 * K).enumerate() {
        let mut sums = FixedSums::<K> {
            acc: [[0.0; K]; 3],
            x,
        };
        a.for_each_block(first + r, &mut sums);
        for i in 0..3 {
            for q in 0..K {
                out[i * K + q] = sums.acc[i][q] * s;
            }
        }
    }
}

/// The K × 3 sums of one row of [`kernel_fixed`].
struct FixedSums<'a, const K: usize> {
    acc: [[Real; K]; 3],
    x: &'a [Real],
}

impl<const K: usize> BlockSink for FixedSums<'_, K> {
    #[inline(always)]
    fn block(&mut self, c: usize, m: [Real; 9]) {
        let base = 3 * K * c;
        // SAFETY: c < ncols (RowBlocks) and x.len() == 3 K ncols (asserted).
        let xs: &[Real] = unsafe { self.x.get_unchecked(base..base + 3 * K) };
        let acc = &mut self.acc;
        for q in 0..K {
            let (x0, x1, x2) = (xs[q], xs[K + q], xs[2 * K + q]);
            acc[0][q] += m[0] * x0 + m[1] * x1 + m[2] * x2;
            acc[1][q] += m[3] * x0 + m[4] * x1 + m[5] * x2;
            acc[2][q] += m[6] * x0 + m[7] * x1 + m[8] * x2;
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
        a.for_each_block(first + r, &mut |c: usize, m: [Real; 9]| {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A banded test matrix: rows share one stencil of offsets −1, 0, 1 (interior rows),
    /// the first and last rows lose the column outside.
    struct Band {
        n: usize,
        offsets: Vec<i64>,
        blocks: Vec<[Real; 9]>,
    }

    // SAFETY: every column handed out is in 0..n.
    unsafe impl RowBlocks for Band {
        fn for_each_block(&self, a: usize, f: &mut impl BlockSink) {
            for (&o, m) in self.offsets.iter().zip(&self.blocks) {
                let c = a as i64 + o;
                if (0..self.n as i64).contains(&c) {
                    f.block(c as usize, *m);
                }
            }
        }
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx2_copy_gives_the_baseline_bits() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut rng = crate::SplitMix64::new(7);
        let n = 37;
        let band = Band {
            n,
            offsets: vec![-1, 0, 1],
            blocks: (0..3)
                .map(|_| std::array::from_fn(|_| rng.next_symmetric()))
                .collect(),
        };
        macro_rules! both {
            ($k:literal) => {{
                let k = $k;
                let x: Vec<Real> = (0..3 * k * n).map(|_| rng.next_symmetric()).collect();
                let (mut y0, mut y1) = (vec![0.0; 3 * k * n], vec![0.0; 3 * k * n]);
                let s = 1.0 / 3.0;
                fixed::<Band, $k>(false, &band, 0, &mut y0, &x, s);
                fixed::<Band, $k>(true, &band, 0, &mut y1, &x, s);
                assert!(y0.iter().all(|&v| v != 0.0));
                for (i, (a, b)) in y0.iter().zip(&y1).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "k = {k}, entry {i}");
                }
            }};
        }
        both!(2);
        both!(4);
        both!(8);
        both!(16);
    }
}
