//! `summary.json`: what a run reports, before stepping ([`PreRun`]) and after ([`Summary`]).

use crate::{forcing, snapshots, Metrics};
use serde::Serialize;
use spm_spectra::critical;
use spm_store::OperatorSource;
use std::collections::BTreeMap;

/// Per-receiver entry of the summary.
#[derive(Clone, Debug, Serialize)]
pub struct ReceiverSummary {
    pub particle: usize,
    pub requested: [f64; 3],
    pub position: [f64; 3],
    pub distance: f64,
    /// The compared component (`x`, `y`, `z`), with a reference.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub component: Option<&'static str>,
    /// A point-source reference: the end of the receiver's window, the arrival of the first
    /// reflection from any face of the box (the reference and the metrics stop there).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window_end: Option<f64>,
    /// The recorded series (de-convolved or interpolated when that is on); none without a
    /// reference, or where the reference is zero over the window ([`crate::metrics::metrics`]).
    #[serde(flatten)]
    pub metrics: Option<Metrics>,
    /// The raw particle values (the nearest particle's; the paper's smoothed field), with
    /// de-convolution or interpolation on, against the same reference.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub smoothed: Option<Metrics>,
}

/// What the run's memory held at its peak: the operators and the stepping state it steps
/// with, and the rest (`scratch_bytes`: what the assembly needed beyond them on a store miss,
/// the store's and outputs' buffers, the libraries).
#[derive(Clone, Debug, Default, Serialize)]
pub struct MemoryReport {
    /// The operators held while stepping: L as stepped (`operators.storage`, `precision`),
    /// the weights, filter, dashpots and prescribed points, and the receivers' rows.
    pub operators_bytes: usize,
    /// The stepping state ([`crate::run`]'s `state_bytes`).
    pub state_bytes: usize,
    /// Peak resident memory (VmHWM) where the OS reports it.
    pub peak_memory_bytes: Option<u64>,
    /// The peak per particle.
    pub peak_bytes_per_particle: Option<f64>,
    /// The peak less the operators and the state.
    pub scratch_bytes: Option<u64>,
    /// The peak over the operators and the state.
    pub peak_over_operators_and_state: Option<f64>,
}

impl MemoryReport {
    /// The report with the peak measured now, for `particles` particles.
    pub fn at_peak(mut self, particles: usize) -> Self {
        let held = (self.operators_bytes + self.state_bytes) as u64;
        self.peak_memory_bytes = peak_memory();
        self.peak_bytes_per_particle = self.peak_memory_bytes.map(|p| p as f64 / particles as f64);
        self.scratch_bytes = self.peak_memory_bytes.map(|p| p.saturating_sub(held));
        self.peak_over_operators_and_state = self.peak_memory_bytes.map(|p| p as f64 / held as f64);
        self
    }
}

/// Wall-clock seconds of the run's phases.
#[derive(Clone, Debug, Default, Serialize)]
pub struct WallTimes {
    /// The operators: loaded from the store, or assembled (and saved).
    pub assembly: f64,
    /// max |λ(L)| for Δt_c: 0 on a store hit (it is stored with the operators).
    pub critical_step: f64,
    /// Everything else before the first step: scene checks, output directory, each load
    /// case's forcing, receivers and logs.
    pub setup: f64,
    pub stepping: f64,
    pub reference: f64,
    pub outputs: f64,
    /// The whole run, from its first check to `summary.json`.
    pub total: f64,
}

impl WallTimes {
    /// The phases in one line, the run's wall time last and against its stepping.
    pub fn phases(&self) -> String {
        format!(
            "operators {:.2} s, critical step {:.2} s, set-up {:.2} s, stepping {:.2} s, \
             reference {:.2} s, outputs {:.2} s; wall {:.2} s = {:.2} x the stepping",
            self.assembly,
            self.critical_step,
            self.setup,
            self.stepping,
            self.reference,
            self.outputs,
            self.total,
            self.total / self.stepping
        )
    }
}

