//! The load-case part of a scene: loads, body forces, prescribed displacements, receivers,
//! time stepping, outputs and the analytic reference. None of these changes an operator.

use crate::spec::{DeconvolutionMethod, FaceType, SceneSpec};
use crate::{Face, SceneError};
use serde::{Deserialize, Serialize};
use spm_core::Num;

/// A time function f(t), dimensionless; a load is its vector amplitude times f(t).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeFunctionSpec {
    /// The paper's eq. (43) generalised: f rises linearly from 0 at t = 0 to 1 at
    /// `peak_time`, falls to 0 at 2·`peak_time`, 0 after. The paper: `peak_time = 1`.
    Triangle {
        #[serde(default = "one")]
        peak_time: f64,
    },
    /// Ricker wavelet (1 − 2π²f²τ²) e^{−π²f²τ²}, τ = t − `delay`, peak frequency
    /// `frequency`; `delay` defaults to 1.5/`frequency` (f(0) ≈ −1e-8).
    Ricker {
        frequency: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        delay: Option<f64>,
    },
    /// Heaviside step: 0 before `start`, 1 from `start` on (default 0).
    Step {
        #[serde(default)]
        start: f64,
    },
    /// A table `t,f` from a CSV file (path relative to the scene file; a header line is
    /// allowed), interpolated linearly; 0 before the first sample, the last value held after.
    Csv { file: String },
}

fn one() -> f64 {
    1.0
}

impl Default for TimeFunctionSpec {
    fn default() -> Self {
        TimeFunctionSpec::Triangle { peak_time: 1.0 }
    }
}

/// An axis-aligned rectangle on a face, given by its corners `min`, `max` (3-vectors whose
/// coordinate along the face normal equals the face's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LoadSpec {
    /// T(x, t) = `traction` · f(t) on the rectangle `[min, max]` of `face` (force per unit
    /// area, global axes; on `z_min`, T_z > 0 pushes into the medium), sampled by area
    /// overlap so the applied resultant is exact.
    Traction {
        face: Face,
        min: [f64; 3],
        max: [f64; 3],
        traction: [f64; 3],
        #[serde(default)]
        time: TimeFunctionSpec,
    },
}

/// A body force per unit volume `force` · f(t), on the particles inside `[min, max]`
/// (default: the whole box).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyForceSpec {
    pub force: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 3]>,
    #[serde(default = "step_at_zero")]
    pub time: TimeFunctionSpec,
}

fn step_at_zero() -> TimeFunctionSpec {
    TimeFunctionSpec::Step { start: 0.0 }
}

/// A prescribed displacement g(t) = `displacement` · f(t) of a `fixed` face (eq. 30).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisplacementSpec {
    pub face: Face,
    pub displacement: [f64; 3],
    #[serde(default = "step_at_zero")]
    pub time: TimeFunctionSpec,
}

/// One load case of a scene with several (`[[cases]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// File-name safe, unique: the case's outputs go to `OUT/NAME/`.
    pub name: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub body_forces: Vec<BodyForceSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub displacements: Vec<DisplacementSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receivers: Vec<ReceiverSpec>,
}

/// How a receiver position maps to particles. Either way the reference is evaluated at the
/// requested position, so a receiver's error is the error at the point it names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Snap {
    /// The field of the nearest particle (ties in the computed distance: the lowest index;
    /// points equidistant in exact arithmetic are separated by the rounding of the
    /// distances, so the choice between them is deterministic but not the lowest index);
    /// the distance is reported. The default with `deconvolution.method` other than
    /// `interpolate` (the paper's formulation: its de-convolved field lives on particles).
    Nearest,
    /// `deconvolution.method = "interpolate"` only (galerkin's default, and then the
    /// default): the field Σ_I ψ_I(x) u_I at the requested position itself; the raw value
    /// of the nearest particle is the smoothed series.
    Exact,
}

/// A named receiver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReceiverSpec {
    /// File-name safe: letters, digits, `_`, `-`, `.`; unique.
    pub name: String,
    pub position: [f64; 3],
    /// Default: `exact` with `deconvolution.method = "interpolate"`, else `nearest`
    /// ([`ReceiverSpec::snap_with`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snap: Option<Snap>,
}

impl ReceiverSpec {
    /// The receiver's snap under the de-convolution `method`: as given, else `exact` where
    /// the field can be evaluated anywhere (`interpolate`), else `nearest`.
    pub fn snap_with(&self, method: DeconvolutionMethod) -> Snap {
        self.snap.unwrap_or(match method {
            DeconvolutionMethod::Interpolate => Snap::Exact,
            _ => Snap::Nearest,
        })
    }
}

/// The time step: a number, or `"auto"` = `safety` · Δt_c.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum DtSpec {
    Fixed(f64),
    Auto(AutoWord),
}

