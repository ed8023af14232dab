use crate::{Par, Real};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

const ROWS_PER_TASK: usize = 512;

/// A sparse matrix of diagonal 3×3 blocks in compressed-row form: three values per particle
/// pair, one per displacement component. The scalar operators take this form once mirror
/// particles are folded in (a mirrored column flips the sign of some components).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DiagCsrParts", into = "DiagCsrParts")]
pub struct DiagCsr {
    nrows: usize,
    ncols: usize,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    values: Vec<[Real; 3]>,
}

/// The raw arrays of a [`DiagCsr`], as stored on disk.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DiagCsrParts {
    pub nrows: usize,
    pub ncols: usize,
    #[serde(with = "crate::blob::usizes")]
    pub row_ptr: Vec<usize>,
    #[serde(with = "crate::blob::u32s")]
    pub cols: Vec<u32>,
    #[serde(with = "crate::blob::f64x3s")]
    pub values: Vec<[Real; 3]>,
}

impl TryFrom<DiagCsrParts> for DiagCsr {
    type Error = crate::BlockCsrError;
    fn try_from(p: DiagCsrParts) -> Result<Self, Self::Error> {
        if p.cols.len() != p.values.len() {
            return Err(crate::BlockCsrError::Lengths {
                cols: p.cols.len(),
                blocks: p.values.len(),
            });
        }
        crate::block_csr::validate_pattern(p.nrows, p.ncols, &p.row_ptr, &p.cols)?;
        Ok(Self {
            nrows: p.nrows,
            ncols: p.ncols,
            row_ptr: p.row_ptr,
            cols: p.cols,
            values: p.values,
        })
    }
}

impl From<DiagCsr> for DiagCsrParts {
    fn from(m: DiagCsr) -> Self {
        DiagCsrParts {
            nrows: m.nrows,
            ncols: m.ncols,
            row_ptr: m.row_ptr,
            cols: m.cols,
            values: m.values,
        }
    }
}

impl DiagCsr {
    /// Multi-vector [`DiagCsr::mul_vec3`] (layout of [`crate::ScalarCsr::mul_vec3_multi`]);
    /// case q equals `mul_vec3` of case q bit for bit.
    pub fn mul_vec3_multi(&self, x: &[Real], y: &mut [Real], k: usize, par: Par) {
        if k == 1 {
            return self.mul_vec3(x, y, par);
        }
        assert_eq!(
            x.len(),
            3 * k * self.ncols,
            "DiagCsr: x has the wrong length"
        );
        assert_eq!(
            y.len(),
            3 * k * self.nrows,
            "DiagCsr: y has the wrong length"
        );
        let w = 3 * k;
        let rows = |first: usize, y: &mut [Real]| {
            for (r, out) in y.chunks_exact_mut(w).enumerate() {
                let a = first + r;
                out.iter_mut().for_each(|v| *v = 0.0);
                for p in self.row_ptr[a]..self.row_ptr[a + 1] {
                    let (c, v) = (self.cols[p] as usize, &self.values[p]);
                    for i in 0..3 {
                        for q in 0..k {
                            out[i * k + q] += v[i] * x[w * c + i * k + q];
                        }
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

    /// Builds a matrix from per-row `(column, diagonal)` lists with strictly increasing
    /// columns.
    ///
    /// # Panics
    /// If a row is not strictly increasing or has a column out of range (a caller bug).
    pub fn from_rows(ncols: usize, rows: Vec<Vec<(u32, [Real; 3])>>) -> Self {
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
                    "DiagCsr::from_rows: bad column {c}"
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

    /// Block rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Block columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Stored blocks (particle pairs).
    pub fn nnz_blocks(&self) -> usize {
        self.cols.len()
    }
    /// Bytes of the stored arrays.
    pub fn bytes(&self) -> usize {
        self.row_ptr.len() * std::mem::size_of::<usize>()
            + self.cols.len() * 4
            + self.values.len() * 3 * std::mem::size_of::<Real>()
    }
    /// Row `a` as `(column, diagonal)`.
    pub fn row(&self, a: usize) -> impl Iterator<Item = (usize, [Real; 3])> + '_ {
        (self.row_ptr[a]..self.row_ptr[a + 1]).map(|p| (self.cols[p] as usize, self.values[p]))
    }
    /// The non-zero entries `(row, column, value)` of the 3N × 3M matrix.
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, Real)> + '_ {
        (0..self.nrows).flat_map(move |a| {
            self.row(a).flat_map(move |(c, v)| {
                (0..3)
                    .filter(move |&i| v[i] != 0.0)
                    .map(move |i| (3 * a + i, 3 * c + i, v[i]))
            })
        })
    }
    /// `y = M x` for interleaved 3-vectors (`x.len() == 3 ncols`).
    pub fn mul_vec3(&self, x: &[Real], y: &mut [Real], par: Par) {
        assert_eq!(x.len(), 3 * self.ncols, "DiagCsr: x has the wrong length");
        assert_eq!(y.len(), 3 * self.nrows, "DiagCsr: y has the wrong length");
        let rows = |first: usize, y: &mut [Real]| {
            for (r, out) in y.chunks_exact_mut(3).enumerate() {
                let a = first + r;
                let mut acc = [0.0; 3];
                for p in self.row_ptr[a]..self.row_ptr[a + 1] {
                    let (c, v) = (self.cols[p] as usize, &self.values[p]);
                    for i in 0..3 {
                        acc[i] += v[i] * x[3 * c + i];
                    }
                }
                out.copy_from_slice(&acc);
            }
        };
        match par {
            Par::Seq => rows(0, y),
            Par::Rayon => y
                .par_chunks_mut(3 * ROWS_PER_TASK)
                .enumerate()
                .for_each(|(t, ch)| rows(t * ROWS_PER_TASK, ch)),
        }
    }
}
