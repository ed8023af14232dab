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

pub mod critical;
pub mod figures;
pub mod forcing;
pub mod recorder;
pub mod reference;
pub mod system;
pub mod time_function;

use serde::Serialize;
use spm_assembly::{assemble_run, AssemblyError, AssemblyParams, LocalContext};
use spm_core::Par;
use spm_scene::spec::DeconvolutionMethod;
use spm_scene::spec::{snap_receivers, DtSpec, ReferenceKind, SceneSpec};
use spm_scene::SceneError;
use spm_time::{CentralDifference, SecondOrderSystem, StepError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Δt above the critical step.
    #[error(
        "time.dt = {dt:e} is above the critical step {dt_critical:e} of central differences \
         (2/sqrt(max|eig(L/rho)|), max|eig| = {lambda:e}); use time.dt = \"auto\" or a smaller \
         step, or set time.allow_unstable = true to run it anyway"
    )]
    Unstable {
        dt: f64,
        dt_critical: f64,
        lambda: f64,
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
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        RunError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Whether and how a run uses the operator store.
#[derive(Clone, Debug, Default)]
pub enum StorePolicy {
    /// Assemble, do not store (the library default).
    #[default]
    Off,
    /// Load the scene's entry if it is there and valid; otherwise assemble and save it.
    Use(spm_store::Store),
    /// Assemble and save, replacing any entry.
    Rebuild(spm_store::Store),
}

/// Where a run's operators came from (`summary.json`, `operators`).
#[derive(Clone, Debug, Serialize)]
pub struct OperatorSource {
    /// The operator key (hex of its first 16 bytes).
    pub key: String,
    /// `assembled` (no store), `store` (loaded), `assembled_and_saved` (a miss or a rebuild).
    pub source: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
    /// Seconds to load from the store, or to assemble.
    pub seconds: f64,
    /// Why an existing entry was not used, when it was rebuilt.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rebuilt_because: Option<String>,
}

/// The scene's particles and run operators, from the store or assembled, per `policy`.
pub fn obtain_operators(
    spec: &SceneSpec,
    policy: &StorePolicy,
    params: AssemblyParams,
    quiet: bool,
) -> Result<
    (
        spm_scene::Particles,
        spm_assembly::RunOperators,
        OperatorSource,
    ),
    RunError,
> {
    let key = spm_store::key_of(spec)?;
    let say = |m: String| {
        if !quiet {
            eprintln!("  {m}");
        }
    };
    let assemble = || -> Result<_, RunError> {
        let t = Instant::now();
        let (p, ops) = assemble_run(spec, params)?;
        Ok((p, ops, t.elapsed().as_secs_f64()))
    };
    let (store, rebuild) = match policy {
        StorePolicy::Off => {
            let (p, ops, seconds) = assemble()?;
            return Ok((
                p,
                ops,
                OperatorSource {
                    key: key.short(),
                    source: "assembled".into(),
                    path: None,
                    seconds,
                    rebuilt_because: None,
                },
            ));
        }
        StorePolicy::Use(s) => (s, false),
        StorePolicy::Rebuild(s) => (s, true),
    };
    let mut because = rebuild.then(|| "--rebuild".to_string());
    if !rebuild {
        let particles = spec.particles()?;
        let limit = params
            .memory_limit
            .or_else(spm_assembly::available_memory)
            .unwrap_or(u64::MAX);
        match store.load(&key, particles.len(), limit) {
            Ok(Some((ops, loaded))) => {
                say(format!(
                    "operators: store hit, key {key}, {:.1} MB loaded in {:.3} s from {}",
                    loaded.bytes as f64 / 1e6,
                    loaded.seconds,
                    loaded.path.display()
                ));
                return Ok((
                    particles,
                    ops,
                    OperatorSource {
                        key: key.short(),
                        source: "store".into(),
                        path: Some(loaded.path),
                        seconds: loaded.seconds,
                        rebuilt_because: None,
                    },
                ));
            }
            Ok(None) => say(format!("operators: store miss, key {key}: assembling")),
            Err(e) => {
                say(format!(
                    "operators: store entry unusable ({e}): rebuilding it"
                ));
                because = Some(e.to_string());
            }
        }
    }
    let (p, ops, seconds) = assemble()?;
    let path = store
        .save(&key, spec, &ops, seconds)
        .map_err(|e| RunError::Input {
            key: "store".into(),
            message: e.to_string(),
        })?;
    say(format!("operators: saved key {key} to {}", path.display()));
    Ok((
        p,
        ops,
        OperatorSource {
            key: key.short(),
            source: "assembled_and_saved".into(),
            path: Some(path),
            seconds,
            rebuilt_because: because,
        },
    ))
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
        }
    }
}

