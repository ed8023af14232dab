//! Matrix Market coordinate files (`scipy.io.mmread` reads them).
//!
//! Written here rather than by `sprs::io::write_matrix_market`: the files carry the spm
//! version and the scene in comment lines (the provenance of every exported operator), and
//! the triplets stream from the operator without a copy into a `TriMat`.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Writes `(row, col, value)` triplets (0-based) as a Matrix Market coordinate real general
/// file (1-based). Values are printed in Rust's shortest round-trip form, so reading them
/// back gives the same f64 bits.
pub fn write_matrix_market(
    path: &Path,
    nrows: usize,
    ncols: usize,
    nnz: usize,
    comment: &str,
    triplets: impl Iterator<Item = (usize, usize, f64)>,
) -> io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    writeln!(w, "%%MatrixMarket matrix coordinate real general")?;
    for line in comment.lines() {
        writeln!(w, "% {line}")?;
    }
    writeln!(w, "{nrows} {ncols} {nnz}")?;
    let mut count = 0;
    for (r, c, v) in triplets {
        writeln!(w, "{} {} {:e}", r + 1, c + 1, v)?;
        count += 1;
    }
    debug_assert_eq!(count, nnz);
    w.flush()
}
