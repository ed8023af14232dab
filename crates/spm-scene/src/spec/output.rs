//! `[output]`: what a run writes besides its receivers, and the names its outputs may have.

use serde::{Deserialize, Serialize};

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Record receivers every this many steps (default 1).
    #[serde(default = "one_u64")]
    pub record_every: u64,
    /// Write PNG figures (default true).
    #[serde(default = "yes")]
    pub plots: bool,
    /// Sample the discrete energy every this many steps into `energy.csv` (0: never, the
    /// default; each sample costs one extra operator application).
    #[serde(default)]
    pub energy_every: u64,
    /// Write `OUT/checkpoint.bin` every this many steps (0: never, the default).
    #[serde(default)]
    pub checkpoint_every: u64,
    /// Write `OUT/checkpoint.bin` when this many minutes passed since the last one (0:
    /// never, the default).
    #[serde(default)]
    pub checkpoint_minutes: f64,
    /// Write a wavefield snapshot (`OUT/snapshots/step_NNNNNN.vtp`, listed with its time in
    /// `OUT/snapshots.pvd`) every this many steps (0: never, the default: snapshots cost
    /// disk and a copy of the fields).
    #[serde(default)]
    pub snapshot_every: u64,
    /// Snapshots at these times too (each at the nearest step), in [0, time.duration].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub snapshot_times: Vec<f64>,
    /// The point fields of a snapshot, from `u`, `v`, `speed` (|v|); default all three. The
    /// particle tags (faces, load patch, receivers) are always written.
    #[serde(default = "all_snapshot_fields")]
    pub snapshot_fields: Vec<String>,
    /// Write every receiver's displacement and velocity as SAC binary seismograms, one file
    /// per component (`OUT/sac/NAME.ux.sac` … `NAME.vz.sac`, each case's in `OUT/CASE/sac/`).
    /// Default false: six more files per receiver that only seismology tools need; the same
    /// traces are in `receivers.npz` and the CSVs.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub sac: bool,
}

/// The fields a snapshot can hold.
pub const SNAPSHOT_FIELDS: [&str; 3] = ["u", "v", "speed"];

fn all_snapshot_fields() -> Vec<String> {
    SNAPSHOT_FIELDS.iter().map(|s| s.to_string()).collect()
}

fn one_u64() -> u64 {
    1
}
fn yes() -> bool {
    true
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            record_every: 1,
            plots: true,
            energy_every: 0,
            checkpoint_every: 0,
            checkpoint_minutes: 0.0,
            snapshot_every: 0,
            snapshot_times: Vec::new(),
            snapshot_fields: all_snapshot_fields(),
            sac: false,
        }
    }
}

/// The longest receiver or case name: its files (`NAME.smoothed.csv`, `NAME.smoothed.npy`)
/// stay well inside the 255 bytes a file name may have.
pub const MAX_NAME_LEN: usize = 100;

/// What a run writes at the top of its output directory: a case's directory `OUT/NAME/` must
/// not be one of them (compared case-insensitively, as outputs are copied to file systems
/// that do not tell `Summary.json` from `summary.json`).
pub const RESERVED_CASE_NAMES: [&str; 16] = [
    "summary.json",
    "scene.toml",
    "checkpoint.bin",
    "receivers",
    "analytic",
    "receivers.npz",
    "sac",
    "energy.csv",
    "snapshots",
    "snapshots.pvd",
    "vx.png",
    "vy.png",
    "vz.png",
    "vx_deconvolution.png",
    "vy_deconvolution.png",
    "vz_deconvolution.png",
];
