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
//! | `OUT/energy.csv` | `t,kinetic,potential,total`, when `output.energy_every > 0` |
//! | `OUT/summary.json` | sizes, Δt, wall times, peak memory, load resultants, errors |
//! | `OUT/vz.png`, `OUT/vz_deconvolution.png` | v_z against the reference (paper Figs. 2–4) |

pub mod figures;
pub mod forcing;
pub mod metrics;
pub mod plan;
pub mod recorder;
pub mod reference;
pub mod snapshots;
pub mod system;
pub mod time_function;

use serde::Serialize;
use spm_assembly::{AssemblyError, AssemblyParams, LocalContext};
use spm_core::Par;
use spm_scene::spec::DeconvolutionMethod;
use spm_scene::spec::{snap_receivers, DtSpec, ReferenceKind, SceneSpec};
use spm_scene::SceneError;
use spm_store::{obtain_operators, OperatorSource, StorePolicy};
pub use spm_time::Scheme;
use spm_time::{Integrator, SecondOrderSystem, StepError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use metrics::Metrics;
use spm_spectra::{critical, dispersion};
pub use system::OperatorSystem;

/// A failed run. Outputs written before the failure stay on disk.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    /// A scene input that only a run can check (a CSV table, …).
    #[error("{key}: {message}")]
    Input { key: String, message: String },
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// Δt above the critical step.
    #[error(
        "time.dt = {dt:e} is above the critical step {dt_critical:e} of {integrator} \
         (Omega_crit/sqrt(max|eig(L/rho)|), Omega_crit = {omega_crit}, max|eig| = {lambda:e}); \
         use time.dt = \"auto\" or a smaller step, or set time.allow_unstable = true to run \
         it anyway"
    )]
    Unstable {
        dt: f64,
        dt_critical: f64,
        lambda: f64,
        integrator: &'static str,
        omega_crit: f64,
    },
    /// SIGINT or SIGTERM ([`RunOptions::interrupt`]): the step was finished, the outputs
    /// and a checkpoint written.
    #[error(
        "interrupted at step {step} of {steps} (t = {t}); the receivers' rows so far, \
         summary.json (status \"interrupted\") and a checkpoint are in {}; continue with \
         spm run --resume {}",
        out.display(), out.display()
    )]
    Interrupted {
        step: u64,
        t: f64,
        steps: u64,
        out: PathBuf,
    },
    /// The state became non-finite or exploded.
    #[error(
        "the run diverged at step {step} (t = {t}): particle {particle} at \
         ({:.6}, {:.6}, {:.6}), displacement u{} = {value:e}; outputs up to the previous \
         recorded level are in {}",
        position[0], position[1], position[2], component + 1, out.display()
    )]
    Diverged {
        step: u64,
        t: f64,
        particle: usize,
        component: usize,
        position: [f64; 3],
        value: f64,
        out: PathBuf,
    },
}

impl RunError {
    pub(crate) fn io(path: &Path, error: std::io::Error) -> Self {
        RunError::Io {
            path: path.to_path_buf(),
            error,
        }
    }
}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory (created).
    pub out: PathBuf,
    /// Directory that relative paths in the scene (CSV tables) are resolved against.
    pub base_dir: PathBuf,
    pub par: Par,
    /// Assembly memory limit in bytes (`None`: the machine's available memory).
    pub memory_limit: Option<u64>,
    /// No pre-run report and no progress bar.
    pub quiet: bool,
    /// The operator store (off by default; the CLI uses the project's store).
    pub store: StorePolicy,
    /// Continue the run in `out` from its checkpoint.
    pub resume: bool,
    /// Abort the process right after this step (tests of checkpoint and resume).
    pub abort_after_step: Option<u64>,
    /// Replace the outputs of another scene (or discard a checkpoint) found in `out`
    /// ([`prepare_output_dir`]); default false.
    pub overwrite: bool,
    /// The scene file the spec was read from, which the run must never write over.
    pub scene_file: Option<PathBuf>,
    /// Set (by a signal handler, `spm run`'s for SIGINT and SIGTERM) to stop the run after the
    /// current step: its outputs and a checkpoint are written, `summary.json` says
    /// `interrupted`, and the run returns [`RunError::Interrupted`].
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl RunOptions {
    /// Defaults: rayon, relative paths from the current directory, reports on.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            base_dir: PathBuf::from("."),
            par: Par::Rayon,
            memory_limit: None,
            quiet: false,
            store: StorePolicy::Off,
            resume: false,
            abort_after_step: None,
            overwrite: false,
            scene_file: None,
            interrupt: None,
        }
    }
}

/// The outputs a run writes at the top of its directory, and its per-case directories.
fn run_outputs(spec: &SceneSpec) -> impl Iterator<Item = String> + '_ {
    spm_scene::spec::RESERVED_CASE_NAMES
        .iter()
        .map(|s| s.to_string())
        .chain(spec.cases.iter().map(|c| c.name.clone()))
}

