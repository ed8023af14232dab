//! `spm check SCENE`: every problem of a scene at once, without running it.

use super::run::{base_dir, default_out};
use crate::args::{SceneArgs, StoreArgs};
use anyhow::Result;
use spm_core::Num;
use spm_scene::spec::{DtSpec, DEFAULT_SCENE_TOML};
use spm_scene::SceneSpec;

/// Operators up to this estimate are assembled (or loaded) to compare `time.dt` with the
/// critical step; above it the check says it skipped that comparison.
const ASSEMBLE_FOR_DT_BYTES: u64 = 2_000_000_000;

/// Reports every problem of the scene on stderr, one per line with its key path; fails
/// (non-zero exit) when there is any.
pub(crate) fn check(
    args: &SceneArgs,
    store: &StoreArgs,
    out: Option<std::path::PathBuf>,
) -> Result<()> {
    let out = out.unwrap_or_else(|| default_out(args));
    let (text, origin) = match &args.scene {
        Some(p) => (spm_scene::read_scene_file(p)?, p.display().to_string()),
        None => (
            DEFAULT_SCENE_TOML.to_string(),
            "the embedded default scene".into(),
        ),
    };
    let (spec, scene_problems) = SceneSpec::check_text(&text, &args.set);
    let mut problems: Vec<String> = scene_problems.iter().map(|e| e.to_string()).collect();
    let mut notes: Vec<String> = Vec::new();
    if let (Some(spec), true) = (&spec, problems.is_empty()) {
        // The stations of a receivers_file become the scene's receivers, as in the run.
        let (spec, file_problems) = match spm_run::stations::has_receivers_files(spec) {
            true => spm_run::stations::check(spec, &base_dir(args)),
            false => (spec.clone(), Vec::new()),
        };
        problems.extend(file_problems.iter().map(|e| e.to_string()));
        // A material.model is read and checked as the run reads it.
        let spec = match spec.with_model(&base_dir(args)) {
            Ok(s) => s,
            Err(e) => {
                problems.push(e.to_string());
                spec
            }
        };
        if problems.is_empty() {
            notes.extend(spec.notes().into_iter().map(|n| format!("note: {n}")));
            machine_checks(&spec, args, store, &out, &mut problems, &mut notes);
        }
    }
    for n in &notes {
        eprintln!("  {n}");
    }
    if problems.is_empty() {
        eprintln!("spm check: {origin}: no problems");
        return Ok(());
    }
    for p in &problems {
        eprintln!("  problem: {p}");
    }
    anyhow::bail!(
        "spm check: {origin}: {} problem{}",
        problems.len(),
        if problems.len() == 1 { "" } else { "s" }
    )
}

/// What the run refuses before its first step that the scene file alone does not tell, by
/// the run's own functions (after its STATIONS files, which the caller reads): the
/// time-function tables, the memory estimate against the limit, the assembly (when its
/// estimate is at most [`ASSEMBLE_FOR_DT_BYTES`]: the moment matrices, every load on the
/// particles), the critical step against a fixed `time.dt`, and the plan's steps and output
/// bytes against `time.max_steps` and the free space at `out`.
fn machine_checks(
    spec: &SceneSpec,
    args: &SceneArgs,
    store: &StoreArgs,
    out: &std::path::Path,
    problems: &mut Vec<String>,
    notes: &mut Vec<String>,
) {
    let base_dir = base_dir(args);
    problems.extend(
        spm_run::time_function::problems(spec, &base_dir)
            .iter()
            .map(|e| e.to_string()),
    );
    let target = spm_store::system_target(spec, store.no_store, &super::params(args));
    if target != spm_assembly::SystemTarget::Blocks {
        notes.push(format!(
            "operators: L is assembled straight into the stencil storage ({})",
            if store.no_store {
                "--no-store: its blocks are never held"
            } else {
                "its blocks would not fit; the entry will not be stored"
            }
        ));
    }
    let est = match spm_assembly::memory_estimate_into(spec, target) {
        Ok(e) => e,
        Err(e) => {
            problems.push(e.to_string());
            return;
        }
    };
    let limit = args
        .memory_limit_gb
        .map(|g| (g * 1e9) as u64)
        .or_else(spm_assembly::available_memory);
    notes.push(format!(
        "memory: {} particles, about {:.0} blocks per interior row of L; estimated {:.2} GB{}",
        est.particles,
        est.pairs_per_particle,
        est.bytes as f64 / 1e9,
        limit.map_or(String::new(), |l| format!(
            " of {:.1} GB allowed",
            l as f64 / 1e9
        ))
    ));
    if let Some(note) = layer_note(spec, target, &est) {
        notes.push(note);
    }
    if let Some(l) = limit {
        if est.bytes > l {
            problems.push(format!(
                "lattice.n / kernel.h_over_dx: the operators need about {:.2} GB, more than \
                 the {:.2} GB {} (--memory-limit-gb)",
                est.bytes as f64 / 1e9,
                l as f64 / 1e9,
                if args.memory_limit_gb.is_some() {
                    "allowed"
                } else {
                    "available"
                }
            ));
            return;
        }
    }
    let fixed = match spec.time.dt {
        DtSpec::Fixed(dt) => Some(dt),
        DtSpec::Auto(_) => None,
    };
    let dt = if est.bytes > ASSEMBLE_FOR_DT_BYTES {
        probe_assembly(spec, problems, notes);
        notes.push(format!(
            "the operators (about {:.1} GB) are assembled only by `spm assemble` or `spm \
             run`: {} not checked",
            est.bytes as f64 / 1e9,
            if fixed.is_some() {
                "time.dt against the critical step"
            } else {
                "the critical step and the run's length"
            }
        ));
        fixed
    } else {
        critical_dt(spec, store, limit, fixed, problems, notes)
    };
    if let Some(dt) = dt {
        let plan = spm_run::plan::Plan::new(spec, est.particles as usize, dt);
        notes.push(format!(
            "plan: {} steps of dt = {dt:.4e}; outputs about {} ({}) in {}",
            plan.steps,
            spm_run::plan::bytes(plan.output_bytes()),
            plan.breakdown(),
            out.display()
        ));
        problems.extend(plan.problems(spec, out).iter().map(|e| e.to_string()));
    }
}

