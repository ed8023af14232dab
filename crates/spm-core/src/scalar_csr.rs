use crate::{Par, Real};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

const ROWS_PER_TASK: usize = 512;

/// A scalar sparse matrix in compressed-row form, for the operators that act on each
/// displacement component alike: traction trace B (N × N_boundary), filter Φ and
/// de-convolution D (N × N).
///
/// Deserialisation goes through [`ScalarCsr::try_from_parts`], like [`crate::BlockCsr`]'s, so
/// a corrupt file cannot produce an out-of-bounds access.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ScalarCsrParts", into = "ScalarCsrParts")]
pub struct ScalarCsr {
    nrows: usize,
    ncols: usize,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    values: Vec<Real>,
}

/// The raw arrays of a [`ScalarCsr`], as stored on disk.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ScalarCsrParts {
    pub nrows: usize,
    pub ncols: usize,
    #[serde(with = "crate::blob::usizes")]
    pub row_ptr: Vec<usize>,
    #[serde(with = "crate::blob::u32s")]
    pub cols: Vec<u32>,
    #[serde(with = "crate::blob::f64s")]
    pub values: Vec<Real>,
}

impl TryFrom<ScalarCsrParts> for ScalarCsr {
    type Error = crate::BlockCsrError;
    fn try_from(p: ScalarCsrParts) -> Result<Self, Self::Error> {
        ScalarCsr::try_from_parts(p.nrows, p.ncols, p.row_ptr, p.cols, p.values)
    }
}

impl From<ScalarCsr> for ScalarCsrParts {
    fn from(m: ScalarCsr) -> Self {
        ScalarCsrParts {
            nrows: m.nrows,
            ncols: m.ncols,
            row_ptr: m.row_ptr,
            cols: m.cols,
            values: m.values,
        }
    }
}

impl ScalarCsr {
    /// Validates and wraps raw arrays (the pattern rules of [`crate::BlockCsr`]).
    pub fn try_from_parts(
        nrows: usize,
        ncols: usize,
        row_ptr: Vec<usize>,
        cols: Vec<u32>,
        values: Vec<Real>,
    ) -> Result<Self, crate::BlockCsrError> {
        if cols.len() != values.len() {
            return Err(crate::BlockCsrError::Lengths {
                cols: cols.len(),
                blocks: values.len(),
            });
        }
        crate::block_csr::validate_pattern(nrows, ncols, &row_ptr, &cols)?;
        Ok(Self {
            nrows,
            ncols,
            row_ptr,
            cols,
            values,
        })
    }

    /// `Y = (M ⊗ I₃) X` for `k` interleaved 3-vectors stored dof-major (entry `(3c + i, q)`
    /// at `x[(3c + i) k + q]`); case q equals [`ScalarCsr::mul_vec3`] of case q bit for bit.
    pub fn mul_vec3_multi(&self, x: &[Real], y: &mut [Real], k: usize, par: Par) {
        if k == 1 {
            return self.mul_vec3(x, y, par);
        }
        assert_eq!(
            x.len(),
            3 * k * self.ncols,
            "ScalarCsr: x has the wrong length"
        );
        assert_eq!(
            y.len(),
            3 * k * self.nrows,
            "ScalarCsr: y has the wrong length"
        );
        let w = 3 * k;
        let rows = |first: usize, y: &mut [Real]| {
            for (r, out) in y.chunks_exact_mut(w).enumerate() {
                let a = first + r;
                out.iter_mut().for_each(|v| *v = 0.0);
                for p in self.row_ptr[a]..self.row_ptr[a + 1] {
                    let (c, v) = (self.cols[p] as usize, self.values[p]);
                    for (s, xv) in out.iter_mut().zip(&x[w * c..w * c + w]) {
                        *s += v * xv;
                    }
                }
            }
        };
        match par {
            Par::Seq => rows(0, y),
            Par::Rayon => y
                .par_chunks_mut(w * ROWS_PER_TASK)
                .enumerate()
                .for_each(|(t, ch)| rows(t * ROWS_PER_TASK, ch)),
        }
    }

