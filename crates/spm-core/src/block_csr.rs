use crate::kernels::{product_rows, BlockSink, BlockValue, RowBlocks};
use crate::{Mat3, Par, Real};
use serde::{Deserialize, Serialize};

/// A sparse matrix of 3×3 blocks in compressed-row form: the canonical operator type of spm.
///
/// Block `(a, b)` holds the 3×3 coefficients coupling the three unknowns of particle `a`
/// (rows `3a..3a+3`) to those of particle `b` (columns `3b..3b+3`), stored row-major
/// (`block[3 i + k]` is entry `(3a + i, 3b + k)`). Column indices within a block row are
/// strictly increasing.
///
/// The invariants (monotone `row_ptr`, sorted in-range columns, matching lengths) are checked
/// by [`BlockCsr::try_from_parts`], which deserialisation goes through as well, so a corrupt
/// file can never produce an out-of-bounds access.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BlockCsrParts", into = "BlockCsrParts")]
pub struct BlockCsr {
    nrows: usize,
    ncols: usize,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    blocks: Vec<[Real; 9]>,
}

/// The raw arrays of a [`BlockCsr`], as stored on disk.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BlockCsrParts {
    pub nrows: usize,
    pub ncols: usize,
    #[serde(with = "crate::blob::usizes")]
    pub row_ptr: Vec<usize>,
    #[serde(with = "crate::blob::u32s")]
    pub cols: Vec<u32>,
    #[serde(with = "crate::blob::f64x9s")]
    pub blocks: Vec<[Real; 9]>,
}

/// Arrays that do not form a valid [`BlockCsr`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BlockCsrError {
    #[error("row_ptr has length {len}, expected nrows + 1 = {expected}")]
    RowPtrLength { len: usize, expected: usize },
    #[error("row_ptr must start at 0, end at nnz = {nnz} and never decrease (row {row})")]
    RowPtr { row: usize, nnz: usize },
    #[error("{cols} column indices but {blocks} blocks")]
    Lengths { cols: usize, blocks: usize },
    #[error(
        "block row {row}: column {col} out of range (ncols = {ncols}) or not strictly increasing"
    )]
    Column { row: usize, col: u32, ncols: usize },
    #[error("dimension {dim} does not fit the u32 column indices")]
    TooLarge { dim: usize },
}

/// Checks a compressed-row pattern: `row_ptr` of length `nrows + 1`, from 0 to `cols.len()`,
/// never decreasing; columns in range and strictly increasing within each row.
pub(crate) fn validate_pattern(
    nrows: usize,
    ncols: usize,
    row_ptr: &[usize],
    cols: &[u32],
) -> Result<(), BlockCsrError> {
    if ncols > u32::MAX as usize {
        return Err(BlockCsrError::TooLarge { dim: ncols });
    }
    // (nrows comes from a file too: usize::MAX + 1 must not wrap to 0 and accept an empty
    // row_ptr, which a fuzzed store entry did.)
    if nrows.checked_add(1) != Some(row_ptr.len()) {
        return Err(BlockCsrError::RowPtrLength {
            len: row_ptr.len(),
            expected: nrows.saturating_add(1),
        });
    }
    let nnz = cols.len();
    if row_ptr[0] != 0 || row_ptr[nrows] != nnz {
        return Err(BlockCsrError::RowPtr { row: 0, nnz });
    }
    for row in 0..nrows {
        let (s, e) = (row_ptr[row], row_ptr[row + 1]);
        if e < s || e > nnz {
            return Err(BlockCsrError::RowPtr { row, nnz });
        }
        let mut prev: Option<u32> = None;
        for &c in &cols[s..e] {
            if c as usize >= ncols || prev.is_some_and(|p| p >= c) {
                return Err(BlockCsrError::Column { row, col: c, ncols });
            }
            prev = Some(c);
        }
    }
    Ok(())
}

impl TryFrom<BlockCsrParts> for BlockCsr {
    type Error = BlockCsrError;
    fn try_from(p: BlockCsrParts) -> Result<Self, Self::Error> {
        BlockCsr::try_from_parts(p.nrows, p.ncols, p.row_ptr, p.cols, p.blocks)
    }
}

impl From<BlockCsr> for BlockCsrParts {
    fn from(m: BlockCsr) -> Self {
        BlockCsrParts {
            nrows: m.nrows,
            ncols: m.ncols,
            row_ptr: m.row_ptr,
            cols: m.cols,
            blocks: m.blocks,
        }
    }
}

