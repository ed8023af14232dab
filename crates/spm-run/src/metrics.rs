//! Error metrics of a receiver's trace against its reference, on the comparison grid.
//!
//! The recorded velocity of the compared component, sampled at the run's own levels, is
//! resampled by a natural cubic spline onto the grid t_k = k Δs of the reference
//! (`[reference]`, [`Comparison`]), where the reference is evaluated exactly. Every figure
//! below is a sum over that grid, so it does not move with the run's step beyond the step's
//! own error (a sum over the run's own levels samples the reference's sharp features
//! differently at every Δt):
//!
//! - `rel_l2`: ‖v − v^ref‖ / ‖v^ref‖ over t ∈ [0, window_end]; `rel_l2_all` over the run;
//! - `rel_l2_lowpass`: the same after both traces (the whole run) are low-passed by a
//!   4th-order Butterworth filter at `lowpass_hz`, applied forward and backward (zero phase;
//!   ObsPy's `lowpass(…, corners=4, zerophase=True)`): the error in the band the lattice
//!   resolves, as seismologists compare seismograms;
//! - `tf_em`, `tf_pm`: the single-valued time–frequency envelope and phase misfits of
//!   Kristeková et al. (2006) (Morlet ω₀ = 6, global norm, the reference as reference; ObsPy's
//!   `tf_misfit.em`/`pm`) of the traces on [0, window_end], over [`TF_BAND_DECADES`] decade
//!   of frequency below `lowpass_hz` in [`TF_FREQUENCIES`] logarithmic steps;
//! - `peak_ratio`, `peak_time_error`: the largest excursion of the spline with the sign of the
//!   reference's largest one, over it, and its time minus the reference's;
//! - plane waves: `reflection_coefficient`, max|v| where a reflection from the far face
//!   would arrive over max|v^ref|.
//!
//! In `summary.json` the keys carry the compared component: `vz_rel_l2_0_6`, `vz_tf_em`, …
//! for z, `vx_…` for x.

use crate::recorder::Row;
use crate::RunError;
use serde::ser::{Serialize, SerializeMap, Serializer};
use spm_scene::spec::Comparison;
use spm_signal::{Butterworth, TfParams};

/// Order of the low-pass filter of the band-limited misfit (applied twice: zero phase).
pub const LOWPASS_ORDER: usize = 4;
/// The time–frequency misfits cover [lowpass_hz / 10^TF_BAND_DECADES, lowpass_hz].
pub const TF_BAND_DECADES: f64 = 1.0;
/// Frequencies of the time–frequency misfits (ObsPy's default count).
pub const TF_FREQUENCIES: usize = 100;

/// Error metrics of one recorded series against the reference's velocity (v_z for Lamb's
/// problem, the polarisation component for a plane wave); see the module doc.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// The compared component (0, 1, 2): the prefix `vx_`, `vy_`, `vz_` of the keys.
    pub component: usize,
    /// Relative L2 error over [0, window_end] (`v?_rel_l2_0_6`).
    pub rel_l2: f64,
    /// Relative L2 error over the run (`v?_rel_l2_all`).
    pub rel_l2_all: f64,
    /// Relative L2 error over [0, window_end] of the low-passed traces
    /// (`v?_rel_l2_0_6_lowpass`).
    pub rel_l2_lowpass: f64,
    /// The low-pass frequency (`lowpass_hz`).
    pub lowpass_hz: f64,
    /// Kristeková et al.'s envelope misfit EM (`v?_tf_em`).
    pub tf_em: f64,
    /// Kristeková et al.'s phase misfit PM (`v?_tf_pm`).
    pub tf_pm: f64,
    /// The peak ratio (1 is right; `v?_peak_ratio`).
    pub peak_ratio: f64,
    /// The numerical peak's time minus the reference's (`v?_peak_time_error`).
    pub peak_time_error: f64,
    /// Plane waves: the reflection coefficient of the far face at normal incidence, with any
    /// dispersive tail of the incident pulse in its window.
    pub reflection_coefficient: Option<f64>,
}

impl Serialize for Metrics {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v = ["vx", "vy", "vz"][self.component];
        let mut m = s.serialize_map(None)?;
        m.serialize_entry(&format!("{v}_rel_l2_0_6"), &self.rel_l2)?;
        m.serialize_entry(&format!("{v}_rel_l2_all"), &self.rel_l2_all)?;
        m.serialize_entry(&format!("{v}_rel_l2_0_6_lowpass"), &self.rel_l2_lowpass)?;
        m.serialize_entry("lowpass_hz", &self.lowpass_hz)?;
        m.serialize_entry(&format!("{v}_tf_em"), &self.tf_em)?;
        m.serialize_entry(&format!("{v}_tf_pm"), &self.tf_pm)?;
        m.serialize_entry(&format!("{v}_peak_ratio"), &self.peak_ratio)?;
        m.serialize_entry(&format!("{v}_peak_time_error"), &self.peak_time_error)?;
        if let Some(r) = self.reflection_coefficient {
            m.serialize_entry("reflection_coefficient", &r)?;
        }
        m.end()
    }
}

