use crate::{Par, Real};
use rayon::prelude::*;
use serde::Serialize;

const ROWS_PER_TASK: usize = 512;

/// A sparse matrix of diagonal 3×3 blocks in compressed-row form: three values per particle
/// pair, one per displacement component. The scalar operators take this form once mirror
/// particles are folded in (a mirrored column flips the sign of some components).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DiagCsr {
    nrows: usize,
    ncols: usize,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    values: Vec<[Real; 3]>,
}

impl DiagCsr {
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
