//! The lattice kernel: the product of a [`StencilBlockCsr`] with one vector, its stencil rows
//! applied as a translation-invariant stencil on the lattice.
//!
//! The rows of one class of a lattice (the interior rows, the rows at one depth under a
//! face, …) come in runs of consecutive indices along x. The kernel takes each run of at
//! least [`LANES`] rows in groups of [`LANES`] consecutive rows (the last group moved back to
//! end with the run: its first rows are computed twice, to the same bits) and, for each of
//! the class's blocks (column offset o, values m), multiplies m with the x values of the rows
//! a + o, which are [`LANES`] consecutive particles: read from x split by component (x₀, x₁,
//! x₂, each contiguous, made once per product), they are three contiguous loads, and the 9
//! products and sums of each block run across the lanes in vector registers — no column
//! index, no gather, each block read once for the group. The other class rows (the rows
//! near the x faces, each of its own class) are taken four at a time with their classes'
//! blocks stored by columns, the three sums of a row in one register; explicit rows go
//! through the row-by-row kernel. Every row is summed in the order of its own blocks with the
//! association of the block kernel, acc += (m₀x₀ + m₁x₁) + m₂x₂ (without fused
//! multiply-adds), so the product is the same bits as the row-by-row kernel's (tested) at any
//! thread count.

use super::kernels::{BlockSink, BlockValue, RowBlocks, ROWS_PER_TASK};
use super::stencil::StencilBlockCsr;
use crate::{Par, Real};
use rayon::prelude::*;
use std::cell::RefCell;

/// Rows the kernel multiplies together: 3 × 8 sums in six 4-wide registers (AVX2).
pub const LANES: usize = 8;

thread_local! {
    /// x by components, kept between products (a fresh allocation per product would touch
    /// fresh pages every step).
    static SPLIT: RefCell<Vec<Real>> = const { RefCell::new(Vec::new()) };
}

/// `y = s · A x` for one interleaved 3-vector x (the lattice kernel, module docs).
pub(crate) fn lattice_product<T: BlockValue>(
    a: &StencilBlockCsr<T>,
    x: &[Real],
    y: &mut [Real],
    s: Real,
    par: Par,
) {
    let (nrows, ncols) = (a.nrows(), a.ncols());
    assert_eq!(
        x.len(),
        3 * ncols,
        "StencilBlockCsr: x has the wrong length"
    );
    assert_eq!(
        y.len(),
        3 * nrows,
        "StencilBlockCsr: y has the wrong length"
    );
    SPLIT.with(|cell| {
        let mut split = cell.borrow_mut();
        split.resize(3 * ncols, 0.0);
        let (x0, rest) = split.split_at_mut(ncols);
        let (x1, x2) = rest.split_at_mut(ncols);
        const PIECE: usize = 4096;
        type Pieces<'a> = ((&'a mut [Real], &'a mut [Real]), &'a mut [Real]);
        let fill = |(c, ((p0, p1), p2)): (usize, Pieces<'_>)| {
            for j in 0..p0.len() {
                let k = 3 * (c * PIECE + j);
                (p0[j], p1[j], p2[j]) = (x[k], x[k + 1], x[k + 2]);
            }
        };
        match par {
            Par::Seq => x0
                .chunks_mut(PIECE)
                .zip(x1.chunks_mut(PIECE))
                .zip(x2.chunks_mut(PIECE))
                .enumerate()
                .for_each(fill),
            Par::Rayon => x0
                .par_chunks_mut(PIECE)
                .zip(x1.par_chunks_mut(PIECE))
                .zip(x2.par_chunks_mut(PIECE))
                .enumerate()
                .for_each(fill),
        }
        let xs = [&x0[..], &x1[..], &x2[..]];
        let avx2 = super::kernels::has_avx2();
        let rows = |first: usize, chunk: &mut [Real]| rows_of(a, first, chunk, x, xs, s, avx2);
        match par {
            Par::Seq => rows(0, y),
            Par::Rayon => y
                .par_chunks_mut(3 * ROWS_PER_TASK)
                .enumerate()
                .for_each(|(t, chunk)| rows(t * ROWS_PER_TASK, chunk)),
        }
    });
}

