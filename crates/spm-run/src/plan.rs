//! What a run will cost before it steps: its steps and the bytes of its outputs, checked
//! against `time.max_steps`, `output.record_every` and the free space where the outputs go.
//! `spm run` refuses a plan with problems after the critical step fixes Δt and before the
//! first step; `spm check` reports the same problems.

use crate::RunError;
use spm_scene::spec::DeconvolutionMethod;
use spm_scene::SceneSpec;
use std::path::Path;

/// Characters of one f64 as the receiver and energy CSVs write it (`{:e}`, shortest
/// round trip): at most 24 ("-1.2345678901234567e-308").
const F64_CHARS: u64 = 24;
/// Bytes per particle of one `.vtp` snapshot besides its fields (before base64): six UInt8
/// face tags, Int32 `load` and `receiver`, Float64 points, Int64 connectivity and offsets.
const SNAPSHOT_FIXED_BYTES: u64 = 6 + 2 * 4 + 3 * 8 + 2 * 8;
/// A snapshot's XML around its arrays (measured: 2.1 KB), rounded up.
const SNAPSHOT_XML_BYTES: u64 = 4096;

/// A run's steps and output sizes (all load cases), from its Δt and particle count.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub dt: f64,
    /// Steps to `time.duration` (as the run counts them: ⌈duration/Δt⌉ + 2).
    pub steps: u64,
    /// Rows of each receiver's CSV (the header aside).
    pub receiver_rows: u64,
    /// Receiver CSVs, `.smoothed.csv` included, and `receivers.npz`: an upper bound.
    pub receiver_bytes: u64,
    /// SAC files (`output.sac`): six per receiver, a 632-byte header and 4 bytes a row.
    pub sac_bytes: u64,
    /// `.vtp` files (all cases) and their bytes.
    pub snapshot_files: u64,
    pub snapshot_bytes: u64,
    /// `energy.csv` (all cases): an upper bound.
    pub energy_bytes: u64,
}

impl Plan {
    /// The plan of `spec` stepped with `dt` on `particles` particles.
    pub fn new(spec: &SceneSpec, particles: usize, dt: f64) -> Self {
        let o = &spec.output;
        let last_row = saturating_u64((spec.time.duration / dt).ceil());
        let steps = last_row.saturating_add(2);
        let receiver_rows = last_row / o.record_every.max(1) + 1;
        let cases = spec.load_cases();
        let series: u64 = cases
            .iter()
            .map(|(_, c)| {
                let both = c.deconvolution.method != DeconvolutionMethod::None;
                c.receivers.len() as u64 * if both { 2 } else { 1 }
            })
            .sum();
        // A CSV row: t and six components with their commas; the npz holds 7 f64 per row.
        let row_bytes = 7 * (F64_CHARS + 1) + 7 * 8;
        let receiver_bytes = series.saturating_mul(receiver_rows.saturating_mul(row_bytes));
        let sac_bytes = match o.sac {
            false => 0,
            true => {
                let receivers: u64 = cases.iter().map(|(_, c)| c.receivers.len() as u64).sum();
                let file = (spm_output::sac::HEADER_BYTES as u64)
                    .saturating_add(receiver_rows.saturating_mul(4));
                receivers.saturating_mul(6).saturating_mul(file)
            }
        };
        let levels = (steps - 1)
            .checked_div(o.snapshot_every)
            .map_or(0, |l| l + 1)
            .saturating_add(o.snapshot_times.len() as u64);
        let snapshot_files = levels.saturating_mul(cases.len() as u64);
        let per_particle: u64 = o
            .snapshot_fields
            .iter()
            .map(|f| if f == "speed" { 8 } else { 24 })
            .sum::<u64>()
            + SNAPSHOT_FIXED_BYTES;
        let file = (particles as u64 * per_particle).div_ceil(3) * 4 + SNAPSHOT_XML_BYTES;
        let energy_rows = match o.energy_every {
            0 => 0,
            e => steps / e + 1,
        };
        Plan {
            dt,
            steps,
            receiver_rows,
            receiver_bytes,
            sac_bytes,
            snapshot_files,
            snapshot_bytes: snapshot_files.saturating_mul(file),
            energy_bytes: (cases.len() as u64)
                .saturating_mul(energy_rows.saturating_mul(4 * (F64_CHARS + 1))),
        }
    }

