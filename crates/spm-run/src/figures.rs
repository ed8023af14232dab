//! PNG figures of a run.

use crate::recorder::Recorder;
use crate::reference::Reference;
use crate::RunError;
use std::path::Path;

/// `vz.png` (and `vz_deconvolution.png` with de-convolution).
pub fn receiver_figures(
    _out: &Path,
    _rec: &Recorder,
    _reference: Option<&Reference>,
) -> Result<(), RunError> {
    Ok(())
}