impl BlockCsr {
    /// The n × n matrix without blocks.
    pub fn empty(n: usize) -> Self {
        Self {
            nrows: n,
            ncols: n,
            row_ptr: vec![0; n + 1],
            cols: Vec::new(),
            blocks: Vec::new(),
        }
    }

    /// Validates and wraps raw arrays (see the type's invariants).
    pub fn try_from_parts(
        nrows: usize,
        ncols: usize,
        row_ptr: Vec<usize>,
        cols: Vec<u32>,
        blocks: Vec<[Real; 9]>,
    ) -> Result<Self, BlockCsrError> {
        if cols.len() != blocks.len() {
            return Err(BlockCsrError::Lengths {
                cols: cols.len(),
                blocks: blocks.len(),
            });
        }
        validate_pattern(nrows, ncols, &row_ptr, &cols)?;
        Ok(Self {
            nrows,
            ncols,
            row_ptr,
            cols,
            blocks,
        })
    }

    /// Builds a matrix from per-row lists of `(column, block)` with strictly increasing
    /// columns, as produced by row-by-row assembly.
    ///
    /// # Panics
    /// If a row's columns are not strictly increasing or out of range (a caller bug).
    pub fn from_rows(ncols: usize, rows: Vec<Vec<(u32, Mat3)>>) -> Self {
        let nrows = rows.len();
        let nnz: usize = rows.iter().map(Vec::len).sum();
        let mut row_ptr = Vec::with_capacity(nrows + 1);
        let mut cols = Vec::with_capacity(nnz);
        let mut blocks = Vec::with_capacity(nnz);
        row_ptr.push(0);
        for row in rows {
            for (c, m) in row {
                cols.push(c);
                blocks.push(to_row_major(&m));
            }
            row_ptr.push(cols.len());
        }
        Self::try_from_parts(nrows, ncols, row_ptr, cols, blocks)
            .expect("assembled rows must form a valid BlockCsr")
    }

    /// Number of block rows (particles of the rows).
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Number of block columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Number of stored 3×3 blocks.
    pub fn nnz_blocks(&self) -> usize {
        self.cols.len()
    }
    /// Number of stored scalar entries (9 per block).
    pub fn nnz(&self) -> usize {
        9 * self.cols.len()
    }
    /// Bytes held by the arrays (values, column indices, row pointers).
    pub fn bytes(&self) -> usize {
        self.blocks.len() * std::mem::size_of::<[Real; 9]>()
            + self.cols.len() * std::mem::size_of::<u32>()
            + self.row_ptr.len() * std::mem::size_of::<usize>()
    }
    /// Row pointers (`nrows + 1`).
    pub fn row_ptr(&self) -> &[usize] {
        &self.row_ptr
    }
    /// Block column indices.
    pub fn cols(&self) -> &[u32] {
        &self.cols
    }
    /// Blocks, row-major each.
    pub fn blocks(&self) -> &[[Real; 9]] {
        &self.blocks
    }