/// Error metrics of one recorded series against the reference's velocity (v_z for Lamb's
/// problem, the polarisation component for a plane wave).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Metrics {
    /// ‖v − v^exact‖₂ / ‖v^exact‖₂ over the samples with t ∈ [0, window_end] (6 by default,
    /// the span of the paper's figures).
    pub vz_rel_l2_0_6: f64,
    /// The same over the whole run.
    pub vz_rel_l2_all: f64,
    /// Peak ratio over the whole run: the largest excursion of v with the sign of the exact
    /// solution's largest excursion, over the size of that excursion (1 is right).
    pub vz_peak_ratio: f64,
    /// The time of that numerical peak minus the time of the exact one.
    pub vz_peak_time_error: f64,
    /// Plane waves: max|v| in the window where a reflection from the far face would arrive,
    /// over max|v^exact|; the reflection coefficient of the transmitting face at normal
    /// incidence (with any dispersive tail of the incident pulse in that window).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reflection_coefficient: Option<f64>,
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
    /// The recorded series (de-convolved when de-convolution is on).
    #[serde(flatten)]
    pub metrics: Option<Metrics>,
    /// The raw (smoothed) series, with de-convolution on.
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

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// `completed` or `diverged`.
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
    /// Bytes of all assembled operators.
    pub operator_bytes: usize,
    pub dt: f64,
    pub dt_critical: f64,
    pub dt_over_critical: f64,
    pub critical: critical::Critical,
    pub steps: u64,
    pub duration: f64,
    pub wall_seconds: WallTimes,
    pub peak_memory_bytes: Option<u64>,
    pub loads: Vec<forcing::LoadReport>,
    /// Where the operators came from.
    pub operators: OperatorSource,
    pub receivers: BTreeMap<String, ReceiverSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergySummary>,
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

