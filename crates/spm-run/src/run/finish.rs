//! The last phase of a run: the comparison with the reference, the receivers' files
//! (`receivers.npz`, and with `output.sac` the SAC files), the figures and `summary.json`
//! (one per load case with `[[cases]]`).

use super::prepare::{CaseRun, RunInfo};
use super::stepping::Stepped;
use crate::checkpoint::CHECKPOINT_FILE;
use crate::reference::{self, Reference};
use crate::summary::{CaseSummary, ReceiverSummary, Summary};
use crate::{figures, metrics, peak_memory, recorder, sac_files, write_text, RunError};
use spm_scene::spec::{Comparison, ReferenceKind, SceneSpec};
use std::collections::BTreeMap;
use std::time::Instant;

/// Writes the outputs of a stepped run and returns its summary, or the error that stopped
/// it (a divergence, an interrupt) after its outputs are written.
pub(crate) fn finish(
    spec: &SceneSpec,
    mut info: RunInfo,
    cases: &[CaseRun],
    stepped: Stepped,
    bytes_per_step: usize,
) -> Result<Summary, RunError> {
    let t0 = Instant::now();
    // An interrupted run's traces end early: no comparison with the whole reference.
    let interrupted = matches!(stepped.failure, Some(RunError::Interrupted { .. }));
    let comparison = (spec.reference.kind != ReferenceKind::None && !interrupted)
        .then(|| spec.comparison())
        .transpose()?;
    let references = references(cases, comparison.as_ref())?;
    info.wall.reference = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    for c in cases {
        recorder::write_npz(&c.dir.join("receivers.npz"), &c.snapped, &c.rec.series)?;
    }
    // A diverged run's last rows approach the blow-up bound, beyond SAC's 32-bit floats.
    let diverged = matches!(stepped.failure, Some(RunError::Diverged { .. }));
    if spec.output.sac && !diverged {
        let delta = spec.output.record_every as f64 * info.dt;
        for c in cases {
            sac_files::write_case(&c.dir, &c.spec, &c.snapped, &c.rec.series, delta)?;
        }
    }
    let plots = spec.output.plots && stepped.failure.is_none();
    let mut case_summaries = BTreeMap::new();
    for (c, reference) in cases.iter().zip(&references) {
        let summary = case_summary(c, reference.as_ref(), comparison.as_ref(), plots)?;
        case_summaries.insert(c.name.clone(), summary);
    }
    info.wall.outputs = t1.elapsed().as_secs_f64();
    info.wall.total = info.started.elapsed().as_secs_f64();
    let whole = |main: CaseSummary, by_case: BTreeMap<String, CaseSummary>| {
        summary(
            spec,
            &info,
            &stepped,
            bytes_per_step,
            &comparison,
            main,
            by_case,
        )
    };
    let summary = if cases.len() == 1 && cases[0].name.is_empty() {
        let main = case_summaries.remove("").expect("the single case");
        whole(main, BTreeMap::new())
    } else {
        for c in cases {
            let s = whole(case_summaries[&c.name].clone(), BTreeMap::new());
            write_json(&c.dir.join("summary.json"), &s)?;
        }
        whole(CaseSummary::default(), case_summaries)
    };
    write_json(&info.out.join("summary.json"), &summary)?;
    match stepped.failure {
        Some(e) => Err(e),
        None => {
            // A completed run needs no checkpoint; a stale one would only invite a resume.
            let _ = std::fs::remove_file(info.out.join(CHECKPOINT_FILE));
            Ok(summary)
        }
    }
}

fn write_json(path: &std::path::Path, s: &Summary) -> Result<(), RunError> {
    let json = serde_json::to_string_pretty(s).expect("the summary serialises");
    write_text(path, &(json + "\n"))
}

/// Each load case's reference on the scene's comparison grid (its Δs follows the highest
/// dominant frequency of all load cases, so every case is compared on the same grid).
fn references(
    cases: &[CaseRun],
    comparison: Option<&Comparison>,
) -> Result<Vec<Option<Reference>>, RunError> {
    let mut references = Vec::with_capacity(cases.len());
    for c in cases {
        let dir = c.dir.join("analytic");
        references.push(match (c.spec.reference.kind, comparison) {
            (ReferenceKind::Lamb, Some(cmp)) => {
                Some(reference::lamb(&c.spec, &c.rec, &dir, cmp.sample_interval)?)
            }
            (ReferenceKind::PointSource, Some(cmp)) => Some(reference::point_source(
                &c.spec,
                &c.rec,
                &dir,
                cmp.sample_interval,
            )?),
            (ReferenceKind::PlaneWave, Some(cmp)) => Some(reference::plane_wave(
                &c.spec,
                &c.rec,
                &dir,
                cmp.sample_interval,
            )?),
            _ => None,
        });
    }
    Ok(references)
}