    /// Builds a matrix from per-row `(column, value)` lists with strictly increasing columns.
    ///
    /// # Panics
    /// If a row is not strictly increasing or has a column out of range (a caller bug).
    pub fn from_rows(ncols: usize, rows: Vec<Vec<(u32, Real)>>) -> Self {
        let nrows = rows.len();
        let mut row_ptr = Vec::with_capacity(nrows + 1);
        let mut cols = Vec::new();
        let mut values = Vec::new();
        row_ptr.push(0);
        for row in rows {
            let mut prev: Option<u32> = None;
            for (c, v) in row {
                assert!(
                    (c as usize) < ncols && prev.is_none_or(|p| p < c),
                    "ScalarCsr::from_rows: bad column {c}"
                );
                prev = Some(c);
                cols.push(c);
                values.push(v);
            }
            row_ptr.push(cols.len());
        }
        Self {
            nrows,
            ncols,
            row_ptr,
            cols,
            values,
        }
    }

    pub fn nrows(&self) -> usize {
        self.nrows
    }
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    pub fn nnz(&self) -> usize {
        self.cols.len()
    }
    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.values.len() * 8 + self.cols.len() * 4 + self.row_ptr.len() * 8
    }

    /// The entries of row `a` as `(column, value)`.
    pub fn row(&self, a: usize) -> impl Iterator<Item = (usize, Real)> + '_ {
        let (s, e) = (self.row_ptr[a], self.row_ptr[a + 1]);
        self.cols[s..e]
            .iter()
            .zip(&self.values[s..e])
            .map(|(&c, &v)| (c as usize, v))
    }

    /// `(row, col, value)` in row-major order.
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, Real)> + '_ {
        (0..self.nrows).flat_map(move |a| self.row(a).map(move |(c, v)| (a, c, v)))
    }

    /// `y = M x` for one value per column (`x.len() == ncols`).
    pub fn mul_vec(&self, x: &[Real], y: &mut [Real], par: Par) {
        self.mul_interleaved::<1>(x, y, par)
    }

    /// `y = (M ⊗ I₃) x` for interleaved 3-vectors: each component is mapped by `M`.
    pub fn mul_vec3(&self, x: &[Real], y: &mut [Real], par: Par) {
        self.mul_interleaved::<3>(x, y, par)
    }

    fn mul_interleaved<const C: usize>(&self, x: &[Real], y: &mut [Real], par: Par) {
        assert_eq!(x.len(), C * self.ncols, "ScalarCsr: x has the wrong length");
        assert_eq!(y.len(), C * self.nrows, "ScalarCsr: y has the wrong length");
        let rows = |first: usize, y: &mut [Real]| {
            for (r, out) in y.chunks_exact_mut(C).enumerate() {
                let a = first + r;
                let mut acc = [0.0; C];
                for p in self.row_ptr[a]..self.row_ptr[a + 1] {
                    let (c, v) = (self.cols[p] as usize, self.values[p]);
                    for (i, s) in acc.iter_mut().enumerate() {
                        *s += v * x[C * c + i];
                    }
                }
                out.copy_from_slice(&acc);
            }
        };
        match par {
            Par::Seq => rows(0, y),
            Par::Rayon => y
                .par_chunks_mut(C * ROWS_PER_TASK)
                .enumerate()
                .for_each(|(t, ch)| rows(t * ROWS_PER_TASK, ch)),
        }
    }

    /// The same matrix as an `sprs` CSR matrix.
    pub fn to_sprs(&self) -> sprs::CsMat<Real> {
        let indices = self.cols.iter().map(|&c| c as usize).collect();
        sprs::CsMat::new(
            (self.nrows, self.ncols),
            self.row_ptr.clone(),
            indices,
            self.values.clone(),
        )
    }
}
