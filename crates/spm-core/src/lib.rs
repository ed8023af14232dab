//! # spm-core
//!
//! The vocabulary shared by every spm crate, and nothing that knows about kernels or particles.
//! In the order data flows through a run:
//!
//! - [`Real`] (= `f64`), [`Vec3`], [`Mat3`]: 3-D only, as in the paper; [`dof`]: the unknown
//!   index `3a + i` of component `i` of particle `a`;
//! - [`Material`]: Lamé constants λ, μ and density ρ, validated (μ > 0, λ > −2μ/3, ρ > 0);
//! - [`SplitMix64`]: the seeded generator (`rand_xoshiro`'s) of jittered lattices, the
//!   reference stream of `splitmix64.c`, so lattices and store keys are reproducible;
//! - [`quadrature`]: the Gauss–Legendre rule of the assembly's integrals;
//! - [`memory`]: the machine's total and available memory, which bounds what is assembled;
//! - [`sparse`]: the operators the assembly produces and the stepping multiplies: one
//!   compressed-row matrix [`Csr`] over the value of an entry — [`BlockCsr`] (3×3 blocks,
//!   the canonical operator, with conversions to `sprs` and `faer` used as oracles and
//!   solvers), [`ScalarCsr`] and [`DiagCsr`] (traction trace, filter, de-convolution; held
//!   as a [`ComponentOperator`]) — the one block mat-vec kernel, bit-identical at any thread
//!   count ([`Par`]), and the leaner storages of the stepping operator ([`StepMatrix`]);
//! - [`blob`]: the large arrays as byte strings, for the operator store;
//! - [`Num`]: numbers in messages, shortest round trip (scientific beyond 1e16 or below
//!   1e-5).

pub mod blob;
pub mod cg;
mod material;
pub mod memory;
mod num_fmt;
mod par;
pub mod quadrature;
mod rng;
pub mod sparse;

pub use material::{Material, MaterialError};
pub use num_fmt::{Num, Num3};
pub use par::Par;
pub use rng::SplitMix64;
pub use sparse::{
    BlockCsr, BlockCsrError, BlockCsrF32, BlockCsrParts, BlockValue, ComponentOperator, Csr,
    CsrError, CsrValue, DiagCsr, DiagCsrParts, ScalarCsr, ScalarCsrParts, StencilBlockCsr,
    StencilBuilder, StepMatrix, Storage, SymBlockCsr, STENCIL_TOLERANCE,
};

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
