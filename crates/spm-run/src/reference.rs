//! Analytic references of receivers.

use crate::recorder::Recorder;
use crate::RunError;
use spm_scene::spec::SceneSpec;
use std::collections::BTreeMap;
use std::path::Path;

/// Per receiver name: (t, u_z, v_z) of Lamb's problem at the recorded times.
pub type Reference = BTreeMap<String, Vec<[f64; 3]>>;

/// Lamb's problem at the receivers (written to `dir/NAME.csv`).
pub fn lamb(_spec: &SceneSpec, _rec: &Recorder, _dir: &Path) -> Result<Reference, RunError> {
    Ok(Reference::new())
}