impl<'de> Deserialize<'de> for DtSpec {
    /// A number or the word `auto`; anything else is refused with what `time.dt` must be
    /// (not serde's "did not match any variant of untagged enum").
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, Unexpected, Visitor};
        struct V;
        impl Visitor<'_> for V {
            type Value = DtSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"auto\" or a time step > 0 in the scene's time unit")
            }
            fn visit_f64<E: Error>(self, x: f64) -> Result<DtSpec, E> {
                Ok(DtSpec::Fixed(x))
            }
            fn visit_i64<E: Error>(self, n: i64) -> Result<DtSpec, E> {
                Ok(DtSpec::Fixed(n as f64))
            }
            fn visit_u64<E: Error>(self, n: u64) -> Result<DtSpec, E> {
                Ok(DtSpec::Fixed(n as f64))
            }
            fn visit_str<E: Error>(self, s: &str) -> Result<DtSpec, E> {
                match s {
                    "auto" => Ok(DtSpec::Auto(AutoWord::Auto)),
                    _ => Err(E::invalid_value(Unexpected::Str(s), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// The word `auto`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AutoWord {
    Auto,
}

impl Default for DtSpec {
    fn default() -> Self {
        DtSpec::Auto(AutoWord::Auto)
    }
}

/// `[time]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSection {
    /// Simulated time; records cover [0, duration]. Default 10: the paper's Figs. 2–5 and
    /// the Rayleigh pulse's passage at the farthest default receiver (r = 2.5) well after
    /// the load ends (t = 2).
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// `"auto"` (default) or a step in the scene's time unit.
    #[serde(default)]
    pub dt: DtSpec,
    /// Δt = safety · Δt_c when `dt = "auto"` (Δt_c of the scene's integrator). Default 0.5
    /// with central differences: the paper's formulation has complex eigenvalues, and with
    /// its filter (α = 0.1) a prototype stayed bounded to t = 200 at 0.5 Δt_c but not near
    /// Δt_c (FORMULATION.md). With generalized-α [`GENERALIZED_ALPHA_SAFETY`].
    #[serde(default = "default_safety")]
    pub safety: f64,
    /// Run even when Δt > Δt_c (to study instability); default false: refused.
    #[serde(default)]
    pub allow_unstable: bool,
    /// The time-stepping scheme; its default is the formulation's
    /// ([`crate::spec::Variant::default_integrator`]).
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// `generalized_alpha` only: the spectral radius ρ_b ∈ [0, 1) at the bifurcation
    /// frequency (0: the most dissipation of the top of the spectrum, filled in when left
    /// out; → 1: none). Refused with `central_difference`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho_b: Option<f64>,
    /// The most steps a run may take (`spm check` and `spm run` refuse more). Default 10⁸,
    /// a guard against a duration in the wrong unit: 10⁸ steps of the default 15³ scene
    /// take about a day on two cores; raise it for longer runs.
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
}

fn default_max_steps() -> u64 {
    100_000_000
}

/// `time.integrator`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Central differences, the paper's eq. (23): second order, non-dissipative,
    /// Δt_c = 2/ω_max.
    #[default]
    CentralDifference,
    /// Explicit generalized-α (Hulbert & Chung 1996): second order, one mat-vec per step,
    /// damps the top of the spectrum by `time.rho_b`; Δt_c = Ω_crit(ρ_b)/ω_max
    /// (1.549/ω_max at ρ_b = 0). Not with the paper's filter (`filter.alpha` must be 0).
    GeneralizedAlpha,
}

impl IntegratorKind {
    /// The scene-file word.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::CentralDifference => "central_difference",
            IntegratorKind::GeneralizedAlpha => "generalized_alpha",
        }
    }
}

fn default_duration() -> f64 {
    10.0
}
fn default_safety() -> f64 {
    0.5
}

/// The default `time.safety` of `generalized_alpha`: 0.65, which puts the top of the
/// spectrum at Ω = ω_max Δt ≈ 1 (0.65 · 1.549 at ρ_b = 0), where ρ_b = 0 damps it by 0.82 per
/// step. On the Lamb scene (galerkin, h/dx 0.65) 0.65 was better than 0.5 at 15³, 22³ and
/// 29³ and no worse than 0.8 / 0.9 but at 15³ (docs/galerkin.md).
pub const GENERALIZED_ALPHA_SAFETY: f64 = 0.65;

impl Default for TimeSection {
    fn default() -> Self {
        Self {
            duration: default_duration(),
            dt: DtSpec::default(),
            safety: default_safety(),
            allow_unstable: false,
            integrator: IntegratorKind::default(),
            rho_b: None,
            max_steps: default_max_steps(),
        }
    }
}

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
        }
    }
}

/// The analytic solution receivers are compared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    /// No comparison.
    #[default]
    None,
    /// Lamb's problem (Pekeris 1955): the scene's single traction load, normal to a free
    /// face, triangle time function, Poisson solid (λ = μ); receivers on that face.
    Lamb,
    /// A plane P or S wave along a column (d'Alembert): the single traction load covers a
    /// whole free face whose four neighbouring faces are symmetry or antisymmetry faces;
    /// triangle or step time function.
    PlaneWave,
}

/// `[reference]`: the analytic solution and how a receiver is compared with it.
///
/// Every error is measured on a fixed grid of times t_k = k Δs (`sample_interval`), the
/// recorded trace resampled there by a natural cubic spline and the reference evaluated
/// there, so that it does not move with the run's own step beyond the step's own error.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSection {
    #[serde(default)]
    pub kind: ReferenceKind,
    /// The error window [0, `window_end`] of `*_rel_l2_0_6` (default 6, the paper's figures).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_end: Option<f64>,
    /// Δs of the comparison grid, one for every load case. Default: 1/400 of the period of
    /// the highest dominant frequency among the loads of all cases
    /// ([`SceneSpec::dominant_frequency`]; the paper's triangle with peak time 1: 0.005, 400
    /// samples over its 2 time units), or `time.duration`/2000 when the loads have none
    /// (steps, tables).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_interval: Option<f64>,
    /// The band-limited misfits low-pass both traces at f_c = c_s / (`lowpass_ppw` · dx)
    /// (dx the largest lattice spacing, c_s the slowest S speed): the frequency whose S
    /// wavelength spans `lowpass_ppw` lattice spacings. Default 6 (a second-order scheme's
    /// phase error there is a few per cent; 2 is the lattice's Nyquist).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lowpass_ppw: Option<f64>,
    /// The low-pass frequency itself, instead of `lowpass_ppw` (the same band on every
    /// lattice, for convergence studies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lowpass_hz: Option<f64>,
}