    /// The blocks of row `a` as `(column, block)` pairs.
    pub fn row(&self, a: usize) -> impl Iterator<Item = (usize, Mat3)> + '_ {
        let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
        self.cols[s..e]
            .iter()
            .zip(&self.blocks[s..e])
            .map(|(&c, b)| (c as usize, from_row_major(b)))
    }

    /// Block `(a, b)`, or `None` when it is not stored.
    pub fn block(&self, a: usize, b: usize) -> Option<Mat3> {
        let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
        let cols = &self.cols[s..e];
        cols.binary_search(&(b as u32))
            .ok()
            .map(|k| from_row_major(&self.blocks[s + k]))
    }

    /// `y = A x` for interleaved 3-vectors (`x.len() == 3 ncols`, `y.len() == 3 nrows`).
    ///
    /// Each row is summed over its blocks in storage order by one writer, so the result is
    /// bit-identical for [`Par::Seq`] and [`Par::Rayon`] at any thread count.
    pub fn mul_vec(&self, x: &[Real], y: &mut [Real], par: Par) {
        self.mul_multi(x, y, 1, par);
    }

    /// `Y = A X` for `k` vectors at once, stored dof-major: entry `(3c + j, case)` of X at
    /// `x[(3c + j) k + case]`, so each block is read once for all k. Every case is summed
    /// exactly as [`BlockCsr::mul_vec`] sums it (same order, same operations), so case `q` of
    /// the result equals `mul_vec` of case `q` bit for bit.
    pub fn mul_multi(&self, x: &[Real], y: &mut [Real], k: usize, par: Par) {
        self.mul_multi_scaled(x, y, k, 1.0, par);
    }

    /// `Y = s · A X`: [`BlockCsr::mul_multi`] with each row sum multiplied by `s` as it is
    /// stored (the result equals `mul_multi` followed by `y *= s` bit for bit, in one pass).
    pub fn mul_multi_scaled(&self, x: &[Real], y: &mut [Real], k: usize, s: Real, par: Par) {
        product(
            "BlockCsr",
            (self.nrows, self.ncols),
            (&self.row_ptr, &self.cols, &self.blocks),
            (x, y),
            (k, s),
            par,
        );
    }

    /// Scalar `(row, col, value)` entries in row-major order (block by block).
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, Real)> + '_ {
        (0..self.nrows).flat_map(move |a| {
            (0..3).flat_map(move |i| {
                let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
                (s..e).flat_map(move |p| {
                    let b = self.cols[p] as usize;
                    (0..3).map(move |k| (3 * a + i, 3 * b + k, self.blocks[p][3 * i + k]))
                })
            })
        })
    }

    /// The same matrix as a scalar `sprs` CSR matrix (3·nrows × 3·ncols, stored zeros kept).
    pub fn to_sprs(&self) -> sprs::CsMat<Real> {
        let n = 3 * self.nrows;
        let mut indptr = Vec::with_capacity(n + 1);
        let mut indices = Vec::with_capacity(self.nnz());
        let mut data = Vec::with_capacity(self.nnz());
        indptr.push(0);
        for (r, c, v) in self.triplets() {
            while indptr.len() <= r {
                indptr.push(indices.len());
            }
            indices.push(c);
            data.push(v);
        }
        while indptr.len() <= n {
            indptr.push(indices.len());
        }
        sprs::CsMat::new((n, 3 * self.ncols), indptr, indices, data)
    }

    /// The same matrix as a `faer` compressed-column matrix.
    pub fn to_faer(&self) -> faer::sparse::SparseColMat<usize, Real> {
        let triplets: Vec<_> = self
            .triplets()
            .map(|(r, c, v)| faer::sparse::Triplet::new(r, c, v))
            .collect();
        faer::sparse::SparseColMat::try_new_from_triplets(3 * self.nrows, 3 * self.ncols, &triplets)
            .expect("BlockCsr entries are unique and in range")
    }

    /// Dense copy, for tests and small spectra.
    pub fn to_dense(&self) -> Vec<Vec<Real>> {
        let mut d = vec![vec![0.0; 3 * self.ncols]; 3 * self.nrows];
        for (r, c, v) in self.triplets() {
            d[r][c] = v;
        }
        d
    }
}

#[inline]
fn to_row_major(m: &Mat3) -> [Real; 9] {
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
    ]
}

#[inline]
fn from_row_major(b: &[Real; 9]) -> Mat3 {
    Mat3::new(b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> BlockCsr {
        let m = |s: f64| Mat3::from_fn(|i, k| s + (3 * i + k) as f64);
        BlockCsr::from_rows(
            3,
            vec![vec![(0, m(1.0)), (2, m(10.0))], vec![], vec![(1, m(-5.0))]],
        )
    }

    #[test]
    fn matvec_matches_dense_and_sprs() {
        let a = sample();
        let x: Vec<f64> = (0..9).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut y = vec![0.0; 9];
        a.mul_vec(&x, &mut y, Par::Seq);
        let d = a.to_dense();
        for r in 0..9 {
            let e: f64 = (0..9).map(|c| d[r][c] * x[c]).sum();
            assert!((e - y[r]).abs() <= 4.0 * f64::EPSILON * e.abs().max(1.0));
        }
        let mut z = [0.0; 9];
        sprs::prod::mul_acc_mat_vec_csr(a.to_sprs().view(), &x[..], &mut z[..]);
        assert_eq!(a.to_faer().compute_nnz(), a.nnz());
        for r in 0..9 {
            assert!((z[r] - y[r]).abs() <= 4.0 * f64::EPSILON * z[r].abs().max(1.0));
        }
    }

    #[test]
    fn rejects_corrupt_parts() {
        let p: BlockCsrParts = sample().into();
        let mut bad = p.clone();
        bad.cols[0] = 7;
        assert!(BlockCsr::try_from(bad).is_err());
        let mut bad = p.clone();
        bad.row_ptr[1] = 9;
        assert!(BlockCsr::try_from(bad).is_err());
        let mut bad = p;
        bad.blocks.pop();
        assert!(BlockCsr::try_from(bad).is_err());
        // Found by the `store` fuzz target: nrows = usize::MAX with an empty row_ptr (nrows +
        // 1 wrapped to 0 and row_ptr[0] panicked).
        let huge = BlockCsrParts {
            nrows: usize::MAX,
            ncols: 3,
            row_ptr: vec![],
            cols: vec![],
            blocks: vec![],
        };
        assert!(matches!(
            BlockCsr::try_from(huge),
            Err(BlockCsrError::RowPtrLength { len: 0, .. })
        ));
    }
}

/// A [`BlockCsr`] whose block values are stored in `f32` and multiplied in `f64`: fewer
/// bytes per mat-vec (40 instead of 76 per block with its column index, 47 % fewer), at a relative
/// rounding of the coefficients of 2⁻²⁴ ≈ 6e-8. The structure (row pointers, columns) is the
/// source's; products accumulate in `f64` in the source's order, so the result is
/// deterministic and, for coefficients exact in `f32`, equal to the source's bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockCsrF32 {
    nrows: usize,
    ncols: usize,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    blocks: Vec<[f32; 9]>,
}