/// Runs a scene; outputs go to `opts.out`. On divergence the receivers recorded so far and a
/// `summary.json` with `status = "diverged"` are kept, and the error says where it happened.
pub fn run(spec: &SceneSpec, opts: &RunOptions) -> Result<Summary, RunError> {
    spec.validate()?;
    let out = &opts.out;
    std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e))?;
    write_text(&out.join("scene.toml"), &spec.to_toml())?;
    let material = spec.material()?;
    let mut wall = WallTimes::default();

    let t0 = Instant::now();
    let (particles, ops, source) = obtain_operators(
        spec,
        &opts.store,
        AssemblyParams {
            par: opts.par,
            memory_limit: opts.memory_limit,
            ..AssemblyParams::default()
        },
        opts.quiet,
    )?;
    wall.assembly = t0.elapsed().as_secs_f64();
    let local = LocalContext::new(spec, &particles, &ops, opts.par)?;
    let (terms, load_reports) = forcing::forcing(spec, &particles, &ops, &local, &opts.base_dir)?;
    let prescribed = match &ops.prescribed {
        None => None,
        Some(points) => {
            let mut terms = Vec::new();
            for (k, g) in spec.displacements.iter().enumerate() {
                let f = time_function::TimeFunction::from_spec(
                    &g.time,
                    &opts.base_dir,
                    &format!("displacements[{k}].time"),
                )?;
                terms.push((local.eq30_factors(points, g.face), g.displacement, f));
            }
            Some(system::Prescribed {
                points: points.clone(),
                terms,
            })
        }
    };
    let snapped = snap_receivers(&particles, &spec.receivers);
    let deconvolution = match spec.deconvolution.method {
        DeconvolutionMethod::None => None,
        DeconvolutionMethod::Eq38 => {
            Some(local.deconvolution_rows(&snapped.iter().map(|r| r.particle).collect::<Vec<_>>()))
        }
    };

    let t1 = Instant::now();
    let crit = critical::critical_step(&ops.system, material.rho, 1e-4, 400, opts.par);
    wall.critical_step = t1.elapsed().as_secs_f64();
    let dt = match spec.time.dt {
        DtSpec::Auto(_) => spec.time.safety * crit.dt_critical,
        DtSpec::Fixed(dt) => dt,
    };
    if dt > crit.dt_critical && !spec.time.allow_unstable {
        return Err(RunError::Unstable {
            dt,
            dt_critical: crit.dt_critical,
            lambda: crit.lambda_max_abs,
        });
    }
    if !dt.is_finite() {
        return Err(RunError::Input {
            key: "time.dt".into(),
            message: "the operator is zero, so no critical step bounds Δt; give time.dt".into(),
        });
    }
    let last_row = (spec.time.duration / dt).ceil() as i64;
    let steps = last_row as u64 + 2;
    let operator_bytes = ops.bytes() + deconvolution.as_ref().map_or(0, |f| f.bytes());
    if !opts.quiet {
        eprintln!(
            "spm run: {} particles ({} boundary), dx = {}, h = {}; L: {} blocks ({:.1} MB of \
             operators); obtained in {:.2} s",
            particles.len(),
            particles.boundary.len(),
            particles.dx(),
            ops.h,
            ops.system.nnz_blocks(),
            operator_bytes as f64 / 1e6,
            wall.assembly
        );
        eprintln!(
            "  critical step {:.4e} (max|eig(L/rho)| = {:.4e} by {} power iterations, \
             Gershgorin bound {:.4e}); dt = {:.4e} ({:.3} dt_c); {} steps to t = {}",
            crit.dt_critical,
            crit.lambda_max_abs,
            crit.iterations,
            crit.gershgorin,
            dt,
            dt / crit.dt_critical,
            steps,
            spec.time.duration
        );
    }

    let mut rec = recorder::Recorder::new(
        &out.join("receivers"),
        snapped.clone(),
        deconvolution.as_ref(),
        spec.output.record_every,
        last_row,
        dt,
    )?;
    let sys = OperatorSystem::new(
        &ops,
        material.rho,
        &terms,
        spec.filter.levels,
        prescribed.as_ref(),
        opts.par,
    );
    let n = sys.dofs();
    let mut energy = match spec.output.energy_every {
        0 => None,
        every => Some(energy::EnergyLog::new(
            &out.join("energy.csv"),
            every,
            &ops.weights.volume,
            material.rho,
        )?),
    };

    let t2 = Instant::now();
    let bar = progress_bar(steps, opts.quiet);
    let mut cd = CentralDifference::new(dt, n);
    let mut state = cd.start(&sys, vec![0.0; n], &vec![0.0; n]);
    rec.push(-1, &state.u_prev)?;
    let mut failure = None;
    for k in 1..=steps {
        if let Err(StepError::Diverged {
            step, dof, value, ..
        }) = cd.step(&sys, &mut state)
        {
            let a = dof / 3;
            let x = particles.positions[a];
            failure = Some(RunError::Diverged {
                step,
                t: state.t,
                particle: a,
                component: dof % 3,
                position: [x.x, x.y, x.z],
                value,
                out: out.clone(),
            });
            break;
        }
        rec.push(k as i64 - 1, &state.u_prev)?;
        if let Some(e) = energy.as_mut() {
            e.sample(&sys, &state, dt)?;
        }
        if k % 16 == 0 {
            bar.set_position(k);
        }
    }
    bar.finish_and_clear();
    wall.stepping = t2.elapsed().as_secs_f64();

    let t3 = Instant::now();
    let reference = match spec.reference.kind {
        ReferenceKind::None => None,
        ReferenceKind::Lamb => Some(reference::lamb(spec, &rec, &out.join("analytic"))?),
        ReferenceKind::PlaneWave => Some(reference::plane_wave(spec, &rec, &out.join("analytic"))?),
    };
    wall.reference = t3.elapsed().as_secs_f64();

    let t4 = Instant::now();
    let window = spec.reference.window_end.unwrap_or(6.0);
    let mut receivers = BTreeMap::new();
    for (r, s) in snapped.iter().zip(&rec.series) {
        let exact = reference.as_ref().and_then(|x| x.get(&r.name));
        let c = reference.as_ref().map_or(2, |x| x.component);
        let reflected = reference
            .as_ref()
            .and_then(|x| x.reflected.get(&r.name).copied());
        receivers.insert(
            r.name.clone(),
            ReceiverSummary {
                particle: r.particle,
                requested: r.requested,
                position: r.position,
                distance: r.distance,
                component: reference.as_ref().map(|x| ["x", "y", "z"][x.component]),
                metrics: exact.map(|e| metrics(&s.main, e, c, window, reflected)),
                smoothed: match (exact, &s.smoothed) {
                    (Some(e), Some(sm)) => Some(metrics(sm, e, c, window, reflected)),
                    _ => None,
                },
            },
        );
    }
    if spec.output.plots && failure.is_none() {
        figures::receiver_figures(out, &rec, reference.as_ref())?;
    }
    wall.outputs = t4.elapsed().as_secs_f64();
    let summary = Summary {
        status: if failure.is_some() {
            "diverged".into()
        } else {
            "completed".into()
        },
        error: failure.as_ref().map(|e| e.to_string()),
        spm_version: env!("CARGO_PKG_VERSION").into(),
        particles: particles.len(),
        boundary_particles: particles.boundary.len(),
        dx: particles.dx(),
        h: ops.h,
        nnz: ops.system.nnz(),
        nnz_blocks: ops.system.nnz_blocks(),
        operator_bytes,
        dt,
        dt_critical: crit.dt_critical,
        dt_over_critical: dt / crit.dt_critical,
        critical: crit,
        steps: state.step,
        duration: spec.time.duration,
        wall_seconds: wall,
        peak_memory_bytes: peak_memory(),
        loads: load_reports,
        operators: source,
        receivers,
        reference: reference
            .as_ref()
            .map(|_| "lamb (Pekeris 1955, nu = 1/4)".into()),
        energy: energy.map(|e| e.summary()),
    };
    let json = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    write_text(&out.join("summary.json"), &(json + "\n"))?;
    match failure {
        Some(e) => Err(e),
        None => Ok(summary),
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

/// Error metrics of `rows` (t, u, v) against the reference samples `exact` = (t, u_c, v_c)
/// of component `c` at the same times; `reflected` = (arrival, duration) of a reflection
/// from the far face, for plane waves.
pub fn metrics(
    rows: &[recorder::Row],
    exact: &[[f64; 3]],
    c: usize,
    window_end: f64,
    reflected: Option<(f64, f64)>,
) -> Metrics {
    let m = rows.len().min(exact.len());
    let l2 = |upto: f64| {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..m {
            if rows[i][0] <= upto + 1e-12 {
                let d = rows[i][4 + c] - exact[i][2];
                num += d * d;
                den += exact[i][2] * exact[i][2];
            }
        }
        (num / den).sqrt()
    };
    let peak = |v: &mut dyn Iterator<Item = (f64, f64)>| {
        v.fold((0.0f64, 0.0f64), |b, (t, x)| {
            if x.abs() > b.1 {
                (t, x.abs())
            } else {
                b
            }
        })
    };
    // The exact solution's largest excursion and its sign; the numerical peak is the largest
    // excursion of the same sign (like lobes compared with like).
    let (te, pe) = peak(&mut exact[..m].iter().map(|r| (r[0], r[2])));
    let sign = exact[..m]
        .iter()
        .find(|r| r[0] == te)
        .map_or(1.0, |r| r[2].signum());
    let (tn, pn) = rows[..m].iter().map(|r| (r[0], sign * r[4 + c])).fold(
        (0.0f64, f64::NEG_INFINITY),
        |b, x| if x.1 > b.1 { x } else { b },
    );
    let reflection_coefficient = reflected.map(|(arrival, duration)| {
        let (lo, hi) = (arrival - 0.5 * duration, arrival + 1.5 * duration);
        let (_, p) = peak(
            &mut rows[..m]
                .iter()
                .filter(|r| r[0] >= lo && r[0] <= hi)
                .map(|r| (r[0], r[4 + c])),
        );
        p / pe
    });
    Metrics {
        vz_rel_l2_0_6: l2(window_end),
        vz_rel_l2_all: l2(f64::INFINITY),
        vz_peak_ratio: pn / pe,
        vz_peak_time_error: tn - te,
        reflection_coefficient,
    }
}

mod energy;
