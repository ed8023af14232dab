//! # spm-core
//!
//! The vocabulary shared by every spm crate, and nothing that knows about kernels or particles:
//!
//! - [`Real`] (= `f64`), [`Vec3`], [`Mat3`]: 3-D only, as in the paper;
//! - [`dof`]: the unknown index `3a + i` of component `i` of particle `a`;
//! - [`Material`]: Lamé constants λ, μ and density ρ, validated (μ > 0, λ > −2μ/3, ρ > 0);
//! - [`BlockCsr`]: the canonical sparse operator of spm, compressed rows of 3×3 blocks, with a
//!   rayon mat-vec whose result is bit-identical at any thread count ([`Par`]), and
//!   conversions to `sprs` (CSR) and `faer` (CSC) matrices used as oracles and solvers;
//! - [`ScalarCsr`]: the scalar (one value per particle pair) sparse operators
//!   (traction trace, filter, de-convolution), and [`ComponentOperator`], which holds them
//!   either as such or per component (after folding symmetry planes);
//! - [`Num`]: numbers in messages, shortest round trip (scientific beyond 1e16 or below
//!   1e-5);
//! - [`SplitMix64`]: the seeded generator (`rand_xoshiro`'s) of jittered lattices, the
//!   reference stream of `splitmix64.c`, so lattices and store keys are reproducible;
//! - [`memory`]: the machine's total and available memory;
//! - [`quadrature`]: Gauss–Legendre rules for the assembly's integrals.

pub mod blob;
mod block_csr;
mod component;
mod diag_csr;
mod kernels;
mod material;
pub mod memory;
mod num_fmt;
mod par;
pub mod quadrature;
mod rng;
mod scalar_csr;
mod step_matrix;

pub use block_csr::{BlockCsr, BlockCsrError, BlockCsrF32, BlockCsrParts};
pub use component::ComponentOperator;
pub use diag_csr::{DiagCsr, DiagCsrParts};
pub use kernels::BlockValue;
pub use material::{Material, MaterialError};
pub use num_fmt::{Num, Num3};
pub use par::Par;
pub use rng::SplitMix64;
pub use scalar_csr::{ScalarCsr, ScalarCsrParts};
pub use step_matrix::{StencilBlockCsr, StepMatrix, Storage, SymBlockCsr, STENCIL_TOLERANCE};

/// The floating-point type of every computation in spm.
pub type Real = f64;
/// A point or vector in 3-D.
pub type Vec3 = nalgebra::Vector3<Real>;
/// A 3×3 block: entry `(i, k)` of the block `(a, b)` of an operator is the coefficient of
/// `u_k^b` in equation `i` of particle `a`.
pub type Mat3 = nalgebra::Matrix3<Real>;

/// The unknown index of component `i` (0..3) of particle `a`: `3a + i`.
///
/// Every global vector and matrix in spm uses this order (particles in lattice order with
/// x fastest, components interleaved).
#[inline]
pub const fn dof(a: usize, i: usize) -> usize {
    3 * a + i
}
