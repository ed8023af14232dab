//! The operators on interleaved 3-vectors that act on each displacement component alone
//! (traction trace, filter, de-convolution): [`ScalarCsr`] (one value for the three
//! components), [`DiagCsr`] (one per component, once mirror particles are folded in) and
//! [`ComponentOperator`], either of them.

use super::csr::{Csr, CsrValue};
use crate::{Par, Real};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rows per rayon task of these products (results do not depend on it: one writer per row).
const ROWS_PER_TASK: usize = 512;

/// A scalar sparse matrix in compressed-row form, for the operators that act on each
/// displacement component alike: traction trace B (N × N_boundary), filter Φ and
/// de-convolution D (N × N).
///
/// Deserialisation goes through [`Csr::try_from_parts`], like [`crate::BlockCsr`]'s, so
/// a corrupt file cannot produce an out-of-bounds access.
pub type ScalarCsr = Csr<Real>;

/// A sparse matrix of diagonal 3×3 blocks in compressed-row form: three values per particle
/// pair, one per displacement component. The scalar operators take this form once mirror
/// particles are folded in (a mirrored column flips the sign of some components).
pub type DiagCsr = Csr<[Real; 3]>;

/// A value that multiplies component `i` of a 3-vector by `component(i)`: a scalar (the same
/// for the three) or a diagonal.
pub trait PerComponent: CsrValue {
    fn component(&self, i: usize) -> Real;
}

impl PerComponent for Real {
    #[inline(always)]
    fn component(&self, _: usize) -> Real {
        *self
    }
}

impl PerComponent for [Real; 3] {
    #[inline(always)]
    fn component(&self, i: usize) -> Real {
        self[i]
    }
}

impl<V: PerComponent> Csr<V> {
    /// `y = M x` for interleaved 3-vectors (`x.len() == 3 ncols`): component i is mapped by
    /// the component-i values.
    pub fn mul_vec3(&self, x: &[Real], y: &mut [Real], par: Par) {
        self.mul_interleaved::<3>(x, y, par)
    }

    /// `Y = M X` for `k` interleaved 3-vectors stored dof-major (entry `(3c + i, q)` at
    /// `x[(3c + i) k + q]`); case q equals [`Csr::mul_vec3`] of case q bit for bit.
    pub fn mul_vec3_multi(&self, x: &[Real], y: &mut [Real], k: usize, par: Par) {
        if k == 1 {
            return self.mul_vec3(x, y, par);
        }
        assert_eq!(
            x.len(),
            3 * k * self.ncols,
            "{}: x has the wrong length",
            V::NAME
        );
        assert_eq!(
            y.len(),
            3 * k * self.nrows,
            "{}: y has the wrong length",
            V::NAME
        );
        let w = 3 * k;
        let rows = |first: usize, y: &mut [Real]| {
            for (r, out) in y.chunks_exact_mut(w).enumerate() {
                let a = first + r;
                out.iter_mut().for_each(|v| *v = 0.0);
                for p in self.row_ptr[a]..self.row_ptr[a + 1] {
                    let (c, v) = (self.cols[p] as usize, &self.values[p]);
                    let xs = &x[w * c..w * c + w];
                    for i in 0..3 {
                        let vi = v.component(i);
                        for q in 0..k {
                            out[i * k + q] += vi * xs[i * k + q];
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

    /// `y = M x` for `C` values per row and column (C = 1: one value per column; C = 3:
    /// interleaved 3-vectors), component `i` multiplied by `component(i)`.
    fn mul_interleaved<const C: usize>(&self, x: &[Real], y: &mut [Real], par: Par) {
        assert_eq!(
            x.len(),
            C * self.ncols,
            "{}: x has the wrong length",
            V::NAME
        );
        assert_eq!(
            y.len(),
            C * self.nrows,
            "{}: y has the wrong length",
            V::NAME
        );
        let rows = |first: usize, y: &mut [Real]| {
            for (r, out) in y.chunks_exact_mut(C).enumerate() {
                let a = first + r;
                let mut acc = [0.0; C];
                for p in self.row_ptr[a]..self.row_ptr[a + 1] {
                    let (c, v) = (self.cols[p] as usize, &self.values[p]);
                    for (i, s) in acc.iter_mut().enumerate() {
                        *s += v.component(i) * x[C * c + i];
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
}

impl ScalarCsr {
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.cols.len()
    }

    /// `y = M x` for one value per column (`x.len() == ncols`).
    pub fn mul_vec(&self, x: &[Real], y: &mut [Real], par: Par) {
        self.mul_interleaved::<1>(x, y, par)
    }

    /// `(row, col, value)` in row-major order.
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, Real)> + '_ {
        (0..self.nrows).flat_map(move |a| self.row(a).map(move |(c, v)| (a, c, v)))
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

impl DiagCsr {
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
}

/// A sparse operator on interleaved 3-vectors (traction trace, filter, de-convolution):
/// either one value per particle pair acting on each component alike, or — once mirror
/// particles of symmetry planes are folded in, where a mirrored column flips the sign of
/// some components — one value per component (diagonal 3×3 blocks).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ComponentOperator {
    /// `M ⊗ I₃`.
    Scalar(ScalarCsr),
    /// Per-component values.
    Diagonal(DiagCsr),
}

impl ComponentOperator {
    /// Rows (particles).
    pub fn nrows(&self) -> usize {
        match self {
            Self::Scalar(m) => m.nrows(),
            Self::Diagonal(m) => m.nrows(),
        }
    }
    /// Columns (particles or boundary points).
    pub fn ncols(&self) -> usize {
        match self {
            Self::Scalar(m) => m.ncols(),
            Self::Diagonal(m) => m.ncols(),
        }
    }
    /// Stored particle pairs.
    pub fn nnz_pairs(&self) -> usize {
        match self {
            Self::Scalar(m) => m.nnz(),
            Self::Diagonal(m) => m.nnz_blocks(),
        }
    }
    /// Bytes of the stored arrays.
    pub fn bytes(&self) -> usize {
        match self {
            Self::Scalar(m) => m.bytes(),
            Self::Diagonal(m) => m.bytes(),
        }
    }
    /// `y = M x` for interleaved 3-vectors.
    pub fn mul_vec3(&self, x: &[Real], y: &mut [Real], par: Par) {
        match self {
            Self::Scalar(m) => m.mul_vec3(x, y, par),
            Self::Diagonal(m) => m.mul_vec3(x, y, par),
        }
    }
    /// `Y = M X` for `k` cases stored dof-major; case q equals `mul_vec3` of case q.
    pub fn mul_vec3_multi(&self, x: &[Real], y: &mut [Real], k: usize, par: Par) {
        match self {
            Self::Scalar(m) => m.mul_vec3_multi(x, y, k, par),
            Self::Diagonal(m) => m.mul_vec3_multi(x, y, k, par),
        }
    }
    /// Row `a` as `(column, per-component values)`.
    pub fn row(&self, a: usize) -> Vec<(usize, [Real; 3])> {
        match self {
            Self::Scalar(m) => m.row(a).map(|(c, v)| (c, [v; 3])).collect(),
            Self::Diagonal(m) => m.row(a).collect(),
        }
    }
    /// The scalar matrix, when the operator is one.
    pub fn as_scalar(&self) -> Option<&ScalarCsr> {
        match self {
            Self::Scalar(m) => Some(m),
            Self::Diagonal(_) => None,
        }
    }
}