impl ReferenceSection {
    /// `lowpass_ppw` when `lowpass_hz` is not given.
    pub const DEFAULT_LOWPASS_PPW: f64 = 6.0;
    /// Samples of the comparison grid per period of the dominant frequency.
    pub const SAMPLES_PER_PERIOD: f64 = 400.0;
    /// Samples of the comparison grid over the run when the loads have no dominant frequency.
    pub const SAMPLES_PER_RUN: f64 = 2000.0;
}

impl TimeFunctionSpec {
    fn validate(&self, key: &str) -> Result<(), SceneError> {
        let positive = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SceneError::invalid(
                    format!("{key}.{k}"),
                    v,
                    "a finite number > 0",
                ))
            }
        };
        match self {
            TimeFunctionSpec::Triangle { peak_time } => positive("peak_time", *peak_time),
            TimeFunctionSpec::Ricker { frequency, delay } => {
                positive("frequency", *frequency)?;
                match delay {
                    Some(d) if !d.is_finite() => Err(SceneError::invalid(
                        format!("{key}.delay"),
                        d,
                        "a finite number",
                    )),
                    _ => Ok(()),
                }
            }
            TimeFunctionSpec::Step { start } => {
                if start.is_finite() {
                    Ok(())
                } else {
                    Err(SceneError::invalid(
                        format!("{key}.start"),
                        start,
                        "a finite number",
                    ))
                }
            }
            TimeFunctionSpec::Csv { file } => {
                if file.trim().is_empty() {
                    Err(SceneError::invalid(
                        format!("{key}.file"),
                        "\"\"",
                        "a path to a CSV file with columns t,f",
                    ))
                } else {
                    Ok(())
                }
            }
        }
    }
}

fn finite3(key: &str, v: &[f64; 3]) -> Result<(), SceneError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(SceneError::invalid(
            format!("{key}[{i}]"),
            v[i],
            "a finite number",
        )),
        None => Ok(()),
    }
}

/// The longest receiver or case name: its files (`NAME.smoothed.csv`, `NAME.smoothed.npy`)
/// stay well inside the 255 bytes a file name may have.
pub const MAX_NAME_LEN: usize = 100;

/// What an output name must be, for the messages.
const NAME_RULE: &str =
    "a file-name safe name of at most 100 characters: letters, digits, _, -, . \
                         (not leading)";

fn file_name_safe(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
        && !name.starts_with('.')
}

/// What a run writes at the top of its output directory: a case's directory `OUT/NAME/` must
/// not be one of them (compared case-insensitively, as outputs are copied to file systems
/// that do not tell `Summary.json` from `summary.json`).
pub const RESERVED_CASE_NAMES: [&str; 15] = [
    "summary.json",
    "scene.toml",
    "checkpoint.bin",
    "receivers",
    "analytic",
    "receivers.npz",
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

/// Why receiver name `name` (the `i`-th of `all`) would collide with another output, if it
/// would: `NAME.csv`/`NAME.smoothed.csv` in `receivers/` and `NAME.npy`/`NAME.smoothed.npy`
/// and the time axis `t.npy` in `receivers.npz`, compared case-insensitively.
fn receiver_name_collision(i: usize, all: &[ReceiverSpec]) -> Option<&'static str> {
    let name = all[i].name.to_ascii_lowercase();
    if name == "t" {
        return Some("a name other than t (receivers.npz holds the time axis as t.npy)");
    }
    if name.ends_with(".smoothed") {
        return Some(
            "a name that does not end in .smoothed (NAME.smoothed.csv and NAME.smoothed.npy hold \
             the raw series of receiver NAME)",
        );
    }
    all[..i]
        .iter()
        .any(|o| o.name.eq_ignore_ascii_case(&name))
        .then_some("a name no other receiver has, in upper or lower case")
}

impl SceneSpec {
    /// The load cases: the scene itself when it has no `[[cases]]` (name `""`), else one
    /// scene per case with that case's loads, body forces, displacements and receivers.
    pub fn load_cases(&self) -> Vec<(String, SceneSpec)> {
        if self.cases.is_empty() {
            return vec![(String::new(), self.clone())];
        }
        self.cases
            .iter()
            .map(|c| {
                let mut s = self.clone();
                s.cases.clear();
                s.loads = c.loads.clone();
                s.body_forces = c.body_forces.clone();
                s.displacements = c.displacements.clone();
                s.receivers = c.receivers.clone();
                (c.name.clone(), s)
            })
            .collect()
    }

