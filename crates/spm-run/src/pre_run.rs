//! The pre-run report: sizes, the critical step, resolution against the loads' frequency,
//! and the warnings that follow from them (printed, and kept in `summary.json`).

use crate::{peak_memory, recorder, PreRun, RunError};
use spm_scene::spec::SceneSpec;
use spm_spectra::critical::Critical;
use spm_spectra::dispersion;

/// The pre-run report: sizes, steps, resolution and the warnings that follow from them.
pub(crate) fn pre_run(
    spec: &SceneSpec,
    particles: &spm_scene::Particles,
    ops: &spm_assembly::RunOperators,
    operator_bytes: usize,
    dt_c: f64,
    dt: f64,
    deconvolution_gain: f64,
) -> Result<PreRun, RunError> {
    let formulation = spm_assembly::formulation::formulation(spec.formulation.variant);
    let m = spec.material()?;
    let f = spec.dominant_frequency();
    // The slowest shear speed of the material field sets the resolution.
    let c_s = spec.material_field()?.slowest_c_s();
    let ppw = f.map(|f| c_s / (f * particles.dx()));
    // The paper's stencil has a dispersion analysis; galerkin's is measured.
    let need = if formulation.kernel_stencil() {
        let stencil = dispersion::paper_stencil(
            spec.kernel.kind,
            spec.kernel.h_over_dx,
            &m,
            dispersion::Form::Paper,
        );
        dispersion::ppw_for(&stencil, &m, 0.05)
    } else {
        None
    };
    let mut warnings = Vec::new();
    if formulation.kernel_stencil() {
        warnings.extend(stencil_resolution_warning(spec, ppw, need));
    } else {
        warnings.extend(measured_resolution_warning(spec, ppw));
    }
    if !formulation.symmetric() {
        warnings.push(format!(
            "formulation.variant = {:?}: L is not symmetric and has complex eigenvalues (spm \
             spectrum); without enough filtering its modes grow exponentially",
            formulation.name()
        ));
        if spec.filter.alpha == 0.0 {
            warnings.push(
                "filter.alpha = 0: nothing damps the growing modes (amplification factor > 1 for \
                 the paper's scheme, docs/spectra)"
                    .into(),
            );
        }
    }
    if spec.kernel.h_over_dx < 1.0 && formulation.kernel_stencil() {
        warnings.push(small_support_warning(spec.kernel.h_over_dx));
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
    if deconvolution_gain > DECONVOLUTION_GAIN_WARNING {
        warnings.push(format!(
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
    Ok(PreRun {
        particles: particles.len(),
        nnz: 9 * ops.system_blocks(),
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

/// Prints the report of a run about to step: sizes and where the operators came from, the
/// critical step and Δt, the outputs' size, the resolution and every warning.
pub(crate) fn print(
    spec: &SceneSpec,
    particles: &spm_scene::Particles,
    ops: &spm_assembly::RunOperators,
    crit: &Critical,
    plan: &crate::plan::Plan,
    assembly_seconds: f64,
    pre: &PreRun,
) {
    let k = spec.load_cases().len();
    eprintln!(
        "spm run: {} particles ({} boundary), dx = {}, h = {}; L: {} blocks ({:.1} MB of \
         operators); obtained in {:.2} s; {k} load case{}",
        particles.len(),
        particles.boundary.len(),
        particles.dx(),
        ops.h,
        ops.system_blocks(),
        pre.operator_bytes as f64 / 1e6,
        assembly_seconds,
        if k == 1 { "" } else { "s" }
    );
    let how = match crit.method {
        spm_assembly::ExtremeMethod::Lanczos => format!(
            "<= {:.4e}, Lanczos' upper bound on its Ritz value {:.4e} after {} products",
            crit.lambda_max_abs, crit.lambda_estimate, crit.iterations
        ),
        spm_assembly::ExtremeMethod::Power => format!(
            "= {:.4e} by {} power iterations",
            crit.lambda_max_abs, crit.iterations
        ),
    };
    eprintln!(
        "  critical step {:.4e} of {} (max|eig(L/rho)| {how}, Gershgorin bound {:.4e}); \
         dt = {:.4e} ({:.3} dt_c); {} steps to t = {}",
        crit.dt_critical,
        spec.time.integrator.name(),
        crit.gershgorin,
        pre.dt,
        pre.dt / crit.dt_critical,
        plan.steps,
        spec.time.duration
    );
    eprintln!(
        "  outputs: about {} ({})",
        crate::plan::bytes(plan.output_bytes()),
        plan.breakdown()
    );
    eprintln!(
        "  resolution: {}; {}",
        match (pre.dominant_frequency, pre.points_per_s_wavelength) {
            (Some(f), Some(p)) => format!("{p:.1} points per S wavelength at f = {f:.3}"),
            _ => "no dominant load frequency".into(),
        },
        if !spm_assembly::formulation::formulation(spec.formulation.variant).kernel_stencil() {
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

/// The de-convolution row sum Σ_b |D_ab| (eq. 38 or Van Cittert) above which a run warns: 10, where the de-convolution
/// may multiply the smoothed field's error tenfold. With Shepard weights the row sum is
/// 2/(W(0)V) − 1, for the cubic spline on a regular lattice 2π(h/dx)³ − 1: 5.3 at the
/// paper's h/dx = 1, 9.9 at 1.2, 169 at 3 (measured at the Lamb receivers, 9³: 18.7 at 1.5,
/// 42.9 at 2, 173 at 3).
const DECONVOLUTION_GAIN_WARNING: f64 = 10.0;

/// The largest absolute row sum Σ_b |D_ab| over receiver rows (any component).
pub(crate) fn row_gain(rows: &[recorder::ReceiverRow]) -> f64 {
    rows.iter()
        .map(|row| {
            (0..3)
                .map(|c| row.iter().map(|(_, v)| v[c].abs()).sum::<f64>())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Points per S wavelength below what the paper's interior stencil needs for 5 % phase
/// error (`need`, none when 40 are not enough).
fn stencil_resolution_warning(
    spec: &SceneSpec,
    ppw: Option<f64>,
    need: Option<f64>,
) -> Option<String> {
    match (ppw, need) {
        (Some(p), Some(n)) if p < n => Some(format!(
            "{p:.1} points per S wavelength at the load's dominant frequency; the interior \
             operator needs {n:.1} for 5 % phase error (spm dispersion)"
        )),
        (_, None) => Some(format!(
            "the interior operator at h/dx = {} misses 5 % phase error even at 40 points \
             per wavelength (spm dispersion: its constant term K0/dx^2 makes long waves too \
             fast)",
            spec.kernel.h_over_dx
        )),
        _ => None,
    }
}

/// Points per S wavelength where the measured phase lag of `galerkin` along a lattice axis
/// may pass 5 %: below 4, or below 8 when the lag at 4 exceeds 5 % or is not tabulated.
fn measured_resolution_warning(spec: &SceneSpec, ppw: Option<f64>) -> Option<String> {
    let (text, lag) =
        dispersion::galerkin_axis_dispersion(&spec.formulation, spec.kernel.h_over_dx);
    let coarse = |p: f64| p < 4.0 || (p < 8.0 && lag.is_none_or(|(_, at4)| 1.0 - at4 > 0.05));
    let p = ppw.filter(|&p| coarse(p))?;
    Some(format!(
        "{p:.1} points per S wavelength at the load's dominant frequency; {text}"
    ))
}

/// A support 2h that leaves lattice neighbours out of the paper's stencil (h/dx < 1).
fn small_support_warning(h_over_dx: f64) -> String {
    // Lattice neighbours strictly inside the support 2h (the kernel vanishes at 2h).
    let r2 = (2.0 * h_over_dx).powi(2);
    let inside = |o: [i32; 3]| ((o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) as f64) < r2;
    let mut n = 0;
    for i in -2..=2 {
        for j in -2..=2 {
            for k in -2..=2 {
                n += usize::from((i, j, k) != (0, 0, 0) && inside([i, j, k]));
            }
        }
    }
    format!(
        "kernel.h_over_dx = {h_over_dx} < 1: the support 2h = {:.2} dx holds {n} of a lattice \
         particle's 26 nearest neighbours; the scheme still runs (bounded by its filter), \
         but with a coarser stencil its error grows (docs/stability, case h_0.8_paper)",
        2.0 * h_over_dx
    )
}
