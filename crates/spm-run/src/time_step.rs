//! The run's Δt: the one rule shared by `spm run` and `spm check`.

use crate::RunError;
use spm_scene::spec::{DtSpec, SceneSpec};
use spm_spectra::critical;
use spm_time::Scheme;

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
