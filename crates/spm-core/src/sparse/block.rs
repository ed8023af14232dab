//! The 3×3-block matrices: [`BlockCsr`], the canonical operator type of spm, and
//! [`BlockCsrF32`], the same with `f32` values; their products go through the one block
//! kernel (`sparse::kernels`).

use super::csr::{Csr, CsrValue};
use super::kernels::{prefetch, product_rows, BlockSink, BlockValue, RowBlocks, PREFETCH_AHEAD};
use crate::{Mat3, Par, Real};

/// A sparse matrix of 3×3 blocks in compressed-row form: the canonical operator type of spm.
///
/// Block `(a, b)` holds the 3×3 coefficients coupling the three unknowns of particle `a`
/// (rows `3a..3a+3`) to those of particle `b` (columns `3b..3b+3`), stored row-major
/// (`block[3 i + k]` is entry `(3a + i, 3b + k)`). Column indices within a block row are
/// strictly increasing. Row access ([`Csr::row`], [`Csr::from_rows`]) carries blocks as
/// [`Mat3`].
///
/// The invariants (monotone `row_ptr`, sorted in-range columns, matching lengths) are checked
/// by [`Csr::try_from_parts`], which deserialisation goes through as well, so a corrupt
/// file can never produce an out-of-bounds access.
pub type BlockCsr = Csr<[Real; 9]>;

/// A [`BlockCsr`] whose block values are stored in `f32` and multiplied in `f64`: fewer
/// bytes per mat-vec (40 instead of 76 per block with its column index, 47 % fewer), at a
/// relative rounding of the coefficients of 2⁻²⁴ ≈ 6e-8. The structure (row pointers,
/// columns) is the source's; products accumulate in `f64` in the source's order, so the
/// result is deterministic and, for coefficients exact in `f32`, equal to the source's bit
/// for bit.
pub type BlockCsrF32 = Csr<[f32; 9]>;

impl<T: BlockValue> Csr<[T; 9]>
where
    [T; 9]: CsrValue,
{
    /// Number of stored scalar entries (9 per block).
    pub fn nnz(&self) -> usize {
        9 * self.cols.len()
    }
    /// Blocks, row-major each.
    pub fn blocks(&self) -> &[[T; 9]] {
        &self.values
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
    /// exactly as [`Csr::mul_vec`] sums it (same order, same operations), so case `q` of
    /// the result equals `mul_vec` of case `q` bit for bit.
    pub fn mul_multi(&self, x: &[Real], y: &mut [Real], k: usize, par: Par) {
        self.mul_multi_scaled(x, y, k, 1.0, par);
    }

    /// `Y = s · A X`: [`Csr::mul_multi`] with each row sum multiplied by `s` as it is
    /// stored (the result equals `mul_multi` followed by `y *= s` bit for bit, in one pass).
    pub fn mul_multi_scaled(&self, x: &[Real], y: &mut [Real], k: usize, s: Real, par: Par) {
        let what = <[T; 9] as CsrValue>::NAME;
        product_rows(what, (self.nrows, self.ncols), self, x, y, k, s, par);
    }
}

// SAFETY: the columns are validated (< ncols) when the matrix is built (every constructor of
// `Csr` checks the pattern).
unsafe impl<T: BlockValue> RowBlocks for Csr<[T; 9]> {
    #[inline(always)]
    fn for_each_block(&self, a: usize, f: &mut impl BlockSink) {
        let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
        for (j, (&c, b)) in self.cols[s..e].iter().zip(&self.values[s..e]).enumerate() {
            prefetch(&self.values, s + j + PREFETCH_AHEAD);
            f.block(c as usize, b.map(Into::into));
        }
    }
}

impl BlockCsrF32 {
    /// The matrix `a` with its values rounded to the nearest `f32`.
    pub fn from_f64(a: &BlockCsr) -> Self {
        a.map(|b| b.map(|v| v as f32))
    }
}

impl BlockCsr {
    /// Block `(a, b)`, or `None` when it is not stored.
    pub fn block(&self, a: usize, b: usize) -> Option<Mat3> {
        self.get(a, b)
    }

    /// Scalar `(row, col, value)` entries in row-major order (block by block).
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, Real)> + '_ {
        (0..self.nrows).flat_map(move |a| {
            (0..3).flat_map(move |i| {
                let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
                (s..e).flat_map(move |p| {
                    let b = self.cols[p] as usize;
                    (0..3).map(move |k| (3 * a + i, 3 * b + k, self.values[p][3 * i + k]))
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

#[cfg(test)]
mod tests {
    use super::super::csr::{BlockCsrParts, CsrError as BlockCsrError};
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

    /// The stored bytes are those of the parts struct (what the store wrote before the
    /// matrices shared one generic type), and read back to the same matrix.
    #[test]
    fn serialises_as_its_parts() {
        let cfg = bincode::config::standard();
        let a = sample();
        let bytes = bincode::serde::encode_to_vec(&a, cfg).unwrap();
        let parts = bincode::serde::encode_to_vec(BlockCsrParts::from(a.clone()), cfg).unwrap();
        assert_eq!(bytes, parts);
        let (back, _): (BlockCsr, usize) = bincode::serde::decode_from_slice(&bytes, cfg).unwrap();
        assert_eq!(back, a);
        let s = super::super::component::ScalarCsr::from_rows(
            2,
            vec![vec![(0, 1.5)], vec![(0, 2.0), (1, -1.0)]],
        );
        let bytes = bincode::serde::encode_to_vec(&s, cfg).unwrap();
        let parts =
            bincode::serde::encode_to_vec(super::super::csr::ScalarCsrParts::from(s.clone()), cfg);
        assert_eq!(bytes, parts.unwrap());
        let d = super::super::component::DiagCsr::from_rows(
            2,
            vec![vec![(1, [1.0, -1.0, 2.0])], vec![]],
        );
        let bytes = bincode::serde::encode_to_vec(&d, cfg).unwrap();
        let parts =
            bincode::serde::encode_to_vec(super::super::csr::DiagCsrParts::from(d.clone()), cfg);
        assert_eq!(bytes, parts.unwrap());
        let json = serde_json::to_string(&a).unwrap();
        assert_eq!(
            json,
            serde_json::to_string(&BlockCsrParts::from(a)).unwrap()
        );
    }
}