/// Rows `first..first + y.len()/3` of `s · A x`: groups of [`LANES`] stencil rows by the
/// lattice kernel, every other row by the row-by-row kernel's arithmetic.
fn rows_of<T: BlockValue>(
    a: &StencilBlockCsr<T>,
    first: usize,
    y: &mut [Real],
    x: &[Real],
    xs: [&[Real]; 3],
    s: Real,
    avx2: bool,
) {
    let rows = y.len() / 3;
    let mut r = 0;
    while r < rows {
        let at = first + r;
        // A run of rows of one class: groups of LANES, the last one moved back to end with
        // the run (its first rows computed twice, to the same bits).
        let run = a.run_len(at, rows - r);
        if run >= LANES {
            let c = a.class_of(at).expect("a run of class rows");
            let (offsets, stencil) = a.class(c);
            let starts = (0..run - LANES).step_by(LANES).chain([run - LANES]);
            for g in starts {
                let out = &mut y[3 * (r + g)..3 * (r + g + LANES)];
                #[cfg(target_arch = "x86_64")]
                if avx2 {
                    // SAFETY: the CPU has AVX2 (has_avx2); the rows' columns at + o + l are
                    // those of their own class blocks, < ncols.
                    unsafe { group_avx2(offsets, stencil, at + g, out, xs, s) };
                    continue;
                }
                let _ = avx2;
                // SAFETY: as above.
                unsafe { group(offsets, stencil, at + g, out, xs, s) };
            }
            r += run;
            continue;
        }
        #[cfg(target_arch = "x86_64")]
        if avx2 && a.class_of(at).is_some() {
            // Four class rows (of any classes) at once when they are, else this one.
            let four = r + 4 <= rows && (at..at + 4).all(|b| a.class_of(b).is_some());
            let len = if four { 4 } else { 1 };
            let row = |q: usize| {
                let c = a.class_of(at + q).expect("a class row");
                let (offsets, columns) = a.class_columns(c);
                (offsets, columns, at + q)
            };
            // SAFETY: the CPU has AVX2; a row's columns at + o are its own blocks', < ncols.
            let sums = if four {
                unsafe { rows_avx2([row(0), row(1), row(2), row(3)], x) }
            } else {
                let (o, c, b) = row(0);
                [unsafe { row_avx2(o, c, b, x) }; 4]
            };
            for (q, acc) in sums.iter().take(len).enumerate() {
                for i in 0..3 {
                    y[3 * (r + q) + i] = acc[i] * s;
                }
            }
            r += len;
            continue;
        }
        let mut sum = RowSum { acc: [0.0; 3], x };
        a.for_each_block(at, &mut sum);
        for i in 0..3 {
            y[3 * r + i] = sum.acc[i] * s;
        }
        r += 1;
    }
}

/// One row's sums, as the row-by-row kernel forms them.
struct RowSum<'a> {
    acc: [Real; 3],
    x: &'a [Real],
}

impl BlockSink for RowSum<'_> {
    #[inline(always)]
    fn block(&mut self, c: usize, m: [Real; 9]) {
        let (x0, x1, x2) = (self.x[3 * c], self.x[3 * c + 1], self.x[3 * c + 2]);
        self.acc[0] += m[0] * x0 + m[1] * x1 + m[2] * x2;
        self.acc[1] += m[3] * x0 + m[4] * x1 + m[5] * x2;
        self.acc[2] += m[6] * x0 + m[7] * x1 + m[8] * x2;
    }
}

