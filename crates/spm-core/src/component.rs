use crate::{BlockCsr, Mat3, Par, Real, ScalarCsr};
use serde::Serialize;

/// A sparse operator on interleaved 3-vectors (traction trace, filter, de-convolution):
/// either one value per particle pair acting on each component alike, or — once mirror
/// particles of symmetry planes are folded in, where a mirrored column flips the sign of
/// some components — diagonal 3×3 blocks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum ComponentOperator {
    /// `M ⊗ I₃`.
    Scalar(ScalarCsr),
    /// Per-component values, stored as (diagonal) 3×3 blocks.
    Block(BlockCsr),
}

impl ComponentOperator {
    /// Rows (particles).
    pub fn nrows(&self) -> usize {
        match self {
            Self::Scalar(m) => m.nrows(),
            Self::Block(m) => m.nrows(),
        }
    }
    /// Columns (particles or boundary points).
    pub fn ncols(&self) -> usize {
        match self {
            Self::Scalar(m) => m.ncols(),
            Self::Block(m) => m.ncols(),
        }
    }
    /// Stored particle pairs.
    pub fn nnz_pairs(&self) -> usize {
        match self {
            Self::Scalar(m) => m.nnz(),
            Self::Block(m) => m.nnz_blocks(),
        }
    }
    /// Bytes of the stored arrays.
    pub fn bytes(&self) -> usize {
        match self {
            Self::Scalar(m) => m.bytes(),
            Self::Block(m) => m.bytes(),
        }
    }
    /// `y = M x` for interleaved 3-vectors.
    pub fn mul_vec3(&self, x: &[Real], y: &mut [Real], par: Par) {
        match self {
            Self::Scalar(m) => m.mul_vec3(x, y, par),
            Self::Block(m) => m.mul_vec(x, y, par),
        }
    }
    /// Row `a` as `(column, per-component values)`.
    pub fn row(&self, a: usize) -> Vec<(usize, [Real; 3])> {
        match self {
            Self::Scalar(m) => m.row(a).map(|(c, v)| (c, [v; 3])).collect(),
            Self::Block(m) => m
                .row(a)
                .map(|(c, b): (usize, Mat3)| (c, [b[(0, 0)], b[(1, 1)], b[(2, 2)]]))
                .collect(),
        }
    }
    /// The scalar matrix, when the operator is one.
    pub fn as_scalar(&self) -> Option<&ScalarCsr> {
        match self {
            Self::Scalar(m) => Some(m),
            Self::Block(_) => None,
        }
    }
}
