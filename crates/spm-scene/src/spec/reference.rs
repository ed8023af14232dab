//! `[reference]`: the analytic solution receivers are compared with, and how.

use crate::geometry::Face;
use serde::{Deserialize, Serialize};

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
    /// Stokes' solution of a point force or moment tensor in an unbounded homogeneous
    /// medium (Aki & Richards 2002, eqs. 4.23, 4.29; `spm_analytic::stokes`): the single
    /// point source of the case, a gaussian, ricker or brune time function, no load; every
    /// receiver compared before the first reflection from any face of the box can arrive
    /// (its window ends at min over faces of |x_r − x̃_s|/c_p, x̃_s the source's mirror image
    /// in the face), on the component of its largest reference velocity.
    PointSource,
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
    /// ([`super::SceneSpec::dominant_frequency`]; the paper's triangle with peak time 1: 0.005, 400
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