/// What `spm run` reports before stepping (and keeps in `summary.json`).
#[derive(Clone, Debug, Default, Serialize)]
pub struct PreRun {
    pub particles: usize,
    pub nnz: usize,
    pub operator_bytes: usize,
    pub peak_memory_bytes: Option<u64>,
    pub dt_critical: f64,
    pub dt: f64,
    /// The loads' dominant frequency (triangle: 1/(2 t1); Ricker: its peak frequency).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dominant_frequency: Option<f64>,
    /// c_s / (f dx) at that frequency.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub points_per_s_wavelength: Option<f64>,
    /// Points per wavelength the paper's interior operator needs for 5 % phase error
    /// (dispersion analysis), `None` when 40 are not enough or for `galerkin` (whose
    /// dispersion is in docs/galerkin.md).
    pub points_per_wavelength_for_5_percent: Option<f64>,
    pub warnings: Vec<String>,
}

/// The results of one load case.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CaseSummary {
    pub loads: Vec<forcing::LoadReport>,
    pub receivers: BTreeMap<String, ReceiverSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergySummary>,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// `completed`, `interrupted` (SIGINT/SIGTERM: a checkpoint at `steps` is kept) or
    /// `diverged`.
    pub status: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    pub spm_version: String,
    pub particles: usize,
    pub boundary_particles: usize,
    pub dx: f64,
    pub h: f64,
    /// Scalar non-zeros of L (9 per block).
    pub nnz: usize,
    pub nnz_blocks: usize,
    /// Bytes of all operators the run holds.
    pub operator_bytes: usize,
    /// `operators.precision` of the stepping operator L.
    pub precision: spm_scene::spec::Precision,
    /// `operators.storage` of the stepping operator L.
    pub storage: spm_core::Storage,
    /// Bytes one step reads and writes at the least: L as the step reads it, the filter Φ
    /// when there is one, and five passes over the 3N·k state (read uⁿ and uⁿ⁻¹, write and
    /// read L u, write uⁿ⁺¹; the filter adds two; generalized-α four more: read and write vⁿ
    /// and aⁿ). Divided by the time per step it is the bandwidth the step achieves.
    pub bytes_per_step: usize,
    /// `time.integrator`, and `time.rho_b` for generalized-α.
    pub integrator: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rho_b: Option<f64>,
    pub dt: f64,
    /// The critical step of the integrator: Ω_crit/sqrt(max|λ(L/ρ)|).
    pub dt_critical: f64,
    pub dt_over_critical: f64,
    pub critical: critical::Critical,
    pub steps: u64,
    pub duration: f64,
    /// Load cases stepped together.
    pub load_cases: usize,
    /// The pre-run report.
    pub pre_run: PreRun,
    /// The checkpoint step a resumed run continued from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resumed_from_step: Option<u64>,
    /// Snapshot files written and what they cost (`output.snapshot_every`/`snapshot_times`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snapshots: Option<snapshots::SnapshotReport>,
    pub wall_seconds: WallTimes,
    pub peak_memory_bytes: Option<u64>,
    /// The peak and its breakdown.
    pub memory: MemoryReport,
    /// Where the operators came from.
    pub operators: OperatorSource,
    /// The single load case's results (empty with `[[cases]]`), at the top level of
    /// `summary.json`.
    #[serde(flatten)]
    pub results: CaseSummary,
    /// How receivers were compared with the reference: the comparison grid's Δs, the error
    /// window and the low-pass frequency (`[reference]` with its defaults resolved).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comparison: Option<spm_scene::spec::Comparison>,
    /// With `[[cases]]`: each case's results by name.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub cases: BTreeMap<String, CaseSummary>,
}

/// The discrete energy over the run (`output.energy_every > 0`).
#[derive(Clone, Debug, Serialize)]
pub struct EnergySummary {
    pub samples: usize,
    pub first: f64,
    pub max: f64,
    pub last: f64,
    /// max |E| over the run / max |E| over its first 10 %.
    pub growth: f64,
}

/// Peak resident memory of this process (VmHWM), where the OS reports it.
pub fn peak_memory() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}