/// The output-directory policy of a run that does not resume: the scene file is never
/// written over (`OUT/scene.toml` is the run's); a directory that holds another scene's run,
/// a checkpoint of an unfinished run, or files that are no run's is refused unless
/// `opts.overwrite`; and what an earlier run of this scene (or, with `overwrite`, any run)
/// wrote there is removed first, so that no stale snapshot, energy log or figure stays beside
/// the new outputs. Other files are left alone.
pub fn prepare_output_dir(spec: &SceneSpec, opts: &RunOptions) -> Result<(), RunError> {
    let out = &opts.out;
    let refuse = |message: String| RunError::Input {
        key: "--out".into(),
        message: format!("{}: {message}", out.display()),
    };
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if let Some(input) = &opts.scene_file {
        if same(input, &out.join("scene.toml")) {
            return Err(refuse(format!(
                "the scene file {} is the run's own scene.toml there, which the run writes; \
                 choose another output directory",
                input.display()
            )));
        }
    }
    let Ok(mut entries) = std::fs::read_dir(out) else {
        return std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e));
    };
    if entries.next().is_none() {
        return Ok(());
    }
    let old = std::fs::read_to_string(out.join("scene.toml")).ok();
    let a_run = old.is_some() || out.join("summary.json").exists();
    let overwrite = " (or pass --overwrite to replace the run's outputs there)";
    if !opts.overwrite {
        if out.join(CHECKPOINT_FILE).exists() {
            return Err(refuse(format!(
                "holds the checkpoint of an unfinished run; continue it with spm run --resume \
                 {}, or choose another output directory{overwrite}",
                out.display()
            )));
        }
        if !a_run {
            return Err(refuse(format!(
                "is not empty and holds no spm run; choose an empty or new directory{overwrite}"
            )));
        }
        if old.as_deref() != Some(spec.to_toml().as_str()) {
            return Err(refuse(format!(
                "holds the outputs of another scene (its scene.toml differs from this one); \
                 choose another output directory{overwrite}"
            )));
        }
    }
    let old_spec = old.as_deref().and_then(|t| SceneSpec::parse(t).ok());
    let names: std::collections::BTreeSet<String> = run_outputs(spec)
        .chain(
            old_spec
                .iter()
                .flat_map(|o| run_outputs(o).collect::<Vec<_>>()),
        )
        .collect();
    for name in names {
        let p = out.join(&name);
        let r = if p.is_dir() {
            std::fs::remove_dir_all(&p)
        } else if p.exists() {
            std::fs::remove_file(&p)
        } else {
            Ok(())
        };
        r.map_err(|e| RunError::io(&p, e))?;
    }
    Ok(())
}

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
    /// The recorded series (de-convolved or interpolated when that is on); none without a
    /// reference, or where the reference is zero over the window ([`metrics::metrics`]).
    #[serde(flatten)]
    pub metrics: Option<Metrics>,
    /// The raw particle values (the nearest particle's; the paper's smoothed field), with
    /// de-convolution or interpolation on, against the same reference.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub smoothed: Option<Metrics>,
}

