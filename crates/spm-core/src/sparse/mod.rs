//! The sparse operators of spm and their products.
//!
//! - [`csr`]: the compressed-row matrix [`Csr`], generic over what an entry holds
//!   ([`CsrValue`]): pattern, validation, construction from rows, iteration, serialisation;
//! - [`fill`]: construction in place when the row lengths are known first (no per-row lists);
//! - [`block`]: 3×3 blocks, [`BlockCsr`] (the canonical operator) and [`BlockCsrF32`];
//! - [`component`]: [`ScalarCsr`] and [`DiagCsr`], which act on each displacement component
//!   alone, and [`ComponentOperator`], either of them;
//! - `kernels`: the one block mat-vec every block storage goes through (one writer per
//!   row: the same bits at any thread count);
//! - [`lattice`]: the stencil storage's product with one vector, its stencil rows as a
//!   translation-invariant stencil on x split by component (the same bits);
//! - [`step_matrix`]: the storages of the stepping operator L that move fewer bytes per
//!   mat-vec (symmetric blocks, a shared stencil, `f32` values) and [`StepMatrix`], any of
//!   them.

pub mod block;
pub mod component;
pub mod csr;
pub mod fill;
mod kernels;
pub mod lattice;
mod stencil;
mod stencil_build;
pub mod step_matrix;

pub use block::{BlockCsr, BlockCsrF32};
pub use component::{ComponentOperator, DiagCsr, PerComponent, ScalarCsr};
pub use csr::{BlockCsrParts, Csr, CsrError, CsrValue, DiagCsrParts, ScalarCsrParts};
pub use fill::{fill_rows, fill_slices, row_ptr_of, RowFill};
pub use kernels::BlockValue;
pub use stencil_build::StencilBuilder;
pub use step_matrix::{StencilBlockCsr, StepMatrix, Storage, SymBlockCsr, STENCIL_TOLERANCE};

/// Arrays that do not form a valid matrix (the name from when it was [`BlockCsr`]'s alone).
pub type BlockCsrError = CsrError;