/// [`group`] in AVX2 registers, written out: the compiler's own vectorisation of [`group`]
/// mixed lanes and block values with shuffles and kept sums on the stack (measured 0.15 of
/// the FMA limit). Per block: six loads of x (2 × 4 lanes × 3 components), each value
/// broadcast once, and per component i the sums (m_i0 x₀ + m_i1 x₁) + m_i2 x₂ added to the
/// six accumulators — multiplies and adds, no FMA, in [`group`]'s order: the same bits.
///
/// # Safety
/// The CPU has AVX2; `at + o + l < xs[c].len()` for every offset o and lane l.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn group_avx2(
    offsets: &[i64],
    stencil: &[[Real; 9]],
    at: usize,
    out: &mut [Real],
    xs: [&[Real]; 3],
    s: Real,
) {
    use std::arch::x86_64::*;
    const _: () = assert!(LANES == 8, "group_avx2 holds 8 lanes in two registers");
    let z = _mm256_setzero_pd();
    let mut acc = [[z; 2]; 3];
    let (p0, p1, p2) = (xs[0].as_ptr(), xs[1].as_ptr(), xs[2].as_ptr());
    for (&o, m) in offsets.iter().zip(stencil) {
        let b = (at as i64 + o) as usize;
        // Input component j outer: x_j's two registers at a time, the partial sums
        // t_i = (m_i0 x₀ + m_i1 x₁) + m_i2 x₂ of the three components held (6 + 6 + 2 + 2
        // registers: no accumulator spilled to the stack).
        let mut t = [[z; 2]; 3];
        for (j, p) in [p0, p1, p2].into_iter().enumerate() {
            // SAFETY: the caller's: b + 7 is a column of the rows' own blocks.
            let x = unsafe { [_mm256_loadu_pd(p.add(b)), _mm256_loadu_pd(p.add(b + 4))] };
            for i in 0..3 {
                let v = _mm256_set1_pd(m[3 * i + j]);
                for h in 0..2 {
                    let prod = _mm256_mul_pd(v, x[h]);
                    t[i][h] = if j == 0 {
                        prod
                    } else {
                        _mm256_add_pd(t[i][h], prod)
                    };
                }
            }
        }
        for i in 0..3 {
            for h in 0..2 {
                acc[i][h] = _mm256_add_pd(acc[i][h], t[i][h]);
            }
        }
    }
    let mut sums = [[0.0; LANES]; 3];
    for i in 0..3 {
        // SAFETY: sums[i] holds 8 values.
        unsafe {
            _mm256_storeu_pd(sums[i].as_mut_ptr(), acc[i][0]);
            _mm256_storeu_pd(sums[i].as_mut_ptr().add(4), acc[i][1]);
        }
    }
    for l in 0..LANES {
        for i in 0..3 {
            out[3 * l + i] = sums[i][l] * s;
        }
    }
}

/// One class row outside a group: per block, its three padded columns times the broadcast
/// x₀, x₁, x₂ of the block's particle, (c₀x₀ + c₁x₁) + c₂x₂ added to one register of the
/// three sums — per component the row kernel's order (multiplies and adds, no FMA): the same
/// bits, 6 vector operations a block instead of 18 scalar ones.
///
/// # Safety
/// The CPU has AVX2; `3 (at + o) + 2 < x.len()` for every offset o.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_avx2(
    offsets: &[i64],
    columns: &[[[Real; 4]; 3]],
    at: usize,
    x: &[Real],
) -> [Real; 3] {
    use std::arch::x86_64::*;
    let mut acc = _mm256_setzero_pd();
    let p = x.as_ptr();
    for (&o, c) in offsets.iter().zip(columns) {
        // SAFETY: the caller's.
        acc = _mm256_add_pd(acc, unsafe { block_avx2(p, at, o, c) });
    }
    let mut out = [0.0; 4];
    // SAFETY: out holds 4 values.
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), acc) };
    [out[0], out[1], out[2]]
}