    /// Every problem of the load-case sections against the geometry (called by
    /// `problems`): of the scene itself when it has no `[[cases]]`, else the layout of the
    /// cases (names, nothing at the top level) and every problem of each case, its keys
    /// prefixed with `cases[i].` (or suffixed with `(in case cases[i])` for settings of the
    /// scene that a case's entries make invalid).
    pub(crate) fn case_problems(&self) -> Vec<SceneError> {
        if self.cases.is_empty() {
            return self.one_case_problems();
        }
        if !(self.loads.is_empty()
            && self.body_forces.is_empty()
            && self.displacements.is_empty()
            && self.receivers.is_empty())
        {
            return vec![SceneError::invalid(
                "cases",
                format!("{} cases", self.cases.len()),
                "loads, body_forces, displacements and receivers either at the top level or \
                 in every [[cases]] entry, not both",
            )];
        }
        let mut problems = Vec::new();
        for (i, c) in self.cases.iter().enumerate() {
            if !file_name_safe(&c.name) {
                problems.push(SceneError::invalid(
                    format!("cases[{i}].name"),
                    format!("{:?}", c.name),
                    NAME_RULE,
                ));
            } else if RESERVED_CASE_NAMES
                .iter()
                .any(|r| r.eq_ignore_ascii_case(&c.name))
            {
                problems.push(SceneError::invalid(
                    format!("cases[{i}].name"),
                    &c.name,
                    format!(
                        "a name other than the run's own outputs ({}), in upper or lower case",
                        RESERVED_CASE_NAMES.join(", ")
                    ),
                ));
            } else if self.cases[..i]
                .iter()
                .any(|o| o.name.eq_ignore_ascii_case(&c.name))
            {
                problems.push(SceneError::invalid(
                    format!("cases[{i}].name"),
                    &c.name,
                    "a name no other case has, in upper or lower case",
                ));
            }
        }
        // Problems of the scene's own settings (time, output, reference) that several cases
        // share are reported once, with the cases they occur in.
        let mut shared: Vec<(SceneError, Vec<usize>)> = Vec::new();
        for (i, (_, s)) in self.load_cases().into_iter().enumerate() {
            for e in s.one_case_problems() {
                match e {
                    SceneError::Invalid {
                        key,
                        value,
                        expected,
                    } if ["loads", "receivers", "body_forces", "displacements"]
                        .iter()
                        .any(|k| key.starts_with(k)) =>
                    {
                        problems.push(SceneError::Invalid {
                            key: format!("cases[{i}].{key}"),
                            value,
                            expected,
                        })
                    }
                    e => match shared.iter_mut().find(|(o, _)| *o == e) {
                        Some((_, in_cases)) => in_cases.push(i),
                        None => shared.push((e, vec![i])),
                    },
                }
            }
        }
        let n_cases = self.cases.len();
        for (e, in_cases) in shared {
            problems.push(match e {
                SceneError::Invalid {
                    key,
                    value,
                    expected,
                } if in_cases.len() < n_cases => SceneError::Invalid {
                    key: format!(
                        "{key} (in case {})",
                        in_cases
                            .iter()
                            .map(|i| format!("cases[{i}]"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    value,
                    expected,
                },
                e => e,
            });
        }
        problems
    }

    /// Every problem of one load case: each load, body force, displacement and receiver on
    /// its own, then the time, output and reference settings (first problem of those).
    pub(crate) fn one_case_problems(&self) -> Vec<SceneError> {
        let mut problems: Vec<SceneError> = Vec::new();
        let first = (|| -> Result<_, SceneError> {
            let domain = self.domain()?;
            let tol = 1e-9 * domain.size().norm();
            let planes = crate::symmetry::planes(&domain, &self.boundary)?;
            if !planes.is_empty() && !self.displacements.is_empty() {
                return Err(SceneError::invalid(
                    "displacements",
                    format!("{} entries", self.displacements.len()),
                    "no prescribed displacement in a scene with symmetry planes (not supported \
                     yet: fixed faces there are fixed at zero)",
                ));
            }
            Ok((domain, tol))
        })();
        let (domain, tol) = match first {
            Ok(v) => v,
            Err(e) => return vec![e],
        };
        for (i, l) in self.loads.iter().enumerate() {
            let r = (|| -> Result<(), SceneError> {
                let LoadSpec::Traction {
                    face,
                    min,
                    max,
                    traction,
                    time,
                } = l;
                let key = format!("loads[{i}]");
                finite3(&format!("{key}.min"), min)?;
                finite3(&format!("{key}.max"), max)?;
                finite3(&format!("{key}.traction"), traction)?;
                time.validate(&format!("{key}.time"))?;
                let k = face.axis();
                let c = domain.face_coordinate(*face);
                for (name, p) in [("min", min), ("max", max)] {
                    if (p[k] - c).abs() > tol {
                        return Err(SceneError::invalid(
                            format!("{key}.{name}[{k}]"),
                            p[k],
                            format!(
                                "{}: the corners of a load lie on the face {}, the plane \
                                 x{} = {}",
                                Num(c),
                                face.name(),
                                k + 1,
                                Num(c)
                            ),
                        ));
                    }
                }
                for a in (0..3).filter(|&a| a != k) {
                    if !(max[a] > min[a]) {
                        return Err(SceneError::invalid(
                            format!("{key}.max[{a}]"),
                            max[a],
                            format!("a number > {key}.min[{a}] = {}", Num(min[a])),
                        ));
                    }
                    if max[a] <= domain.min[a] || min[a] >= domain.max[a] {
                        return Err(SceneError::invalid(
                            key.to_string(),
                            format!("[{}, {}] along x{}", Num(min[a]), Num(max[a]), a + 1),
                            format!(
                                "a rectangle overlapping the face, whose x{} range is [{}, {}]",
                                a + 1,
                                Num(domain.min[a]),
                                Num(domain.max[a])
                            ),
                        ));
                    }
                }
                if self.boundary.of(*face) != FaceType::Free {
                    return Err(SceneError::invalid(
                        format!("{key}.face"),
                        face.name(),
                        format!(
                            "a free face (boundary.{} is {:?}); tractions act on free faces",
                            face.name(),
                            self.boundary.of(*face)
                        ),
                    ));
                }
                Ok(())
            })();
            problems.extend(r.err());
        }
        for (i, b) in self.body_forces.iter().enumerate() {
            let r = (|| -> Result<(), SceneError> {
                let key = format!("body_forces[{i}]");
                finite3(&format!("{key}.force"), &b.force)?;
                for (name, p) in [("min", &b.min), ("max", &b.max)] {
                    if let Some(p) = p {
                        finite3(&format!("{key}.{name}"), p)?;
                    }
                }
                b.time.validate(&format!("{key}.time"))?;
                Ok(())
            })();
            problems.extend(r.err());
        }
        for (i, d) in self.displacements.iter().enumerate() {
            let r = (|| -> Result<(), SceneError> {
                let key = format!("displacements[{i}]");
                finite3(&format!("{key}.displacement"), &d.displacement)?;
                d.time.validate(&format!("{key}.time"))?;
                if self.boundary.of(d.face) != FaceType::Fixed {
                    return Err(SceneError::invalid(
                        format!("{key}.face"),
                        d.face.name(),
                        format!("a fixed face (boundary.{} is not fixed)", d.face.name()),
                    ));
                }
                if self.displacements[..i].iter().any(|e| e.face == d.face) {
                    return Err(SceneError::invalid(
                        format!("{key}.face"),
                        d.face.name(),
                        "one displacement per face",
                    ));
                }
                Ok(())
            })();
            problems.extend(r.err());
        }
        problems.extend(self.edge_problems());
        for (i, r) in self.receivers.iter().enumerate() {
            let r = (|| -> Result<(), SceneError> {
                let key = format!("receivers[{i}]");
                if !file_name_safe(&r.name) {
                    return Err(SceneError::invalid(
                        format!("{key}.name"),
                        format!("{:?}", r.name),
                        NAME_RULE,
                    ));
                }
                if let Some(expected) = receiver_name_collision(i, &self.receivers) {
                    return Err(SceneError::invalid(
                        format!("{key}.name"),
                        &r.name,
                        expected,
                    ));
                }
                finite3(&format!("{key}.position"), &r.position)?;
                let method = self.deconvolution.method;
                if r.snap == Some(Snap::Exact) && method != DeconvolutionMethod::Interpolate {
                    return Err(SceneError::invalid(
                        format!("{key}.snap"),
                        "exact",
                        format!(
                            "\"nearest\" or no value with deconvolution.method = \"{}\" (the \
                             field at any point is the interpolation of galerkin, \
                             deconvolution.method = \"interpolate\")",
                            method.name()
                        ),
                    ));
                }
                for a in 0..3 {
                    let x = r.position[a];
                    if x < domain.min[a] - tol || x > domain.max[a] + tol {
                        return Err(SceneError::invalid(
                            format!("{key}.position[{a}]"),
                            x,
                            format!(
                                "a coordinate inside the box, [{}, {}]",
                                Num(domain.min[a]),
                                Num(domain.max[a])
                            ),
                        ));
                    }
                }
                Ok(())
            })();
            problems.extend(r.err());
        }
        let rest = (|| -> Result<(), SceneError> {
            let t = &self.time;
            if !(t.duration.is_finite() && t.duration > 0.0) {
                return Err(SceneError::invalid(
                    "time.duration",
                    t.duration,
                    "a finite number > 0",
                ));
            }
            if let DtSpec::Fixed(dt) = t.dt {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(SceneError::invalid(
                        "time.dt",
                        dt,
                        "\"auto\" or a finite number > 0",
                    ));
                }
            }
            if !(t.safety.is_finite() && t.safety > 0.0) {
                return Err(SceneError::invalid(
                    "time.safety",
                    t.safety,
                    "a finite number > 0 (fraction of the critical step)",
                ));
            }
            if t.safety > 1.0 && !t.allow_unstable && matches!(t.dt, DtSpec::Auto(_)) {
                return Err(SceneError::invalid(
                    "time.safety",
                    t.safety,
                    "a number in (0, 1]: time.dt = \"auto\" is safety · Δt_c, above the critical \
                     step it diverges (set time.allow_unstable = true to study the divergence)",
                ));
            }
            match (t.integrator, t.rho_b) {
                (IntegratorKind::CentralDifference, Some(r)) => {
                    return Err(SceneError::invalid(
                        "time.rho_b",
                        r,
                        "no value with time.integrator = \"central_difference\" (ρ_b is the \
                         dissipation of \"generalized_alpha\"; central differences have none)",
                    ));
                }
                (IntegratorKind::GeneralizedAlpha, Some(r)) if !(0.0..1.0).contains(&r) => {
                    return Err(SceneError::invalid(
                        "time.rho_b",
                        r,
                        "a number in [0, 1) (at 1, α_m = 1/2 leaves a root -1 of the \
                         amplification at every frequency, which a dashpot turns into growth; \
                         use time.integrator = \"central_difference\" for no dissipation)",
                    ));
                }
                _ => {}
            }
            // (An α outside [0, 1] is reported by the filter's own check.)
            let alpha = self.filter.alpha;
            if t.integrator == IntegratorKind::GeneralizedAlpha
                && alpha != 0.0
                && (0.0..=1.0).contains(&alpha)
            {
                return Err(SceneError::invalid(
                    "filter.alpha",
                    self.filter.alpha,
                    "0 with time.integrator = \"generalized_alpha\" (the paper's filter, eq. 35, \
                     smooths the displacement levels of central differences; generalized-α \
                     damps the top of the spectrum itself, by time.rho_b)",
                ));
            }
            let m = self.output.checkpoint_minutes;
            if !(m.is_finite() && m >= 0.0) {
                return Err(SceneError::invalid(
                    "output.checkpoint_minutes",
                    m,
                    "a finite number >= 0 (0: no timed checkpoints)",
                ));
            }
            for (i, &st) in self.output.snapshot_times.iter().enumerate() {
                if !(st.is_finite() && st >= 0.0 && st <= t.duration) {
                    return Err(SceneError::invalid(
                        format!("output.snapshot_times[{i}]"),
                        st,
                        format!("a time in [0, time.duration = {}]", Num(t.duration)),
                    ));
                }
            }
            for (i, f) in self.output.snapshot_fields.iter().enumerate() {
                if !SNAPSHOT_FIELDS.contains(&f.as_str()) {
                    return Err(SceneError::invalid(
                        format!("output.snapshot_fields[{i}]"),
                        f,
                        "one of \"u\", \"v\", \"speed\"",
                    ));
                }
            }
            if self.output.record_every == 0 {
                return Err(SceneError::invalid(
                    "output.record_every",
                    0,
                    "an integer >= 1",
                ));
            }
            self.reference_problem()?;
            if self.reference.kind == ReferenceKind::Lamb {
                self.lamb_reference()?;
            }
            if self.reference.kind == ReferenceKind::PlaneWave {
                let Some(LoadSpec::Traction { face, .. }) = self.loads.first() else {
                    return Err(SceneError::invalid(
                        "loads",
                        "none",
                        "reference.kind = \"plane_wave\" needs one traction load",
                    ));
                };
                for f in Face::ALL {
                    if f.axis() != face.axis()
                        && !matches!(
                            self.boundary.of(f),
                            FaceType::Symmetry | FaceType::Antisymmetry
                        )
                    {
                        return Err(SceneError::invalid(
                            format!("boundary.{}", f.name()),
                            format!("{:?}", self.boundary.of(f)).to_lowercase(),
                            "symmetry or antisymmetry: a plane-wave reference needs a column \
                             whose side faces are mirror faces",
                        ));
                    }
                }
            }
            Ok(())
        })();
        problems.extend(rest.err());
        problems
    }

    /// Boundary types that contradict each other on an edge two faces share: two `fixed`
    /// faces whose prescribed displacements differ (a face without a `[[displacements]]`
    /// entry is fixed at zero). Their edge's particles cannot take both values; eq. (30)
    /// would give them a blend of the two that neither face asked for. The other pairs are
    /// compatible: a mirror face next to a fixed (zero), transmitting or free face holds
    /// both conditions (the images of a fixed or transmitting face are fixed or
    /// transmitting), and the precedence of [`crate::spec::BoundarySection`] decides only
    /// which constraint an edge particle is assembled with. (A prescribed displacement
    /// with a mirror face anywhere is refused on its own.)
    fn edge_problems(&self) -> Vec<SceneError> {
        let mut problems = Vec::new();
        let entry = |f: Face| self.displacements.iter().position(|d| d.face == f);
        let is_zero = |i: Option<usize>| {
            i.is_none_or(|i| self.displacements[i].displacement.iter().all(|&x| x == 0.0))
        };
        for (n, &f) in Face::ALL.iter().enumerate() {
            for &g in &Face::ALL[n + 1..] {
                if f.axis() == g.axis()
                    || self.boundary.of(f) != FaceType::Fixed
                    || self.boundary.of(g) != FaceType::Fixed
                {
                    continue;
                }
                let (df, dg) = (entry(f), entry(g));
                let equal = |(a, b): (usize, usize)| {
                    let (a, b) = (&self.displacements[a], &self.displacements[b]);
                    a.displacement == b.displacement && a.time == b.time
                };
                if (is_zero(df) && is_zero(dg)) || df.zip(dg).is_some_and(equal) {
                    continue;
                }
                let describe = |face: Face, d: Option<usize>| match d {
                    Some(i) => format!(
                        "boundary.{} by displacements[{i}] = {:?}",
                        face.name(),
                        self.displacements[i].displacement
                    ),
                    None => format!("boundary.{} at zero", face.name()),
                };
                // The later entry: the one that disagrees with what came before.
                let i = df.max(dg).expect("one face has an entry");
                problems.push(SceneError::invalid(
                    format!("displacements[{i}].face"),
                    self.displacements[i].face.name(),
                    format!(
                        "a prescribed displacement that agrees with the fixed face it shares an \
                         edge with: {} and {} meet there (give both the same displacement and \
                         time function, or make one free or transmitting)",
                        describe(f, df),
                        describe(g, dg)
                    ),
                ));
            }
        }
        problems
    }

    /// What a valid scene does that its author may not expect, for `spm check` and `spm run`
    /// to print (not refused): a traction load whose patch reaches the edge of a `fixed`
    /// face loads the edge's prescribed particles, whose displacement the load cannot move,
    /// so that part of the resultant is not applied.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        let (Ok(domain), Ok((_, spacing, _))) = (self.domain(), self.lattice_geometry()) else {
            return notes;
        };
        for (case, (name, s)) in self.load_cases().into_iter().enumerate() {
            let prefix = if name.is_empty() {
                String::new()
            } else {
                format!("cases[{case}].")
            };
            for (i, l) in s.loads.iter().enumerate() {
                let LoadSpec::Traction { face, min, max, .. } = l;
                let k = face.axis();
                // The patch clipped to the face.
                let lo: [f64; 3] = std::array::from_fn(|a| min[a].max(domain.min[a]));
                let hi: [f64; 3] = std::array::from_fn(|a| max[a].min(domain.max[a]));
                let area = |lo: &[f64; 3], hi: &[f64; 3]| -> f64 {
                    (0..3)
                        .filter(|&a| a != k)
                        .map(|a| (hi[a] - lo[a]).max(0.0))
                        .product()
                };
                let total = area(&lo, &hi);
                if !(total > 0.0) {
                    continue;
                }
                for g in Face::ALL {
                    let a = g.axis();
                    if a == k || self.boundary.of(g) != FaceType::Fixed {
                        continue;
                    }
                    // The edge particles' share of the face: within dx_a / 2 of g.
                    let c = domain.face_coordinate(g);
                    let (mut slo, mut shi) = (lo, hi);
                    if g.is_max() {
                        slo[a] = slo[a].max(c - 0.5 * spacing[a]);
                    } else {
                        shi[a] = shi[a].min(c + 0.5 * spacing[a]);
                    }
                    let lost = area(&slo, &shi);
                    if lost > 0.0 {
                        notes.push(format!(
                            "{prefix}loads[{i}]: its patch reaches the edge with the fixed face \
                             {} (boundary.{} = \"fixed\"); about {:.1} % of its area lies on \
                             that edge's prescribed particles, so the load does not act there (summary.json: \
                             loads[{i}].resultant_on_prescribed, what the traction operator \
                             puts on them)",
                            g.name(),
                            g.name(),
                            100.0 * lost / total,
                        ));
                    }
                }
            }
        }
        notes
    }

