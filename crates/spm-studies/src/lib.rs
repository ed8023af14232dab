//! # spm-studies
//!
//! The sweeps behind the documentation pages. Each runs scenes through the library (or, for
//! [`study`], through `spm run` processes) and writes a Markdown page with its CSV and PNG
//! files; none is needed to run a scene.
//!
//! - [`lamb_table`]: the paper's Lamb test against the analytic solution over lattices, h/dx,
//!   filter and de-convolution (docs/lamb-table.md);
//! - [`compare`]: the paper's formulation against `galerkin` (docs/compare-formulations.md);
//! - [`study`]: the speed/accuracy trade of every knob, its Pareto front (docs/study);
//! - [`stability`]: runs at the extremes, each bounded or stopped with its cause
//!   (docs/stability);
//! - [`spectra`]: spectra, amplification factors and dispersion pages (docs/spectra);
//! - [`patch_page`]: the patch-test tables (docs/patch-tests.md);
//! - [`bench`](mod@bench): mat-vec, step, assembly and store timings against the machine's triad
//!   bandwidth (`spm bench`).
//!
//! Errors are `anyhow` errors: every study reports to a person at the command line and
//! stops, and the library errors it carries (runs, scenes, the store) keep their types in
//! the chain.

pub mod bench;
pub mod compare;
pub mod lamb_table;
pub mod patch_page;
mod runs;
pub mod spectra;
pub mod stability;
pub mod study;
mod table;
