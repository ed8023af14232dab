use crate::{DiagCsr, Par, Real, ScalarCsr};
use serde::{Deserialize, Serialize};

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
