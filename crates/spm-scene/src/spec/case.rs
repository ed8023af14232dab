//! A load case: loads, body forces, prescribed displacements and receivers (`[[loads]]`, …,
//! or each `[[cases]]` entry). None of these changes an operator.

use super::formulation::DeconvolutionMethod;
use crate::geometry::{Face, Particles};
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
    /// SW4's `Gaussian` (SW4 user guide, "time functions"): ω/√(2π) e^{−ω²(t−t₀)²/2}, with
    /// ω = `frequency` (rad/s, SW4's `freq`) and t₀ = `delay` (default 6/ω, where f is
    /// 1.5e-8 of its peak). Its integral over t is 1 (its integral, a smooth step, is
    /// SW4's `GaussianInt`; `brune` or a table give step-like sources).
    Gaussian {
        frequency: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        delay: Option<f64>,
    },
    /// SW4's `Brune`: 1 − (1 + ωτ) e^{−ωτ} for τ = t − t₀ ≥ 0, 0 before; ω = `frequency`
    /// (rad/s), t₀ = `delay` (default 0). A smooth step from 0 to 1 (the moment history of
    /// LOH.1 with ω = 1/T, T = 0.1 s).
    Brune {
        frequency: f64,
        #[serde(default)]
        delay: f64,
    },
    /// The time derivative f′(t) of the function `of` (any but a step, whose derivative is
    /// an impulse, and but another derivative).
    Derivative { of: Box<TimeFunctionSpec> },
}

impl TimeFunctionSpec {
    /// The `type` word of the function.
    pub fn type_name(&self) -> &'static str {
        match self {
            TimeFunctionSpec::Triangle { .. } => "triangle",
            TimeFunctionSpec::Ricker { .. } => "ricker",
            TimeFunctionSpec::Step { .. } => "step",
            TimeFunctionSpec::Csv { .. } => "csv",
            TimeFunctionSpec::Gaussian { .. } => "gaussian",
            TimeFunctionSpec::Brune { .. } => "brune",
            TimeFunctionSpec::Derivative { .. } => "derivative",
        }
    }

    /// The frequency (Hz) that sets the resolution a load needs: 1/(2 t₁) of a triangle,
    /// the peak frequency of a Ricker, ω/(2π) of a Gaussian or Brune (the corner of its
    /// spectrum); steps and tables have none.
    pub fn dominant_frequency(&self) -> Option<f64> {
        match self {
            TimeFunctionSpec::Triangle { peak_time } => Some(0.5 / peak_time),
            TimeFunctionSpec::Ricker { frequency, .. } => Some(*frequency),
            TimeFunctionSpec::Gaussian { frequency, .. }
            | TimeFunctionSpec::Brune { frequency, .. } => {
                Some(frequency / (2.0 * std::f64::consts::PI))
            }
            TimeFunctionSpec::Derivative { of } => of.dominant_frequency(),
            TimeFunctionSpec::Step { .. } | TimeFunctionSpec::Csv { .. } => None,
        }
    }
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

/// A point source at `position`, anywhere inside the domain (not only on a particle), with
/// the time function `time` (required: no default suits every source).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SourceSpec {
    /// A point force F·f(t) (N; the body force F δ(x − x_s) f(t)).
    Force {
        position: [f64; 3],
        force: [f64; 3],
        time: TimeFunctionSpec,
    },
    /// A point moment tensor M·f(t) (N·m; the body force −M·∇δ(x − x_s) f(t), Aki &
    /// Richards 2002 eq. 3.18), given either by its six components `moment` or as a double
    /// couple `double_couple` (exactly one of them).
    MomentTensor {
        position: [f64; 3],
        #[serde(default, skip_serializing_if = "Option::is_none")]
        moment: Option<MomentSpec>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        double_couple: Option<DoubleCoupleSpec>,
        time: TimeFunctionSpec,
    },
}

/// The six components of a symmetric moment tensor (N·m); those not given are 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MomentSpec {
    #[serde(default)]
    pub xx: f64,
    #[serde(default)]
    pub yy: f64,
    #[serde(default)]
    pub zz: f64,
    #[serde(default)]
    pub xy: f64,
    #[serde(default)]
    pub xz: f64,
    #[serde(default)]
    pub yz: f64,
}

impl MomentSpec {
    /// The tensor as a symmetric 3×3 array, rows x, y, z.
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        let m = self;
        [[m.xx, m.xy, m.xz], [m.xy, m.yy, m.yz], [m.xz, m.yz, m.zz]]
    }
}

