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
    pub displacements: Vec<DisplacementSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receivers: Vec<ReceiverSpec>,
}

impl CaseSpec {
    /// No load, body force, displacement or receiver.
    pub fn is_empty(&self) -> bool {
        let CaseSpec {
            name: _,
            loads,
            body_forces,
            displacements,
            receivers,
        } = self;
        loads.is_empty()
            && body_forces.is_empty()
            && displacements.is_empty()
            && receivers.is_empty()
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