/// Wall-clock seconds of the run's phases.
#[derive(Clone, Debug, Default, Serialize)]
pub struct WallTimes {
    pub assembly: f64,
    pub critical_step: f64,
    pub stepping: f64,
    pub reference: f64,
    pub outputs: f64,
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

/// The pre-run report: sizes, steps, resolution and the warnings that follow from them.
fn pre_run(
    spec: &SceneSpec,
    particles: &spm_scene::Particles,
    ops: &spm_assembly::RunOperators,
    operator_bytes: usize,
    dt_c: f64,
    dt: f64,
) -> Result<PreRun, RunError> {
    use spm_scene::spec::Variant;
    let m = spec.material()?;
    let f = spec.dominant_frequency();
    let ppw = f.map(|f| m.c_s() / (f * particles.dx()));
    let stencil = dispersion::paper_stencil(
        spec.kernel.kind,
        spec.kernel.h_over_dx,
        &m,
        dispersion::Form::Paper,
    );
    let need = match spec.formulation.variant {
        Variant::Galerkin => None,
        _ => dispersion::ppw_for(&stencil, &m, 0.05),
    };
    let mut warnings = Vec::new();
    if spec.formulation.variant == Variant::Galerkin {
        let (text, lag) =
            dispersion::galerkin_axis_dispersion(&spec.formulation, spec.kernel.h_over_dx);
        // Warn where the lag may pass 5 %: below 4 points per wavelength, below 8 when the
        // lag at 4 exceeds 5 % or is not tabulated.
        let coarse = |p: f64| p < 4.0 || (p < 8.0 && lag.is_none_or(|(_, at4)| 1.0 - at4 > 0.05));
        if let Some(p) = ppw.filter(|&p| coarse(p)) {
            warnings.push(format!(
                "{p:.1} points per S wavelength at the load's dominant frequency; {text}"
            ));
        }
    } else {
        match (ppw, need) {
            (Some(p), Some(n)) if p < n => warnings.push(format!(
                "{p:.1} points per S wavelength at the load's dominant frequency; the interior \
                 operator needs {n:.1} for 5 % phase error (spm dispersion)"
            )),
            (_, None) => warnings.push(format!(
                "the interior operator at h/dx = {} misses 5 % phase error even at 40 points \
                 per wavelength (spm dispersion: its constant term K0/dx^2 makes long waves too \
                 fast)",
                spec.kernel.h_over_dx
            )),
            _ => {}
        }
    }
    if matches!(
        spec.formulation.variant,
        Variant::Paper | Variant::Difference
    ) {
        warnings.push(format!(
            "formulation.variant = {:?}: L is not symmetric and has complex eigenvalues (spm \
             spectrum); without enough filtering its modes grow exponentially",
            format!("{:?}", spec.formulation.variant).to_lowercase()
        ));
        if spec.filter.alpha == 0.0 {
            warnings.push(
                "filter.alpha = 0: nothing damps the growing modes (amplification factor > 1 for \
                 the paper's scheme, docs/spectra)"
                    .into(),
            );
        }
    }
    if spec.kernel.h_over_dx < 1.0 && spec.formulation.variant != Variant::Galerkin {
        // Lattice neighbours strictly inside the support 2h (the kernel vanishes at 2h).
        let r2 = (2.0 * spec.kernel.h_over_dx).powi(2);
        let inside = |o: [i32; 3]| ((o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) as f64) < r2;
        let mut n = 0;
        for i in -2..=2 {
            for j in -2..=2 {
                for k in -2..=2 {
                    n += usize::from((i, j, k) != (0, 0, 0) && inside([i, j, k]));
                }
            }
        }
        warnings.push(format!(
            "kernel.h_over_dx = {} < 1: the support 2h = {:.2} dx holds {n} of a lattice \
             particle's 26 nearest neighbours; the scheme still runs (bounded by its filter), \
             but with a coarser stencil its error grows (docs/stability, case h_0.8_paper)",
            spec.kernel.h_over_dx,
            2.0 * spec.kernel.h_over_dx
        ));
    }
    // The load's time function must be resolved by the step: at least 10 steps per period
    // of the dominant frequency. A smooth operator (large h/dx) allows a step that is not.
    if let Some(f) = f.filter(|&f| dt * f > 0.1) {
        warnings.push(format!(
            "time step dt = {dt:.4e} resolves the load's dominant period 1/f = {:.4e} by {:.1} \
             steps (fewer than 10): the load is under-sampled in time; set time.dt or \
             time.safety smaller",
            1.0 / f,
            1.0 / (f * dt)
        ));
    }
    warnings.extend(spec.notes());
    Ok(PreRun {
        particles: particles.len(),
        nnz: ops.system.nnz(),
        operator_bytes,
        peak_memory_bytes: peak_memory(),
        dt_critical: dt_c,
        dt,
        dominant_frequency: f,
        points_per_s_wavelength: ppw,
        points_per_wavelength_for_5_percent: need,
        warnings,
    })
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
    /// Where the operators came from.
    pub operators: OperatorSource,
    /// The single load case's results (empty with `[[cases]]`).
    pub loads: Vec<forcing::LoadReport>,
    pub receivers: BTreeMap<String, ReceiverSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
    /// How receivers were compared with the reference: the comparison grid's Δs, the error
    /// window and the low-pass frequency (`[reference]` with its defaults resolved).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comparison: Option<spm_scene::spec::Comparison>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergySummary>,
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

fn write_text(path: &Path, text: &str) -> Result<(), RunError> {
    std::fs::write(path, text).map_err(|e| RunError::io(path, e))
}

/// One load case of a run: what it adds, and where its outputs go.
struct CaseRun {
    name: String,
    dir: PathBuf,
    spec: SceneSpec,
    load_reports: Vec<forcing::LoadReport>,
    snapped: Vec<spm_scene::spec::SnappedReceiver>,
    /// One row per receiver: its de-convolution or interpolation (none without).
    receiver_rows: Option<Vec<recorder::ReceiverRow>>,
    rec: recorder::Recorder,
    energy: Option<energy::EnergyLog>,
}

/// A run's checkpoint (`OUT/checkpoint.bin`, the store's checked format with its own magic
/// number): everything needed to continue bit-identically.
#[derive(serde::Serialize, serde::Deserialize)]
struct Checkpoint {
    scene_hash: [u8; 32],
    operator_key: [u8; 32],
    base_dir: PathBuf,
    dt: f64,
    step: u64,
    u_prev: Vec<f64>,
    u: Vec<f64>,
    /// Generalized-α's v and a (empty with central differences).
    v: Vec<f64>,
    a: Vec<f64>,
    recorders: Vec<recorder::RecorderState>,
    energy: Vec<Option<energy::EnergyState>>,
}

/// Before a resume changes any file: every file the checkpoint continues exists and holds at
/// least the bytes it recorded (each is then cut back to that length), and the checkpoint
/// records the scene's cases and receivers. All short or missing files are named at once.
fn check_resume_files(spec: &SceneSpec, out: &Path, ck: &Checkpoint) -> Result<(), RunError> {
    let refuse = |message: String| RunError::Input {
        key: "--resume".into(),
        message,
    };
    let cases = spec.load_cases();
    if ck.recorders.len() != cases.len() {
        return Err(refuse(format!(
            "the checkpoint records {} load case(s), the scene has {}; nothing was changed",
            ck.recorders.len(),
            cases.len()
        )));
    }
    let mut expected = Vec::new();
    for (q, (name, cs)) in cases.iter().enumerate() {
        let dir = if name.is_empty() {
            out.to_path_buf()
        } else {
            out.join(name)
        };
        let names: Vec<String> = cs.receivers.iter().map(|r| r.name.clone()).collect();
        let st = &ck.recorders[q];
        if st.receiver_count() != names.len() {
            return Err(refuse(format!(
                "the checkpoint records {} receiver(s) in {}, the scene has {}; nothing was \
                 changed",
                st.receiver_count(),
                dir.display(),
                names.len()
            )));
        }
        expected.extend(st.files(&dir.join("receivers"), &names));
        if let Some(Some(e)) = ck.energy.get(q) {
            expected.push((dir.join("energy.csv"), e.len()));
        }
    }
    let short: Vec<String> = expected
        .iter()
        .filter_map(|(path, len)| match std::fs::metadata(path) {
            Ok(m) if m.is_file() && m.len() >= *len => None,
            Ok(m) if m.is_file() => Some(format!(
                "{} has {} bytes, fewer than the {len} the checkpoint recorded",
                path.display(),
                m.len()
            )),
            Ok(_) => Some(format!("{} is not a file", path.display())),
            Err(e) => Some(format!("{}: {e}", path.display())),
        })
        .collect();
    if short.is_empty() {
        return Ok(());
    }
    Err(refuse(format!(
        "{}; the run's files no longer match its checkpoint, so nothing was changed (start \
         again without --resume, or restore the files)",
        short.join("; ")
    )))
}

fn scene_hash(spec: &SceneSpec) -> [u8; 32] {
    *blake3::hash(spec.to_toml().as_bytes()).as_bytes()
}

/// The integrator of a scene (`time.integrator`, `time.rho_b`).
pub fn scheme_of(spec: &SceneSpec) -> Scheme {
    match spec.time.integrator {
        spm_scene::spec::IntegratorKind::CentralDifference => Scheme::CentralDifference,
        spm_scene::spec::IntegratorKind::GeneralizedAlpha => Scheme::GeneralizedAlpha {
            rho_b: spec.time.rho_b.unwrap_or(0.0),
        },
    }
}

/// The run's Δt from the critical step of its integrator: `time.dt`, or `time.safety` · Δt_c
/// for `"auto"`; refused above Δt_c (unless `time.allow_unstable`) and when no critical step
/// bounds it (a zero operator). `spm check` asks the same.
pub fn time_step(spec: &SceneSpec, crit: &critical::Critical) -> Result<f64, RunError> {
    let dt = match spec.time.dt {
        DtSpec::Auto(_) => spec.time.safety * crit.dt_critical,
        DtSpec::Fixed(dt) => dt,
    };
    if dt > crit.dt_critical && !spec.time.allow_unstable {
        return Err(RunError::Unstable {
            dt,
            dt_critical: crit.dt_critical,
            lambda: crit.lambda_max_abs,
            integrator: spec.time.integrator.name(),
            omega_crit: scheme_of(spec).critical_omega(),
        });
    }
    if !dt.is_finite() {
        return Err(RunError::Input {
            key: "time.dt".into(),
            message: "the operator is zero, so no critical step bounds Δt; give time.dt".into(),
        });
    }
    Ok(dt)
}

/// The file name of a run's checkpoint.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

fn checkpoint_key(hash: &[u8; 32]) -> spm_store::Key {
    spm_store::Key(*hash)
}

/// Runs a scene; outputs go to `opts.out` (with `[[cases]]`, each case's to `OUT/NAME/`).
/// On divergence the receivers recorded so far and a `summary.json` with
/// `status = "diverged"` are kept, and the error says where it happened. With
/// `opts.resume`, continues the run in `opts.out` from its checkpoint, with the scene saved
/// there.
pub fn run(spec: &SceneSpec, opts: &RunOptions) -> Result<Summary, RunError> {
    spec.validate()?;
    // Everything the scene's files can refuse, before the output directory is touched (a
    // resumed run reads its tables from the checkpoint's directory, below).
    if !opts.resume {
        if let Some(e) = time_function::problems(spec, &opts.base_dir)
            .into_iter()
            .next()
        {
            return Err(e);
        }
    }
    let out = &opts.out;
    std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e))?;
    // A run killed while writing its checkpoint leaves `checkpoint.tmp-PID-N`.
    spm_store::remove_stale_temporaries_in(out);
    let resume: Option<Checkpoint> = if opts.resume {
        let path = out.join(CHECKPOINT_FILE);
        let bytes = std::fs::read(&path).map_err(|e| RunError::io(&path, e))?;
        let hash = scene_hash(spec);
        let (_, ck): (_, Checkpoint) = spm_store::format::decode_as(
            &spm_store::format::CHECKPOINT_MAGIC,
            &bytes,
            &checkpoint_key(&hash),
            u64::MAX,
        )
        .map_err(|e| RunError::Input {
            key: "--resume".into(),
            message: match e {
                spm_store::FormatError::KeyMismatch { .. } => format!(
                    "{} belongs to another scene than {} (the scene was changed since the \
                     checkpoint was written); refusing to resume",
                    path.display(),
                    out.join("scene.toml").display()
                ),
                e => format!("{}: {e}", path.display()),
            },
        })?;
        check_resume_files(spec, out, &ck)?;
        Some(ck)
    } else {
        prepare_output_dir(spec, opts)?;
        write_text(&out.join("scene.toml"), &spec.to_toml())?;
        None
    };
    let base_dir = resume
        .as_ref()
        .map_or(opts.base_dir.clone(), |c| c.base_dir.clone());
    if resume.is_some() {
        if let Some(e) = time_function::problems(spec, &base_dir).into_iter().next() {
            return Err(e);
        }
    }
    let material = spec.material()?;
    let mut wall = WallTimes::default();

