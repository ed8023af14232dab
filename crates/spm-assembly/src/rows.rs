//! Row-parallel construction: every operator is assembled row by row, one writer per row,
//! so `Par::Rayon` equals `Par::Seq` bit for bit.

use rayon::prelude::*;
use spm_core::{BlockCsr, Mat3, Par, ScalarCsr};

/// Assembles a block matrix row by row: `row(a)` returns the strictly increasing
/// `(column, block)` list of row `a`.
pub(crate) fn block_rows<F>(n: usize, ncols: usize, par: Par, row: F) -> BlockCsr
where
    F: Fn(usize) -> Vec<(u32, Mat3)> + Sync + Send,
{
    BlockCsr::from_row_fn(n, ncols, par, row)
}

/// The scalar counterpart of [`block_rows`].
pub(crate) fn scalar_rows<F>(n: usize, ncols: usize, par: Par, row: F) -> ScalarCsr
where
    F: Fn(usize) -> Vec<(u32, f64)> + Sync + Send,
{
    ScalarCsr::from_row_fn(n, ncols, par, row)
}

/// Maps `f` over `0..n`, serially or with rayon, preserving order.
pub(crate) fn map_rows<T: Send, F: Fn(usize) -> T + Sync + Send>(
    n: usize,
    par: Par,
    f: F,
) -> Vec<T> {
    match par {
        Par::Seq => (0..n).map(f).collect(),
        Par::Rayon => (0..n).into_par_iter().map(f).collect(),
    }
}