/// The metrics of `rows` (t, u, v, recorded) against `exact` = (t_k, u_c, v_c) of component
/// `c` on the comparison grid of `cmp`; `reflected` = (arrival, duration) of a reflection
/// from the far face, for plane waves. `name` names the receiver in errors.
///
/// `None` when the reference is identically zero over the window (a load of zero
/// amplitude: a relative error is undefined there, and a NaN would reach every reader of
/// summary.json) or fewer than two levels were recorded.
pub fn metrics(
    name: &str,
    rows: &[Row],
    exact: &[[f64; 3]],
    c: usize,
    cmp: &Comparison,
    reflected: Option<(f64, f64)>,
) -> Result<Option<Metrics>, RunError> {
    let bad = |e: spm_signal::SignalError| RunError::Input {
        key: "reference".into(),
        message: format!("comparing receiver {name} with its reference: {e}"),
    };
    let Some(end) = exact.last().map(|r| r[0]) else {
        return Ok(None);
    };
    if rows.len() < 2 {
        return Ok(None);
    }
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let v: Vec<f64> = rows.iter().map(|r| r[4 + c]).collect();
    let vh = spm_signal::resample(&t, &v, cmp.sample_interval, end).map_err(bad)?;
    let ve: Vec<f64> = exact.iter().map(|r| r[2]).collect();
    let n = vh.len().min(ve.len());
    let (vh, ve) = (&vh[..n], &ve[..n]);
    // Grid points in the window [0, window_end].
    let w = exact[..n]
        .iter()
        .take_while(|r| r[0] <= cmp.window_end * (1.0 + 1e-12))
        .count();
    if w < 2 || ve[..w].iter().all(|&x| x == 0.0) {
        return Ok(None);
    }
    let rel = |a: &[f64], b: &[f64]| {
        let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        let den: f64 = b.iter().map(|y| y * y).sum();
        (num / den).sqrt()
    };
    let fs = 1.0 / cmp.sample_interval;
    let filter = Butterworth::lowpass(LOWPASS_ORDER, cmp.lowpass_hz, fs).map_err(bad)?;
    let (mut lh, mut le) = (vh.to_vec(), ve.to_vec());
    filter.filter_zero_phase(&mut lh);
    filter.filter_zero_phase(&mut le);
    let fmax = cmp.lowpass_hz;
    let tf = TfParams::new(
        cmp.sample_interval,
        fmax / 10f64.powf(TF_BAND_DECADES),
        fmax,
        TF_FREQUENCIES,
    )
    .and_then(|p| spm_signal::misfits(&vh[..w], &ve[..w], &p))
    .map_err(bad)?;
    let (peak_ratio, peak_time_error) = peak(&exact[..n], vh);
    let reflection_coefficient = reflected.map(|(arrival, duration)| {
        let (lo, hi) = (arrival - 0.5 * duration, arrival + 1.5 * duration);
        let in_window = |k: &usize| (lo..=hi).contains(&exact[*k][0]);
        let max = |x: &[f64]| {
            (0..n)
                .filter(in_window)
                .map(|k| x[k].abs())
                .fold(0.0, f64::max)
        };
        max(vh) / ve.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    });
    Ok(Some(Metrics {
        component: c,
        rel_l2: rel(&vh[..w], &ve[..w]),
        rel_l2_all: rel(vh, ve),
        rel_l2_lowpass: rel(&lh[..w], &le[..w]),
        lowpass_hz: cmp.lowpass_hz,
        tf_em: tf.envelope,
        tf_pm: tf.phase,
        peak_ratio,
        peak_time_error,
        reflection_coefficient,
    }))
}

/// (peak ratio, peak time error) of `vh` on the grid of `exact`: the reference's largest
/// excursion and its sign; the numerical peak is the largest excursion of the same sign (like
/// lobes compared with like).
fn peak(exact: &[[f64; 3]], vh: &[f64]) -> (f64, f64) {
    let (ke, pe) = exact.iter().enumerate().fold((0, 0.0f64), |b, (k, r)| {
        if r[2].abs() > b.1 {
            (k, r[2].abs())
        } else {
            b
        }
    });
    let sign = exact[ke][2].signum();
    let (kn, pn) = vh
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |b, (k, &x)| {
            if sign * x > b.1 {
                (k, sign * x)
            } else {
                b
            }
        });
    (pn / pe, exact[kn][0] - exact[ke][0])
}

/// The metrics of receiver `name` of a run's outputs in `dir` (`receivers/NAME.csv`, or
/// `NAME.smoothed.csv` with `smoothed`, against `analytic/NAME.csv`), recomputed under
/// another comparison `cmp` of the same grid — e.g. a low-pass band fixed across lattices.
pub fn from_outputs(
    dir: &std::path::Path,
    name: &str,
    smoothed: bool,
    component: usize,
    cmp: &Comparison,
) -> Result<Option<Metrics>, RunError> {
    fn table<const N: usize>(path: &std::path::Path) -> Result<Vec<[f64; N]>, RunError> {
        spm_output::csv::read_rows_of::<N>(path).map_err(|e| RunError::Input {
            key: "reference".into(),
            message: e.to_string(),
        })
    }
    let file = if smoothed {
        format!("{name}.smoothed.csv")
    } else {
        format!("{name}.csv")
    };
    let rows: Vec<Row> = table(&dir.join("receivers").join(file))?;
    let exact: Vec<[f64; 3]> = table(&dir.join("analytic").join(format!("{name}.csv")))?;
    metrics(name, &rows, &exact, component, cmp, None)
}