    let t0 = Instant::now();
    let (particles, mut ops, source) = obtain_operators(
        spec,
        &opts.store,
        AssemblyParams {
            par: opts.par,
            memory_limit: opts.memory_limit,
        },
        opts.quiet,
    )?;
    wall.assembly = t0.elapsed().as_secs_f64();
    let key = spm_store::key_of(spec)?;
    if let Some(ck) = &resume {
        if ck.operator_key != key.0 {
            return Err(RunError::Input {
                key: "--resume".into(),
                message: format!(
                    "the checkpoint was written with operators of key {}, this scene's key is \
                     {key}; refusing to resume",
                    spm_store::Key(ck.operator_key)
                ),
            });
        }
    }
    let local = LocalContext::new(spec, &particles, &ops, opts.par)?;
    let cases_specs = spec.load_cases();
    let k = cases_specs.len();

    let t1 = Instant::now();
    let scheme = scheme_of(spec);
    let crit =
        critical::critical_step(&ops.system, material.rho, 1e-4, 400, opts.par).for_scheme(scheme);
    wall.critical_step = t1.elapsed().as_secs_f64();
    let dt = time_step(spec, &crit)?;
    if let Some(ck) = &resume {
        if ck.dt.to_bits() != dt.to_bits() {
            return Err(RunError::Input {
                key: "--resume".into(),
                message: format!(
                    "the checkpoint's time step {:e} differs from this run's {dt:e}",
                    ck.dt
                ),
            });
        }
    }
    let plan = plan::Plan::new(spec, particles.len(), dt);
    if let Some(e) = plan.problems(spec, out).into_iter().next() {
        return Err(e);
    }
    let steps = plan.steps;
    let last_row = steps as i64 - 2;

