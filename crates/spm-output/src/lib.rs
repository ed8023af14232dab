//! # spm-output
//!
//! The file formats of spm's outputs, each readable by the tools of the field without glue:
//!
//! - [`vtk`]: VTK XML PolyData point clouds with point data (ParaView; snapshots, modes);
//! - [`npz`]: NumPy `.npy` arrays and `.npz` archives, scipy's sparse CSR `.npz`;
//! - [`matrix_market`]: operators as Matrix Market coordinate files (`scipy.io.mmread`);
//! - [`sac`]: receiver traces as SAC binary seismograms (SAC, `obspy.read`);
//! - [`csv`](mod@csv): reading back the numeric CSV tables spm writes;
//! - [`export`]: every operator of a geometry and its particle table (`spm export`).
//!
//! Figures (PNG) are drawn by spm-plot.

pub mod csv;
pub mod export;
pub mod matrix_market;
pub mod npz;
pub mod sac;
pub mod vtk;
