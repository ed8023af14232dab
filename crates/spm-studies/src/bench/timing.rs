//! Measurements behind `spm bench store` and the criterion benchmarks: what the operator
//! store saves (load against assembly), and what stepping k load cases together saves
//! (time per step per case).

use serde::Serialize;
use spm_assembly::{assemble_run, AssemblyParams, LocalContext};
use spm_core::Par;
use spm_run::forcing;
use spm_run::system::{CaseTerms, OperatorSystem};
use spm_run::RunError;
use spm_scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use spm_store::{key_of, Store};
use spm_time::{Integrator, SecondOrderSystem};
use std::path::Path;
use std::time::Instant;

/// The embedded scene with the paper's formulation at `n` points per side and `h_over_dx`.
pub fn bench_scene(n: usize, h_over_dx: f64) -> SceneSpec {
    SceneSpec::parse_with_overrides(
        DEFAULT_SCENE_TOML,
        &[
            "formulation.variant=paper".into(),
            format!("lattice.n={n}"),
            format!("kernel.h_over_dx={h_over_dx}"),
        ],
    )
    .expect("a valid bench scene")
}

/// One row of the store benchmark.
#[derive(Clone, Debug, Serialize)]
pub struct StoreTiming {
    pub n: usize,
    pub h_over_dx: f64,
    pub particles: usize,
    pub blocks: usize,
    pub file_bytes: u64,
    /// Assembling the run operators (neighbours, weights, L, Φ, dashpots).
    pub assemble_s: f64,
    pub save_s: f64,
    /// Loading and checking the entry (best of `repeats`).
    pub load_s: f64,
    /// assemble_s / load_s.
    pub speedup: f64,
}

/// Assembles, saves and loads (best of `repeats`) the run operators of the bench scene, in a
/// store at `dir`.
pub fn store_timing(
    n: usize,
    h_over_dx: f64,
    dir: &Path,
    repeats: usize,
) -> Result<StoreTiming, RunError> {
    let spec = bench_scene(n, h_over_dx);
    let t = Instant::now();
    let (p, ops) = assemble_run(&spec, AssemblyParams::default())?;
    let assemble_s = t.elapsed().as_secs_f64();
    let store = Store::new(dir);
    let key = key_of(&spec)?;
    let t = Instant::now();
    let path = store
        .save(&key, &spec, &ops, assemble_s)
        .map_err(|e| RunError::Input {
            key: "store".into(),
            message: e.to_string(),
        })?;
    let save_s = t.elapsed().as_secs_f64();
    drop(ops);
    let mut load_s = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let loaded = store
            .load(&key, p.len(), u64::MAX)
            .map_err(|e| RunError::Input {
                key: "store".into(),
                message: e.to_string(),
            })?
            .expect("just saved");
        load_s = load_s.min(t.elapsed().as_secs_f64());
        drop(loaded);
    }
    let (ops, _) = store
        .load(&key, p.len(), u64::MAX)
        .ok()
        .flatten()
        .expect("saved");
    Ok(StoreTiming {
        n,
        h_over_dx,
        particles: p.len(),
        blocks: ops.system.nnz_blocks(),
        file_bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
        assemble_s,
        save_s,
        load_s,
        speedup: assemble_s / load_s,
    })
}

/// One row of the load-case benchmark.
#[derive(Clone, Debug, Serialize)]
pub struct CaseTiming {
    pub n: usize,
    pub h_over_dx: f64,
    pub k: usize,
    /// Seconds per step for all k cases (best of three runs of `steps` steps).
    pub step_s: f64,
    pub per_case_s: f64,
    /// per_case_s / per_case_s at k = 1.
    pub relative: f64,
}

/// Time per step of k copies of the paper's load case stepped together, for each k.
pub fn case_timings(
    n: usize,
    h_over_dx: f64,
    ks: &[usize],
    steps: usize,
    par: Par,
) -> Result<Vec<CaseTiming>, RunError> {
    let spec = bench_scene(n, h_over_dx);
    let (p, ops) = assemble_run(&spec, AssemblyParams::default())?;
    let local = LocalContext::new(&spec, &p, &ops, par)?;
    let (terms, _) = forcing::forcing(&spec, &p, &ops, &local, Path::new("."))?;
    let rho = spec.operator_density()?;
    let crit = spm_spectra::critical::critical_step(&ops.system, rho, 1e-3, 100, par);
    let dt = 0.5 * crit.dt_critical;
    let mut out: Vec<CaseTiming> = Vec::new();
    for &k in ks {
        let cases: Vec<CaseTerms> = (0..k)
            .map(|_| CaseTerms {
                forcing: terms.clone(),
                prescribed: None,
            })
            .collect();
        let sys = OperatorSystem::new(&ops, rho, &cases, spec.filter.levels, par);
        let mut cd = Integrator::central_difference(dt, sys.dofs());
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let mut s = cd.start(&sys, vec![0.0; sys.dofs()], &vec![0.0; sys.dofs()]);
            let t = Instant::now();
            for _ in 0..steps {
                cd.step(&sys, &mut s).expect("a stable bench run");
            }
            best = best.min(t.elapsed().as_secs_f64() / steps as f64);
        }
        let per_case = best / k as f64;
        let base = out.first().map_or(per_case, |r| r.per_case_s);
        out.push(CaseTiming {
            n,
            h_over_dx,
            k,
            step_s: best,
            per_case_s: per_case,
            relative: per_case / base,
        });
    }
    Ok(out)
}