    /// The dominant frequency of the loads of every load case: the highest among their
    /// triangles (1/(2 t₁)) and Rickers (the peak frequency); steps and tables have none.
    pub fn dominant_frequency(&self) -> Option<f64> {
        self.load_cases()
            .iter()
            .flat_map(|(_, c)| c.loads.clone())
            .filter_map(|l| {
                let LoadSpec::Traction { time, .. } = l;
                match time {
                    TimeFunctionSpec::Triangle { peak_time } => Some(0.5 / peak_time),
                    TimeFunctionSpec::Ricker { frequency, .. } => Some(frequency),
                    _ => None,
                }
            })
            .fold(None, |m: Option<f64>, f| Some(m.map_or(f, |m| m.max(f))))
    }

    /// How receivers are compared with the reference, the defaults of `[reference]` resolved
    /// ([`ReferenceSection`]).
    pub fn comparison(&self) -> Result<Comparison, SceneError> {
        let r = &self.reference;
        let (_, _, dx) = self.lattice_geometry()?;
        let c_s = self.material()?.c_s();
        let sample_interval = r.sample_interval.unwrap_or_else(|| {
            self.dominant_frequency().map_or(
                self.time.duration / ReferenceSection::SAMPLES_PER_RUN,
                |f| 1.0 / (ReferenceSection::SAMPLES_PER_PERIOD * f),
            )
        });
        let ppw = r
            .lowpass_ppw
            .unwrap_or(ReferenceSection::DEFAULT_LOWPASS_PPW);
        Ok(Comparison {
            sample_interval,
            window_end: r.window_end.unwrap_or(6.0),
            lowpass_hz: r.lowpass_hz.unwrap_or(c_s / (ppw * dx)),
            lowpass_ppw: r.lowpass_hz.is_none().then_some(ppw),
        })
    }

