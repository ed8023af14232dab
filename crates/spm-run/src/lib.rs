//! # spm-run
//!
//! One run of a scene: assemble its operators, sample its loads (by area overlap), set up
//! its boundaries (dashpots of transmitting faces, eqs. 31–34; prescribed displacements of
//! fixed faces, eq. 30), choose Δt from the operator's critical step, step in time by
//! central differences (eq. 23) with the filter (eq. 35), record the receivers (raw and
//! de-convolved, eq. 38), compare them with the analytic reference, and write the outputs:
//!
//! | file | content |
//! |---|---|
//! | `OUT/scene.toml` | the scene as run (overrides applied) |
//! | `OUT/receivers/NAME.csv` | `t,ux,uy,uz,vx,vy,vz`, de-convolved when de-convolution is on |
//! | `OUT/receivers/NAME.smoothed.csv` | the raw (kernel-smoothed) values, with de-convolution |
//! | `OUT/analytic/NAME.csv` | `t,uz,vz` of the reference |
//! | `OUT/sac/NAME.C.sac` | `output.sac = true`: SAC seismograms, C = ux … vz ([`sac_files`]) |
//! | `OUT/energy.csv` | `t,kinetic,potential,total`, when `output.energy_every > 0` |
//! | `OUT/summary.json` | sizes, Δt, wall times, peak memory, load resultants, errors |
//! | `OUT/vz.png`, `OUT/vz_deconvolution.png` | v_z against the reference (paper Figs. 2–4) |

mod checkpoint;
mod energy;
mod error;
pub mod figures;
pub mod forcing;
pub mod metrics;
mod options;
pub mod plan;
mod pre_run;
pub mod recorder;
pub mod reference;
mod run;
pub mod sac_files;
pub mod snapshots;
pub mod stations;
mod summary;
pub mod system;
pub mod time_function;
mod time_step;

pub use checkpoint::CHECKPOINT_FILE;
pub use error::RunError;
pub use metrics::Metrics;
pub use options::{prepare_output_dir, RunOptions};
pub use run::run;
pub use spm_time::Scheme;
pub use summary::{
    peak_memory, CaseSummary, EnergySummary, PreRun, ReceiverSummary, Summary, WallTimes,
};
pub use system::OperatorSystem;
pub use time_step::{scheme_of, time_step};

use std::path::Path;

fn write_text(path: &Path, text: &str) -> Result<(), RunError> {
    std::fs::write(path, text).map_err(|e| RunError::io(path, e))
}