impl BlockCsrF32 {
    /// The matrix `a` with its values rounded to the nearest `f32`.
    pub fn from_f64(a: &BlockCsr) -> Self {
        Self {
            nrows: a.nrows,
            ncols: a.ncols,
            row_ptr: a.row_ptr.clone(),
            cols: a.cols.clone(),
            blocks: a.blocks.iter().map(|b| b.map(|v| v as f32)).collect(),
        }
    }
    /// Number of block rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Number of stored 3×3 blocks.
    pub fn nnz_blocks(&self) -> usize {
        self.cols.len()
    }
    /// Bytes held by the arrays (values, column indices, row pointers).
    pub fn bytes(&self) -> usize {
        self.blocks.len() * std::mem::size_of::<[f32; 9]>()
            + self.cols.len() * std::mem::size_of::<u32>()
            + self.row_ptr.len() * std::mem::size_of::<usize>()
    }

    /// `Y = A X` for `k` vectors stored dof-major, as [`BlockCsr::mul_multi`] (k = 1: as
    /// [`BlockCsr::mul_vec`]).
    pub fn mul_multi(&self, x: &[Real], y: &mut [Real], k: usize, par: Par) {
        self.mul_multi_scaled(x, y, k, 1.0, par);
    }

    /// `Y = s · A X`, as [`BlockCsr::mul_multi_scaled`].
    pub fn mul_multi_scaled(&self, x: &[Real], y: &mut [Real], k: usize, s: Real, par: Par) {
        product(
            "BlockCsrF32",
            (self.nrows, self.ncols),
            (&self.row_ptr, &self.cols, &self.blocks),
            (x, y),
            (k, s),
            par,
        );
    }
}

/// The arrays of a block matrix of `T` values, as the generic kernels read them.
struct Plain<'a, T> {
    row_ptr: &'a [usize],
    cols: &'a [u32],
    blocks: &'a [[T; 9]],
}

// SAFETY: the columns are validated (< ncols) when the storage is built.
unsafe impl<T: BlockValue> RowBlocks for Plain<'_, T> {
    #[inline(always)]
    fn for_each_block(&self, a: usize, f: &mut impl BlockSink) {
        let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
        for (j, (&c, b)) in self.cols[s..e].iter().zip(&self.blocks[s..e]).enumerate() {
            crate::kernels::prefetch(self.blocks, s + j + crate::kernels::PREFETCH_AHEAD);
            f.block(c as usize, b.map(Into::into));
        }
    }
}

/// `Y = A X` for `k` cases stored dof-major with the arrays of a block matrix of `T` values.
fn product<T: BlockValue>(
    what: &str,
    dims: (usize, usize),
    (row_ptr, cols, blocks): (&[usize], &[u32], &[[T; 9]]),
    (x, y): (&[Real], &mut [Real]),
    (k, s): (usize, Real),
    par: Par,
) {
    let a = Plain {
        row_ptr,
        cols,
        blocks,
    };
    product_rows(what, dims, &a, x, y, k, s, par);
}
