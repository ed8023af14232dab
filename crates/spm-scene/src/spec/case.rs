//! The load-case part of a scene: loads, body forces, prescribed displacements, receivers,
//! time stepping, outputs and the analytic reference. None of these changes an operator.

use crate::spec::{DeconvolutionMethod, SceneSpec};
use crate::{Face, SceneError};
use serde::{Deserialize, Serialize};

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

/// The longest receiver or case name: its files (`NAME.smoothed.csv`, `NAME.smoothed.npy`)
/// stay well inside the 255 bytes a file name may have.
pub const MAX_NAME_LEN: usize = 100;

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