    /// Every output byte the plan writes (an upper bound but for the snapshots' XML).
    pub fn output_bytes(&self) -> u64 {
        self.receiver_bytes
            .saturating_add(self.sac_bytes)
            .saturating_add(self.snapshot_bytes)
            .saturating_add(self.energy_bytes)
    }

    /// What the run would refuse: more steps than `time.max_steps`, a `record_every` that
    /// leaves the receivers one row, outputs larger than the free space at `out` (its
    /// nearest existing ancestor), when that is known.
    pub fn problems(&self, spec: &SceneSpec, out: &Path) -> Vec<RunError> {
        let mut v = Vec::new();
        let input = |key: &str, message: String| RunError::Input {
            key: key.into(),
            message,
        };
        if self.steps > spec.time.max_steps {
            v.push(input(
                "time.duration",
                format!(
                    "{} over dt = {} is {} steps, more than time.max_steps = {} (a duration \
                     in the wrong unit?); shorten it, or raise time.max_steps",
                    spm_core::Num(spec.time.duration),
                    spm_core::Num(self.dt),
                    self.steps,
                    spec.time.max_steps
                ),
            ));
        }
        let o = &spec.output;
        if self.receiver_rows < 2 && self.steps > 2 {
            v.push(input(
                "output.record_every",
                format!(
                    "{} is more than the run's {} steps: every receiver would record only \
                     t = 0 (and no error can be measured); at most {}",
                    o.record_every,
                    self.steps - 2,
                    self.steps - 2
                ),
            ));
        }
        if let Some(free) = free_bytes(out) {
            if self.output_bytes() > free {
                v.push(input(
                    "output",
                    format!(
                        "the outputs need about {} ({}), more than the {} free at {}; \
                         raise output.record_every or output.snapshot_every, or shorten \
                         time.duration",
                        bytes(self.output_bytes()),
                        self.breakdown(),
                        bytes(free),
                        out.display()
                    ),
                ));
            }
        }
        v
    }

    /// "receivers 1.2 MB, SAC 0.3 MB, snapshots 3 GB (1200 files), energy 4 KB".
    pub fn breakdown(&self) -> String {
        let mut parts = vec![format!("receivers {}", bytes(self.receiver_bytes))];
        if self.sac_bytes > 0 {
            parts.push(format!("SAC {}", bytes(self.sac_bytes)));
        }
        if self.snapshot_files > 0 {
            parts.push(format!(
                "snapshots {} ({} files)",
                bytes(self.snapshot_bytes),
                self.snapshot_files
            ));
        }
        if self.energy_bytes > 0 {
            parts.push(format!("energy {}", bytes(self.energy_bytes)));
        }
        parts.join(", ")
    }
}

fn saturating_u64(x: f64) -> u64 {
    if x.is_nan() || x <= 0.0 {
        0
    } else if x >= u64::MAX as f64 {
        u64::MAX
    } else {
        x as u64
    }
}

/// `1.2 MB`, `3.4 GB`, `5 TB` (decimal units).
pub fn bytes(b: u64) -> String {
    let b = b as f64;
    match b {
        b if b >= 1e12 => format!("{:.1} TB", b / 1e12),
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        b if b >= 1e3 => format!("{:.1} KB", b / 1e3),
        b => format!("{b} B"),
    }
}

/// Free bytes for an unprivileged writer on the file system of `path` or its nearest
/// existing ancestor (None when it cannot be told).
pub fn free_bytes(path: &Path) -> Option<u64> {
    let abs = std::path::absolute(path).ok()?;
    let existing = abs.ancestors().find(|p| p.exists())?;
    fs4::available_space(existing).ok()
}