/// A double couple from fault angles (degrees) and scalar moment `m0` (N·m), in Aki &
/// Richards' frame (2002, Box 4.4): x north, y east, z down — read as the scene's x, y, z
/// with the free surface at `z_min` (the convention of the embedded scenes).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoubleCoupleSpec {
    /// φ, clockwise from north (x), 0–360.
    pub strike: f64,
    /// δ, 0–90.
    pub dip: f64,
    /// λ, −180–180.
    pub rake: f64,
    /// M₀ > 0.
    pub m0: f64,
}

impl DoubleCoupleSpec {
    /// The moment tensor of Aki & Richards 2002, Box 4.4.
    pub fn moment(&self) -> MomentSpec {
        let (phi, delta, lambda) = (
            self.strike.to_radians(),
            self.dip.to_radians(),
            self.rake.to_radians(),
        );
        let (sd, cd) = (delta.sin(), delta.cos());
        let (s2d, c2d) = ((2.0 * delta).sin(), (2.0 * delta).cos());
        let (sl, cl) = (lambda.sin(), lambda.cos());
        let (sp, cp) = (phi.sin(), phi.cos());
        let (s2p, c2p) = ((2.0 * phi).sin(), (2.0 * phi).cos());
        let m0 = self.m0;
        MomentSpec {
            xx: -m0 * (sd * cl * s2p + s2d * sl * sp * sp),
            xy: m0 * (sd * cl * c2p + 0.5 * s2d * sl * s2p),
            xz: -m0 * (cd * cl * cp + c2d * sl * sp),
            yy: m0 * (sd * cl * s2p - s2d * sl * cp * cp),
            yz: -m0 * (cd * cl * sp - c2d * sl * cp),
            zz: m0 * s2d * sl,
        }
    }
}

impl SourceSpec {
    /// The source's position.
    pub fn position(&self) -> [f64; 3] {
        match self {
            SourceSpec::Force { position, .. } | SourceSpec::MomentTensor { position, .. } => {
                *position
            }
        }
    }

    /// The source's time function.
    pub fn time(&self) -> &TimeFunctionSpec {
        match self {
            SourceSpec::Force { time, .. } | SourceSpec::MomentTensor { time, .. } => time,
        }
    }

    /// The moment tensor of a `moment_tensor` source, from whichever form is given (zero
    /// when neither is, which validation refuses); `None` for a force.
    pub fn moment(&self) -> Option<[[f64; 3]; 3]> {
        match self {
            SourceSpec::Force { .. } => None,
            SourceSpec::MomentTensor {
                moment,
                double_couple,
                ..
            } => Some(
                moment
                    .or_else(|| double_couple.map(|d| d.moment()))
                    .unwrap_or_default()
                    .matrix(),
            ),
        }
    }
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

/// One load case of a scene with several (`[[cases]]`); a scene without `[[cases]]` is one
/// unnamed case ([`SceneSpec::top_level_case`](super::SceneSpec::top_level_case)).
///
/// The file holds a case's lists in two places, at the top level and in each `[[cases]]`
/// entry, so [`SceneSpec`](super::SceneSpec) and this struct both name them. They are not one struct
/// `#[serde(flatten)]`-ed into both: flatten buffers its fields before deserialising them,
/// which loses the key path of an error inside them (`loads[0].min` would read as the
/// scene's root; dtolnay/path-to-error#9) and does not combine with `deny_unknown_fields`.
/// In code, a case moves between the two only through `SceneSpec::top_level_case` and
/// `SceneSpec::with_case`, the one place a new list of a case is added beside the field.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// File-name safe, unique: the case's outputs go to `OUT/NAME/`.
    pub name: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub body_forces: Vec<BodyForceSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<SourceSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub displacements: Vec<DisplacementSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receivers: Vec<ReceiverSpec>,
    /// The case's receivers from a STATIONS file instead of `receivers`
    /// ([`SceneSpec::receivers_file`](super::SceneSpec::receivers_file)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub receivers_file: Option<String>,
}

impl CaseSpec {
    /// No load, body force, source, displacement, receiver or receivers file.
    pub fn is_empty(&self) -> bool {
        let CaseSpec {
            name: _,
            loads,
            body_forces,
            sources,
            displacements,
            receivers,
            receivers_file,
        } = self;
        loads.is_empty()
            && body_forces.is_empty()
            && sources.is_empty()
            && displacements.is_empty()
            && receivers.is_empty()
            && receivers_file.is_none()
    }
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
    /// The receiver's network code (at most 8 characters), the SAC header KNETWK of its
    /// `output.sac` files; a STATIONS file's NETWORK column. Nothing else reads it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<String>,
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
    p: &Particles,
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