    let mut terms = Vec::with_capacity(k);
    let mut cases: Vec<CaseRun> = Vec::with_capacity(k);
    let mut deconvolution_gain = 0.0f64;
    for (q, (name, cs)) in cases_specs.into_iter().enumerate() {
        let dir = if name.is_empty() {
            out.clone()
        } else {
            out.join(&name)
        };
        let (forcing, load_reports) = forcing::forcing(&cs, &particles, &ops, &local, &base_dir)?;
        let prescribed = match &ops.prescribed {
            None => None,
            Some(points) => {
                let mut t = Vec::new();
                for (j, g) in cs.displacements.iter().enumerate() {
                    let f = time_function::TimeFunction::from_spec(
                        &g.time,
                        &base_dir,
                        &format!("displacements[{j}].time"),
                    )?;
                    t.push((local.eq30_factors(points, g.face), g.displacement, f));
                }
                Some(system::Prescribed {
                    points: points.clone(),
                    terms: t,
                })
            }
        };
        terms.push(system::CaseTerms {
            forcing,
            prescribed,
        });
        let snapped = snap_receivers(&particles, &cs.receivers, cs.deconvolution.method);
        let receiver_rows = match cs.deconvolution.method {
            DeconvolutionMethod::None => None,
            m @ (DeconvolutionMethod::Eq38 | DeconvolutionMethod::VanCittert) => {
                let at: Vec<usize> = snapped.iter().map(|r| r.particle).collect();
                let d = local.iterated_deconvolution_rows(&at, m, cs.deconvolution.iterations);
                let rows: Vec<recorder::ReceiverRow> = at.iter().map(|&a| d.row(a)).collect();
                deconvolution_gain = deconvolution_gain.max(row_gain(&rows));
                Some(rows)
            }
            DeconvolutionMethod::Interpolate => {
                let at: Vec<spm_core::Vec3> = snapped
                    .iter()
                    .map(|r| spm_core::Vec3::from(r.position))
                    .collect();
                let rows = local
                    .interpolation_at(&at)?
                    .into_iter()
                    .map(|row| row.into_iter().map(|(b, w)| (b as usize, [w; 3])).collect());
                Some(rows.collect::<Vec<recorder::ReceiverRow>>())
            }
        };
        std::fs::create_dir_all(&dir).map_err(|e| RunError::io(&dir, e))?;
        let mut rec = recorder::Recorder::new(
            &dir.join("receivers"),
            snapped.clone(),
            receiver_rows.clone(),
            cs.output.record_every,
            last_row,
            dt,
            k,
            q,
            resume.is_none(),
        )?;
        let mut energy = match cs.output.energy_every {
            0 => None,
            every => Some(energy::EnergyLog::new(
                &dir.join("energy.csv"),
                every,
                &ops.weights.volume,
                material.rho,
                resume.is_none(),
                (spec.formulation.variant == spm_scene::spec::Variant::Galerkin
                    && spec.formulation.reciprocal_mass > 0.0)
                    .then(|| {
                        spm_assembly::galerkin::Reciprocal::new(
                            &particles,
                            spec.formulation.reciprocal_mass,
                            &spm_assembly::galerkin::transmitting_points(
                                &particles,
                                &spec.boundary,
                            ),
                        )
                    }),
            )?),
        };
        if let Some(ck) = &resume {
            let st = ck
                .recorders
                .get(q)
                .cloned()
                .ok_or_else(|| RunError::Input {
                    key: "--resume".into(),
                    message: "the checkpoint has fewer load cases than the scene".into(),
                })?;
            rec.restore(&dir.join("receivers"), st)?;
            if let (Some(e), Some(Some(st))) = (energy.as_mut(), ck.energy.get(q)) {
                e.restore(&dir.join("energy.csv"), st.clone())?;
            }
        }
        cases.push(CaseRun {
            name,
            dir,
            spec: cs,
            load_reports,
            snapped,
            receiver_rows,
            rec,
            energy,
        });
    }
    let operator_bytes = ops.bytes()
        + cases
            .iter()
            .flat_map(|c| c.receiver_rows.iter().flatten())
            .map(|row| std::mem::size_of_val(&row[..]))
            .sum::<usize>();
    if !opts.quiet {
        eprintln!(
            "spm run: {} particles ({} boundary), dx = {}, h = {}; L: {} blocks ({:.1} MB of \
             operators); obtained in {:.2} s; {k} load case{}",
            particles.len(),
            particles.boundary.len(),
            particles.dx(),
            ops.h,
            ops.system.nnz_blocks(),
            operator_bytes as f64 / 1e6,
            wall.assembly,
            if k == 1 { "" } else { "s" }
        );
        eprintln!(
            "  critical step {:.4e} of {} (max|eig(L/rho)| = {:.4e} by {} power iterations, \
             Gershgorin bound {:.4e}); dt = {:.4e} ({:.3} dt_c); {} steps to t = {}",
            crit.dt_critical,
            spec.time.integrator.name(),
            crit.lambda_max_abs,
            crit.iterations,
            crit.gershgorin,
            dt,
            dt / crit.dt_critical,
            steps,
            spec.time.duration
        );
        eprintln!(
            "  outputs: about {} ({})",
            plan::bytes(plan.output_bytes()),
            plan.breakdown()
        );
    }