/// A class row's block `(o, c)` times x: `(c₀x₀ + c₁x₁) + c₂x₂` with the broadcast x of the
/// block's particle ([`row_avx2`]).
///
/// # Safety
/// AVX2; `3 (at + o) + 2 < x.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn block_avx2(
    p: *const Real,
    at: usize,
    o: i64,
    c: &[[Real; 4]; 3],
) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let b = 3 * (at as i64 + o) as usize;
    // SAFETY: the caller's; each column holds 4 values.
    unsafe {
        let (x0, x1, x2) = (
            _mm256_broadcast_sd(&*p.add(b)),
            _mm256_broadcast_sd(&*p.add(b + 1)),
            _mm256_broadcast_sd(&*p.add(b + 2)),
        );
        _mm256_add_pd(
            _mm256_add_pd(
                _mm256_mul_pd(_mm256_loadu_pd(c[0].as_ptr()), x0),
                _mm256_mul_pd(_mm256_loadu_pd(c[1].as_ptr()), x1),
            ),
            _mm256_mul_pd(_mm256_loadu_pd(c[2].as_ptr()), x2),
        )
    }
}

/// A class row: its class's offsets and blocks by columns, and its index.
type ClassRow<'a> = (&'a [i64], &'a [[[Real; 4]; 3]], usize);

/// Four class rows (any classes) as [`row_avx2`] each, interleaved over their common length
/// so that four sums are in flight (one row's sums wait on the add latency), then each row's
/// remaining blocks: every row in its own blocks' order, the same bits.
///
/// # Safety
/// As [`row_avx2`], for each row.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rows_avx2(rows: [ClassRow<'_>; 4], x: &[Real]) -> [[Real; 3]; 4] {
    use std::arch::x86_64::*;
    let p = x.as_ptr();
    let common = rows.iter().map(|r| r.0.len()).min().unwrap_or(0);
    let mut acc = [_mm256_setzero_pd(); 4];
    for k in 0..common {
        for q in 0..4 {
            let (o, c, at) = rows[q];
            // SAFETY: the caller's.
            acc[q] = _mm256_add_pd(acc[q], unsafe { block_avx2(p, at, o[k], &c[k]) });
        }
    }
    let mut out = [[0.0; 3]; 4];
    for q in 0..4 {
        let (o, c, at) = rows[q];
        for k in common..o.len() {
            // SAFETY: the caller's.
            acc[q] = _mm256_add_pd(acc[q], unsafe { block_avx2(p, at, o[k], &c[k]) });
        }
        let mut v = [0.0; 4];
        // SAFETY: v holds 4 values.
        unsafe { _mm256_storeu_pd(v.as_mut_ptr(), acc[q]) };
        out[q] = [v[0], v[1], v[2]];
    }
    out
}

/// Rows `at..at + LANES`, all of the class (`offsets`, `stencil`), into `out` (interleaved).
///
/// # Safety
/// `at + o + l < xs[c].len()` for every offset o and lane l (the rows' own columns).
#[inline(always)]
unsafe fn group(
    offsets: &[i64],
    stencil: &[[Real; 9]],
    at: usize,
    out: &mut [Real],
    xs: [&[Real]; 3],
    s: Real,
) {
    let mut acc = [[0.0; LANES]; 3];
    for (&o, m) in offsets.iter().zip(stencil) {
        let b = (at as i64 + o) as usize;
        // SAFETY: the caller's.
        let (p0, p1, p2) = unsafe {
            (
                xs[0].get_unchecked(b..b + LANES),
                xs[1].get_unchecked(b..b + LANES),
                xs[2].get_unchecked(b..b + LANES),
            )
        };
        for l in 0..LANES {
            acc[0][l] += m[0] * p0[l] + m[1] * p1[l] + m[2] * p2[l];
            acc[1][l] += m[3] * p0[l] + m[4] * p1[l] + m[5] * p2[l];
            acc[2][l] += m[6] * p0[l] + m[7] * p1[l] + m[8] * p2[l];
        }
    }
    for l in 0..LANES {
        for i in 0..3 {
            out[3 * l + i] = acc[i][l] * s;
        }
    }
}