    /// The first problem of `[reference]`'s comparison settings.
    fn reference_problem(&self) -> Result<(), SceneError> {
        let r = &self.reference;
        let given = [
            ("window_end", r.window_end),
            ("sample_interval", r.sample_interval),
            ("lowpass_ppw", r.lowpass_ppw),
            ("lowpass_hz", r.lowpass_hz),
        ];
        for (key, v) in given {
            match v {
                Some(v) if !(v.is_finite() && v > 0.0) => {
                    return Err(SceneError::invalid(
                        format!("reference.{key}"),
                        v,
                        "a finite number > 0",
                    ))
                }
                Some(v) if r.kind == ReferenceKind::None && key != "window_end" => {
                    return Err(SceneError::invalid(
                        format!("reference.{key}"),
                        v,
                        "no value with reference.kind = \"none\" (nothing is compared)",
                    ))
                }
                _ => {}
            }
        }
        if let (Some(_), Some(hz)) = (r.lowpass_ppw, r.lowpass_hz) {
            return Err(SceneError::invalid(
                "reference.lowpass_hz",
                hz,
                "no value when reference.lowpass_ppw is given (one sets the other)",
            ));
        }
        if r.kind == ReferenceKind::None {
            return Ok(());
        }
        let c = self.comparison()?;
        if c.sample_interval > self.time.duration / 10.0 {
            return Err(SceneError::invalid(
                "reference.sample_interval",
                c.sample_interval,
                format!(
                    "at most time.duration / 10 = {} (at least ten samples)",
                    Num(self.time.duration / 10.0)
                ),
            ));
        }
        let nyquist = 0.5 / c.sample_interval;
        if c.lowpass_hz >= nyquist {
            let grid = format!(
                "the comparison grid's Nyquist frequency {} = 1/(2 reference.sample_interval)",
                Num(nyquist)
            );
            return Err(match (r.lowpass_hz, c.lowpass_ppw) {
                (None, Some(ppw)) => SceneError::invalid(
                    "reference.lowpass_ppw",
                    ppw,
                    format!(
                        "a number of points per S wavelength whose low-pass frequency \
                         c_s/(lowpass_ppw dx) (here {}) is below {grid}",
                        Num(c.lowpass_hz)
                    ),
                ),
                _ => SceneError::invalid(
                    "reference.lowpass_hz",
                    c.lowpass_hz,
                    format!("a low-pass frequency below {grid}"),
                ),
            });
        }
        Ok(())
    }