/// A load case's receivers measured against its reference, and its figures.
fn case_summary(
    c: &CaseRun,
    reference: Option<&Reference>,
    comparison: Option<&Comparison>,
    plots: bool,
) -> Result<CaseSummary, RunError> {
    let mut receivers = BTreeMap::new();
    for (r, s) in c.snapped.iter().zip(&c.rec.series) {
        let exact = reference.and_then(|x| x.get(&r.name));
        let comp = reference.map_or(2, |x| x.component_of(&r.name));
        let reflected = reference.and_then(|x| x.reflected.get(&r.name).copied());
        let measure = |rows: Option<&Vec<recorder::Row>>| match (rows, exact, comparison) {
            (Some(rows), Some(e), Some(cmp)) => {
                metrics::metrics(&r.name, rows, e, comp, cmp, reflected)
            }
            _ => Ok(None),
        };
        receivers.insert(
            r.name.clone(),
            ReceiverSummary {
                particle: r.particle,
                requested: r.requested,
                position: r.position,
                distance: r.distance,
                component: reference.map(|_| ["x", "y", "z"][comp]),
                window_end: reference.and_then(|x| x.window.get(&r.name).copied()),
                metrics: measure(Some(&s.main))?,
                smoothed: measure(s.smoothed.as_ref())?,
            },
        );
    }
    if plots {
        figures::receiver_figures(&c.dir, &c.rec, reference, c.spec.deconvolution.method)?;
    }
    Ok(CaseSummary {
        loads: c.load_reports.clone(),
        receivers,
        reference: reference.map(|r| {
            match r.kind {
                "lamb" => "lamb (Pekeris 1955, nu = 1/4, integrated over the patch)",
                "point_source" => {
                    "point_source (Stokes: Aki & Richards 2002, eqs. 4.23, 4.29; each receiver \
                     before the first reflection, window_end)"
                }
                _ => "plane_wave (d'Alembert)",
            }
            .to_string()
        }),
        energy: c.energy.as_ref().map(|e| e.summary()),
    })
}

/// The run's `summary.json` with `main`'s results (and, with `[[cases]]`, every case's).
fn summary(
    spec: &SceneSpec,
    info: &RunInfo,
    stepped: &Stepped,
    bytes_per_step: usize,
    comparison: &Option<Comparison>,
    main: CaseSummary,
    cases: BTreeMap<String, CaseSummary>,
) -> Summary {
    let failure = &stepped.failure;
    Summary {
        status: match failure {
            None => "completed".into(),
            Some(RunError::Interrupted { .. }) => "interrupted".into(),
            Some(_) => "diverged".into(),
        },
        error: failure.as_ref().map(|e| e.to_string()),
        spm_version: env!("CARGO_PKG_VERSION").into(),
        particles: info.particles.len(),
        boundary_particles: info.particles.boundary.len(),
        dx: info.particles.dx(),
        h: info.h,
        nnz: info.nnz,
        nnz_blocks: info.nnz_blocks,
        operator_bytes: info.pre.operator_bytes,
        precision: spec.operators.precision,
        storage: spec.operators.storage,
        bytes_per_step,
        dt: info.dt,
        integrator: spec.time.integrator.name(),
        rho_b: spec.time.rho_b,
        dt_critical: info.crit.dt_critical,
        dt_over_critical: info.dt / info.crit.dt_critical,
        critical: info.crit,
        steps: stepped.state.step,
        duration: spec.time.duration,
        load_cases: spec.load_cases().len(),
        pre_run: info.pre.clone(),
        resumed_from_step: stepped.resumed_from_step,
        snapshots: stepped.snapshots.clone(),
        wall_seconds: info.wall.clone(),
        peak_memory_bytes: peak_memory(),
        memory: info.memory.clone().at_peak(info.particles.len()),
        operators: info.source.clone(),
        results: main,
        comparison: *comparison,
        cases,
    }
}
