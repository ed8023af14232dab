//! # spm-spectra
//!
//! What the eigenvalues of the discrete operator say about a scene, in the order a run asks:
//!
//! - [`critical`]: the critical step Δt_c = Ω_crit/sqrt(max|λ(L/ρ)|) of an integrator, by
//!   power iteration with Gershgorin's bound as a check (every run, `spm check`);
//! - [`spectrum`]: every eigenvalue of L/ρ (dense), the extreme one by Arnoldi, the
//!   eigenvalues of one full time step (amplification factors, with dashpots and filter),
//!   the damped system's, and the numbers that decide stability (`spm spectrum`);
//! - [`dispersion`]: Bloch-wave analysis of the interior stencil on an infinite lattice:
//!   phase speeds against points per wavelength (`spm dispersion`, the pre-run report).
//!
//! Every function takes its parallelism ([`spm_core::Par`]) as an argument and none sets
//! a global thread pool; the dense eigensolvers run sequentially so that a spectrum is the
//! same bit for bit at any thread count.

pub mod critical;
pub mod dispersion;
pub mod lanczos;
pub mod spectrum;

pub use critical::{critical_step, Critical};