    /// The single traction load of a `lamb` reference, checked: normal to its free face,
    /// triangle in time, Poisson solid (λ = μ), every receiver on that face.
    pub fn lamb_reference(&self) -> Result<LambCase, SceneError> {
        const WHAT: &str =
            "(reference.kind = \"lamb\" compares with Pekeris' solution, which assumes it)";
        let [LoadSpec::Traction {
            face,
            min,
            max,
            traction,
            time,
        }] = &self.loads[..]
        else {
            return Err(SceneError::invalid(
                "loads",
                format!("{} loads", self.loads.len()),
                format!("exactly one traction load {WHAT}"),
            ));
        };
        let k = face.axis();
        if (0..3).any(|a| a != k && traction[a] != 0.0) {
            return Err(SceneError::invalid(
                "loads[0].traction",
                format!("{traction:?}"),
                format!("a traction normal to the face {WHAT}"),
            ));
        }
        let TimeFunctionSpec::Triangle { peak_time } = time else {
            return Err(SceneError::invalid(
                "loads[0].time.type",
                match time {
                    TimeFunctionSpec::Triangle { .. } => "triangle",
                    TimeFunctionSpec::Ricker { .. } => "ricker",
                    TimeFunctionSpec::Step { .. } => "step",
                    TimeFunctionSpec::Csv { .. } => "csv",
                },
                format!("a triangle time function {WHAT}"),
            ));
        };
        let m = self.material()?;
        if (m.lambda - m.mu).abs() > 1e-12 * m.mu {
            return Err(SceneError::invalid(
                "material",
                format!("lambda = {}, mu = {}", Num(m.lambda), Num(m.mu)),
                format!("a Poisson solid, lambda = mu (nu = 1/4) {WHAT}"),
            ));
        }
        let domain = self.domain()?;
        let c = domain.face_coordinate(*face);
        let tol = 1e-9 * domain.size().norm();
        for (i, r) in self.receivers.iter().enumerate() {
            if (r.position[k] - c).abs() > tol {
                return Err(SceneError::invalid(
                    format!("receivers[{i}].position[{k}]"),
                    r.position[k],
                    format!(
                        "a receiver on the loaded face, x{} = {} {WHAT}",
                        k + 1,
                        Num(c)
                    ),
                ));
            }
        }
        // Inward normal component: positive pushes into the medium.
        let inward = if face.is_max() { -1.0 } else { 1.0 };
        Ok(LambCase {
            face: *face,
            min: *min,
            max: *max,
            amplitude: inward * traction[k],
            peak_time: *peak_time,
        })
    }
}

