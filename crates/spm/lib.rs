//! # spm — the smoothed point method for linear elastic waves
//!
//! A reference implementation of Ding, Wu, Long & Liang (2005), "A new version of smoothed
//! point method to simulate linear elastic wave propagation": the very weak kernel estimate
//! of linear elastodynamics compiled once into global sparse operators.
//!
//! This facade re-exports the crates, in the order the data flows:
//! - [`core`] (spm-core): scalars, material, the sparse matrices and their mat-vec kernels;
//! - [`scene`] (spm-scene): scene files, their checks, the box, particles and neighbours;
//! - [`assembly`] (spm-assembly): the formulations (`paper`, `galerkin`) compiled to operators;
//! - [`store`] (spm-store): the operator store, keyed by the inputs that change operators;
//! - [`spectra`] (spm-spectra): critical step, spectra and amplification factors, dispersion;
//! - [`time`] (spm-time): central differences and generalized-α on a `SecondOrderSystem`;
//! - [`run`] (spm-run): a scene's loads, boundaries and receivers stepped in time;
//! - [`output`] (spm-output): VTK, npz, Matrix Market and CSV files;
//! - [`plot`] (spm-plot): PNG figures;
//! - [`analytic`] (spm-analytic): reference solutions (Lamb's problem, Pekeris 1955);
//! - [`signal`] (spm-signal): resampling, zero-phase low-pass and time–frequency misfits of
//!   seismograms;
//! - [`studies`] (spm-studies): the sweeps behind the documentation pages;
//! - [`cli`] (spm-cli): the `spm` command.

pub use spm_analytic as analytic;
pub use spm_assembly as assembly;
pub use spm_cli as cli;
pub use spm_core as core;
pub use spm_output as output;
pub use spm_plot as plot;
pub use spm_run as run;
pub use spm_scene as scene;
pub use spm_signal as signal;
pub use spm_spectra as spectra;
pub use spm_store as store;
pub use spm_studies as studies;
pub use spm_time as time;