/// Points per axis of [`probe_assembly`]'s lattice: every kind of row (corner, edge, face,
/// interior, and interior rows next to them) occurs on a 9-point side.
const PROBE_POINTS: usize = 9;

/// For a scene too large to assemble here: the assembly of the same lattice spacings, kernel,
/// formulation and boundary types on a box of at most [`PROBE_POINTS`] points per axis, so
/// that what depends only on the lattice around a point (galerkin's moment matrices at
/// every quadrature point) is checked. Its jitter is another realisation of the same
/// amplitude.
/// What the absorbing layers add: their widths, particles and estimated memory against the
/// same scene without them, and the largest damping rate.
fn layer_note(
    spec: &SceneSpec,
    target: spm_assembly::SystemTarget,
    est: &spm_assembly::MemoryEstimate,
) -> Option<String> {
    let w = spec.layer_widths().ok()?;
    if w == [[0; 2]; 3] {
        return None;
    }
    let bare = spm_assembly::memory_estimate_into(&spec.without_layers(), target).ok()?;
    let faces: Vec<String> = spm_scene::Face::ALL
        .iter()
        .filter(|f| spec.boundary.of(**f) == spm_scene::spec::FaceType::Absorbing)
        .map(|f| format!("{} {}", f.name(), w[f.axis()][usize::from(f.is_max())]))
        .collect();
    let layer = est.particles - bare.particles;
    let d_max = spec
        .particles()
        .ok()
        .and_then(|p| spec.layer_damping(&p).ok().flatten())
        .map_or(0.0, |d| d.iter().cloned().fold(0.0, f64::max));
    Some(format!(
        "absorbing layers (spacings: {}): {} of the {} particles ({:.0} %) are in them, about \
         {:.2} GB of the estimate; the damping rate reaches {:.4e} (absorbing.reflection = {})",
        faces.join(", "),
        layer,
        est.particles,
        100.0 * layer as f64 / est.particles as f64,
        est.bytes.saturating_sub(bare.bytes) as f64 / 1e9,
        d_max,
        spec.absorbing.reflection
    ))
}

fn probe_assembly(spec: &SceneSpec, problems: &mut Vec<String>, notes: &mut Vec<String>) {
    let Ok((dims, spacing, _)) = spec.lattice_geometry() else {
        return;
    };
    let m: [usize; 3] = std::array::from_fn(|i| dims[i].min(PROBE_POINTS));
    let mut probe = spec.with_case(&spm_scene::spec::CaseSpec::default());
    probe.lattice.n = Some(spm_scene::spec::PointsPerSide::PerAxis(m));
    probe.lattice.spacing = None;
    for i in 0..3 {
        probe.domain.max[i] = probe.domain.min[i] + spacing[i] * (m[i] - 1) as f64;
    }
    probe.reference.kind = spm_scene::spec::ReferenceKind::None;
    let params = spm_assembly::AssemblyParams {
        par: spm_core::Par::Rayon,
        memory_limit: None,
    };
    match spm_store::obtain_operators(&probe, &spm_store::StorePolicy::Off, params, true) {
        Ok(_) => notes.push(format!(
            "the operators of a {}×{}×{} lattice of the same spacings assembled (every kind of \
             row, its moment matrices checked)",
            m[0], m[1], m[2]
        )),
        Err(e) => problems.push(format!(
            "{e} (found on a {}×{}×{} lattice of the same spacings)",
            m[0], m[1], m[2]
        )),
    }
}

/// The run's time step from the operators (assembled or from the store) and their critical
/// step, by the run's [`spm_run::time_step`]; None, with the reason a problem, when the
/// operators cannot be obtained or the step is refused.
fn critical_dt(
    spec: &SceneSpec,
    store: &StoreArgs,
    limit: Option<u64>,
    fixed: Option<f64>,
    problems: &mut Vec<String>,
    notes: &mut Vec<String>,
) -> Option<f64> {
    let params = spm_assembly::AssemblyParams {
        par: spm_core::Par::Rayon,
        memory_limit: limit,
    };
    let (_, ops, src) = match spm_store::obtain_operators(spec, &store.policy(), params, true) {
        Ok(o) => o,
        Err(e) => {
            problems.push(e.to_string());
            return None;
        }
    };
    let rho = match spec.operator_density() {
        Ok(rho) => rho,
        Err(e) => {
            problems.push(e.to_string());
            return None;
        }
    };
    let Some(extreme) = ops.extreme else {
        problems.push("the operators came without their extreme eigenvalue".into());
        return None;
    };
    let crit = spm_spectra::critical::Critical::from_extreme(&extreme, rho)
        .for_scheme(spm_run::scheme_of(spec));
    let shown = match fixed {
        Some(dt) => format!("{} is {:.3} of it", Num(dt), dt / crit.dt_critical),
        None => format!("\"auto\" is {:.4e}", spec.time.safety * crit.dt_critical),
    };
    notes.push(format!(
        "critical step {:.4e} (operators {}); time.dt = {shown}",
        crit.dt_critical, src.source
    ));
    // The run's own rule.
    spm_run::time_step(spec, &crit)
        .map_err(|e| problems.push(e.to_string()))
        .ok()
}