/// How receivers are compared with the reference: `[reference]` with its defaults resolved.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// Δs of the grid t_k = k Δs the traces are compared on.
    pub sample_interval: f64,
    /// The end of the `*_0_6` window.
    pub window_end: f64,
    /// The cutoff of the band-limited misfits.
    pub lowpass_hz: f64,
    /// The points per S wavelength it was derived from (`None` when `lowpass_hz` was given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lowpass_ppw: Option<f64>,
}

/// The load of a Lamb reference: a rectangle on `face`, inward normal traction `amplitude`
/// times the triangle of `peak_time`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LambCase {
    pub face: Face,
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub amplitude: f64,
    pub peak_time: f64,
}

/// A receiver snapped to a particle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SnappedReceiver {
    pub name: String,
    /// The position asked for.
    pub requested: [f64; 3],
    /// The particle it records.
    pub particle: usize,
    /// That particle's position.
    pub position: [f64; 3],
    /// |position − requested|.
    pub distance: f64,
}

/// Snaps each receiver to its nearest particle (ties: the lowest index, so the choice is
/// deterministic); with [`Snap::Exact`] (under `method`, [`ReceiverSpec::snap_with`]) the
/// recorded position is the requested one.
pub fn snap_receivers(
    p: &crate::Particles,
    receivers: &[ReceiverSpec],
    method: DeconvolutionMethod,
) -> Vec<SnappedReceiver> {
    receivers
        .iter()
        .map(|r| {
            let x = spm_core::Vec3::from(r.position);
            let (particle, d2) = p
                .positions
                .iter()
                .enumerate()
                .map(|(a, y)| (a, (y - x).norm_squared()))
                .fold((usize::MAX, f64::INFINITY), |best, c| {
                    if c.1 < best.1 {
                        c
                    } else {
                        best
                    }
                });
            let exact = r.snap_with(method) == Snap::Exact;
            let y = if exact { x } else { p.positions[particle] };
            let d2 = if exact { 0.0 } else { d2 };
            SnappedReceiver {
                name: r.name.clone(),
                requested: r.position,
                particle,
                position: [y.x, y.y, y.z],
                distance: d2.sqrt(),
            }
        })
        .collect()
}