    let mut pre = pre_run(spec, &particles, &ops, operator_bytes, crit.dt_critical, dt)?;
    if deconvolution_gain > DECONVOLUTION_GAIN_WARNING {
        pre.warnings.push(format!(
            "deconvolution.method = \"{}\" ({} sweep{}) at h/dx = {}: a receiver's row of the \
             de-convolution has absolute sum {deconvolution_gain:.1} (eq. (38) divides by the particle's \
             own weight W(0)V, a small part of its Shepard sum), so it amplifies the smoothed \
             field's errors up to that factor; the smoothed series is in \
             receivers/NAME.smoothed.csv",
            spec.deconvolution.method.name(),
            spec.deconvolution.iterations,
            if spec.deconvolution.iterations == 1 {
                ""
            } else {
                "s"
            },
            spec.kernel.h_over_dx
        ));
    }
    if !opts.quiet {
        eprintln!(
            "  resolution: {}; {}",
            match (pre.dominant_frequency, pre.points_per_s_wavelength) {
                (Some(f), Some(p)) => format!("{p:.1} points per S wavelength at f = {f:.3}"),
                _ => "no dominant load frequency".into(),
            },
            if spec.formulation.variant == spm_scene::spec::Variant::Galerkin {
                dispersion::galerkin_axis_dispersion(&spec.formulation, spec.kernel.h_over_dx).0
            } else {
                format!(
                    "5 % phase error needs {}",
                    pre.points_per_wavelength_for_5_percent
                        .map_or("more than 40 points per wavelength".into(), |p| {
                            format!("{p:.1}")
                        })
                )
            }
        );
        for w in &pre.warnings {
            eprintln!("  warning: {w}");
        }
    }
    let (nnz, nnz_blocks) = (ops.system.nnz(), ops.system.nnz_blocks());
    // In another storage or precision the f64 L is not read again (Δt_c is measured): free
    // it, so the run holds L once, as it steps with it.
    let f32 = spec.operators.precision == spm_scene::spec::Precision::F32;
    let storage = spec.operators.storage;
    let stepping = (f32 || storage != spm_core::Storage::Blocks).then(|| {
        let m = spm_core::StepMatrix::build(&ops.system, storage, f32, opts.par);
        ops.system = spm_core::BlockCsr::empty(ops.system.nrows());
        if !opts.quiet {
            eprintln!(
                "  stepping L: {} ({}), {:.1} MB",
                m.describe(),
                m.summary(),
                m.bytes() as f64 / 1e6
            );
        }
        m
    });
    let sys = OperatorSystem::new(&ops, material.rho, &terms, spec.filter.levels, opts.par)
        .with_stepping(stepping);
    let bytes_per_step = {
        let state = 8 * sys.dofs();
        let filter = ops.filter.as_ref().map_or(0, |f| f.bytes() + 2 * state);
        let alpha = if scheme == Scheme::CentralDifference {
            0
        } else {
            4 * state
        };
        sys.system_bytes() + filter + 5 * state + alpha
    };
    let n = sys.dofs();
    let t2 = Instant::now();
    let bar = progress_bar(steps, opts.quiet);
    let mut cd = Integrator::new(scheme, dt, n);
    let (mut state, first) = match resume {
        Some(ck) => {
            let ga = scheme != Scheme::CentralDifference;
            let rates = if ga { n } else { 0 };
            if ck.u.len() != n || ck.u_prev.len() != n || ck.v.len() != rates || ck.a.len() != rates
            {
                return Err(RunError::Input {
                    key: "--resume".into(),
                    message: "the checkpoint's state does not fit the scene".into(),
                });
            }
            let step = ck.step;
            (
                spm_time::State {
                    u_prev: ck.u_prev,
                    u: ck.u,
                    v: ck.v,
                    a: ck.a,
                    t: step as f64 * dt,
                    step,
                },
                step + 1,
            )
        }
        None => {
            let s = cd.start(&sys, vec![0.0; n], &vec![0.0; n]);
            for c in &mut cases {
                c.rec.push(-1, &s.u_prev)?;
            }
            (s, 1)
        }
    };
    let resumed_from_step = (first > 1).then_some(first - 1);
    let snapshot_cases: Vec<snapshots::SnapshotCase<'_>> = cases
        .iter()
        .map(|c| snapshots::SnapshotCase {
            dir: c.dir.clone(),
            loads: &c.spec.loads,
            receivers: &c.snapped,
        })
        .collect();
    let mut snaps = snapshots::Snapshots::new(
        spec,
        &particles,
        &snapshot_cases,
        dt,
        steps.saturating_sub(1),
    )?;
    drop(snapshot_cases);
    if let Some(sn) = snaps.as_mut() {
        sn.after_step(first - 1, &state.u, &state.u_prev)?;
    }
    let mut work = vec![
        0.0;
        if cases.iter().any(|c| c.energy.is_some()) {
            n
        } else {
            0
        }
    ];
    let mut last_checkpoint = Instant::now();
    let mut failure = None;
    for step_no in first..=steps {
        if let Err(StepError::Diverged {
            step, dof, value, ..
        }) = cd.step(&sys, &mut state)
        {
            let unknown = dof / k;
            let a = unknown / 3;
            let x = particles.positions[a];
            failure = Some(RunError::Diverged {
                step,
                t: state.t,
                particle: a,
                component: unknown % 3,
                position: [x.x, x.y, x.z],
                value,
                out: out.clone(),
            });
            break;
        }
        for c in &mut cases {
            c.rec.push(step_no as i64 - 1, &state.u_prev)?;
        }
        if let Some(sn) = snaps.as_mut() {
            sn.after_step(step_no, &state.u, &state.u_prev)?;
        }
        if cases
            .iter()
            .any(|c| c.energy.as_ref().is_some_and(|e| e.due(state.step)))
        {
            // Central differences' energy pairs uⁿ⁺¹ with A uⁿ, generalized-α's A uⁿ⁺¹.
            sys.apply(
                if state.v.is_empty() {
                    &state.u_prev
                } else {
                    &state.u
                },
                &mut work,
            );
            for (q, c) in cases.iter_mut().enumerate() {
                if let Some(e) = c.energy.as_mut() {
                    if e.due(state.step) {
                        e.sample(&work, &state, dt, k, q)?;
                    }
                }
            }
        }
        let o = &spec.output;
        let due = (o.checkpoint_every > 0 && step_no % o.checkpoint_every == 0)
            || (o.checkpoint_minutes > 0.0
                && last_checkpoint.elapsed().as_secs_f64() >= 60.0 * o.checkpoint_minutes);
        let interrupt = opts
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed));
        if (due || interrupt) && step_no < steps {
            let ck = Checkpoint {
                scene_hash: scene_hash(spec),
                operator_key: key.0,
                base_dir: base_dir.clone(),
                dt,
                step: state.step,
                u_prev: state.u_prev.clone(),
                u: state.u.clone(),
                v: state.v.clone(),
                a: state.a.clone(),
                recorders: cases.iter().map(|c| c.rec.state()).collect(),
                energy: cases
                    .iter()
                    .map(|c| c.energy.as_ref().map(|e| e.state()))
                    .collect(),
            };
            let bytes = spm_store::format::encode_as(
                &spm_store::format::CHECKPOINT_MAGIC,
                &checkpoint_key(&ck.scene_hash),
                &ck,
            );
            spm_store::write_atomic(&out.join(CHECKPOINT_FILE), &bytes).map_err(|e| {
                RunError::Input {
                    key: "output.checkpoint_every".into(),
                    message: e.to_string(),
                }
            })?;
            last_checkpoint = Instant::now();
            if interrupt {
                failure = Some(RunError::Interrupted {
                    step: state.step,
                    t: state.t,
                    steps,
                    out: out.clone(),
                });
                break;
            }
        }
        if opts.abort_after_step == Some(step_no) {
            // A simulated crash (tests of checkpoint and resume): no clean-up at all.
            std::process::abort();
        }
        if step_no % 16 == 0 {
            bar.set_position(step_no);
        }
    }
    bar.finish_and_clear();
    wall.stepping = t2.elapsed().as_secs_f64();
    let snapshot_report = snaps.as_mut().map(|s| s.finish()).transpose()?;

    let t3 = Instant::now();
    // One comparison for the scene: its grid follows the highest dominant frequency of all
    // load cases, so every case is compared on the same grid.
    let interrupted = matches!(failure, Some(RunError::Interrupted { .. }));
    // An interrupted run's traces end early: no comparison with the whole reference.
    let comparison = (spec.reference.kind != ReferenceKind::None && !interrupted)
        .then(|| spec.comparison())
        .transpose()?;
    let mut references = Vec::with_capacity(k);
    for c in &cases {
        let dir = c.dir.join("analytic");
        references.push(match (c.spec.reference.kind, &comparison) {
            (ReferenceKind::Lamb, Some(cmp)) => {
                Some(reference::lamb(&c.spec, &c.rec, &dir, cmp.sample_interval)?)
            }
            (ReferenceKind::PlaneWave, Some(cmp)) => Some(reference::plane_wave(
                &c.spec,
                &c.rec,
                &dir,
                cmp.sample_interval,
            )?),
            _ => None,
        });
    }
    wall.reference = t3.elapsed().as_secs_f64();

    let t4 = Instant::now();
    for c in &cases {
        recorder::write_npz(&c.dir.join("receivers.npz"), &c.snapped, &c.rec.series)?;
    }
    let mut case_summaries = BTreeMap::new();
    for (c, reference) in cases.iter().zip(&references) {
        let mut receivers = BTreeMap::new();
        for (r, s) in c.snapped.iter().zip(&c.rec.series) {
            let exact = reference.as_ref().and_then(|x| x.get(&r.name));
            let comp = reference.as_ref().map_or(2, |x| x.component);
            let reflected = reference
                .as_ref()
                .and_then(|x| x.reflected.get(&r.name).copied());
            let measure = |rows: Option<&Vec<recorder::Row>>| match (rows, exact, &comparison) {
                (Some(rows), Some(e), Some(cmp)) => {
                    metrics::metrics(&r.name, rows, e, comp, cmp, reflected)
                }
                _ => Ok(None),
            };
            receivers.insert(
                r.name.clone(),
                ReceiverSummary {
                    particle: r.particle,
                    requested: r.requested,
                    position: r.position,
                    distance: r.distance,
                    component: reference.as_ref().map(|x| ["x", "y", "z"][x.component]),
                    metrics: measure(Some(&s.main))?,
                    smoothed: measure(s.smoothed.as_ref())?,
                },
            );
        }
        if spec.output.plots && failure.is_none() {
            figures::receiver_figures(
                &c.dir,
                &c.rec,
                reference.as_ref(),
                c.spec.deconvolution.method,
            )?;
        }
        case_summaries.insert(
            c.name.clone(),
            CaseSummary {
                loads: c.load_reports.clone(),
                receivers,
                reference: reference.as_ref().map(|r| {
                    match r.kind {
                        "lamb" => "lamb (Pekeris 1955, nu = 1/4, integrated over the patch)",
                        _ => "plane_wave (d'Alembert)",
                    }
                    .to_string()
                }),
                energy: c.energy.as_ref().map(|e| e.summary()),
            },
        );
    }
    wall.outputs = t4.elapsed().as_secs_f64();
    let common = |main: CaseSummary, cases: BTreeMap<String, CaseSummary>| Summary {
        status: match failure {
            None => "completed".into(),
            Some(RunError::Interrupted { .. }) => "interrupted".into(),
            Some(_) => "diverged".into(),
        },
        error: failure.as_ref().map(|e| e.to_string()),
        spm_version: env!("CARGO_PKG_VERSION").into(),
        particles: particles.len(),
        boundary_particles: particles.boundary.len(),
        dx: particles.dx(),
        h: ops.h,
        nnz,
        nnz_blocks,
        operator_bytes,
        precision: spec.operators.precision,
        storage: spec.operators.storage,
        bytes_per_step,
        dt,
        integrator: spec.time.integrator.name(),
        rho_b: spec.time.rho_b,
        dt_critical: crit.dt_critical,
        dt_over_critical: dt / crit.dt_critical,
        critical: crit,
        steps: state.step,
        duration: spec.time.duration,
        load_cases: k,
        pre_run: pre.clone(),
        resumed_from_step,
        snapshots: snapshot_report.clone(),
        wall_seconds: wall.clone(),
        peak_memory_bytes: peak_memory(),
        operators: source.clone(),
        loads: main.loads,
        receivers: main.receivers,
        reference: main.reference,
        comparison,
        energy: main.energy,
        cases,
    };
    let summary = if k == 1 && cases[0].name.is_empty() {
        let main = case_summaries.remove("").expect("the single case");
        common(main, BTreeMap::new())
    } else {
        for c in &cases {
            let s = common(case_summaries[&c.name].clone(), BTreeMap::new());
            let json = serde_json::to_string_pretty(&s).expect("the summary serialises");
            write_text(&c.dir.join("summary.json"), &(json + "\n"))?;
        }
        common(CaseSummary::default(), case_summaries)
    };
    let json = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    write_text(&out.join("summary.json"), &(json + "\n"))?;
    match failure {
        Some(e) => Err(e),
        None => {
            // A completed run needs no checkpoint; a stale one would only invite a resume.
            let _ = std::fs::remove_file(out.join(CHECKPOINT_FILE));
            Ok(summary)
        }
    }
}

fn progress_bar(steps: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(steps),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "  stepping [{bar:40}] {pos}/{len} steps, {per_sec}, eta {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

/// The de-convolution row sum Σ_b |D_ab| (eq. 38 or Van Cittert) above which a run warns: 10, where the de-convolution
/// may multiply the smoothed field's error tenfold. With Shepard weights the row sum is
/// 2/(W(0)V) − 1, for the cubic spline on a regular lattice 2π(h/dx)³ − 1: 5.3 at the
/// paper's h/dx = 1, 9.9 at 1.2, 169 at 3 (measured at the Lamb receivers, 9³: 18.7 at 1.5,
/// 42.9 at 2, 173 at 3).
const DECONVOLUTION_GAIN_WARNING: f64 = 10.0;

/// The largest absolute row sum Σ_b |D_ab| over receiver rows (any component).
fn row_gain(rows: &[recorder::ReceiverRow]) -> f64 {
    rows.iter()
        .map(|row| {
            (0..3)
                .map(|c| row.iter().map(|(_, v)| v[c].abs()).sum::<f64>())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

mod energy;
