//! The first phase of a run: everything the scene can refuse, the output directory (or the
//! checkpoint of a resumed run), the operators, Δt, and each load case's forcing, receivers
//! and logs, up to the pre-run report.

use crate::checkpoint::Checkpoint;
use crate::summary::{PreRun, WallTimes};
use crate::system::{CaseTerms, Prescribed};
use crate::time_function::{self, TimeFunction};
use crate::{energy, forcing, plan, pre_run, prepare_output_dir, recorder, time_step};
use crate::{RunError, RunOptions};
use spm_assembly::{AssemblyParams, LocalContext, RunOperators};
use spm_scene::spec::{snap_receivers, DeconvolutionMethod, SceneSpec, SnappedReceiver};
use spm_scene::Particles;
use spm_spectra::critical::Critical;
use spm_store::{obtain_operators, OperatorSource};
use spm_time::Scheme;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One load case of a run: what it adds, and where its outputs go.
pub(crate) struct CaseRun {
    pub name: String,
    pub dir: PathBuf,
    pub spec: SceneSpec,
    pub load_reports: Vec<forcing::LoadReport>,
    pub snapped: Vec<SnappedReceiver>,
    /// One row per receiver: its de-convolution or interpolation (none without).
    pub receiver_rows: Option<Vec<recorder::ReceiverRow>>,
    pub rec: recorder::Recorder,
    pub energy: Option<energy::EnergyLog>,
}

/// The facts of a prepared run that stepping and the outputs read.
pub(crate) struct RunInfo {
    pub out: PathBuf,
    /// Where the scene's relative paths are read from (the checkpoint's, on resume).
    pub base_dir: PathBuf,
    pub particles: Particles,
    pub source: OperatorSource,
    pub key: spm_store::Key,
    pub rho: f64,
    pub h: f64,
    pub scheme: Scheme,
    pub crit: Critical,
    pub dt: f64,
    pub steps: u64,
    /// Scalar non-zeros and blocks of L (before L is converted for stepping).
    pub nnz: usize,
    pub nnz_blocks: usize,
    pub pre: PreRun,
    pub wall: WallTimes,
    /// When the run started (its wall time is measured from here).
    pub started: Instant,
    /// The memory the run steps with (set once the stepping operator is built).
    pub memory: crate::summary::MemoryReport,
}

/// A run ready to step.
pub(crate) struct Prepared {
    pub info: RunInfo,
    pub ops: RunOperators,
    pub terms: Vec<CaseTerms>,
    pub cases: Vec<CaseRun>,
    pub resume: Option<Checkpoint>,
}

/// Prepares a run of `spec` (see the module docs); prints the pre-run report unless quiet.
pub(crate) fn prepare(spec: &SceneSpec, opts: &RunOptions) -> Result<Prepared, RunError> {
    let started = Instant::now();
    spec.validate()?;
    // Everything the scene's files can refuse, before the output directory is touched (a
    // resumed run reads its tables from the checkpoint's directory, below).
    if !opts.resume {
        first_problem(spec, &opts.base_dir)?;
    }
    let out = opts.out.clone();
    std::fs::create_dir_all(&out).map_err(|e| RunError::io(&out, e))?;
    // A run killed while writing its checkpoint leaves `checkpoint.tmp-PID-N`.
    spm_store::remove_stale_temporaries_in(&out);
    let resume = if opts.resume {
        Some(Checkpoint::read(spec, &out)?)
    } else {
        prepare_output_dir(spec, opts)?;
        crate::write_text(&out.join("scene.toml"), &spec.to_toml())?;
        None
    };
    let base_dir = resume
        .as_ref()
        .map_or(opts.base_dir.clone(), |c| c.base_dir.clone());
    if resume.is_some() {
        first_problem(spec, &base_dir)?;
    }
    let rho = spec.operator_density()?;
    let mut wall = WallTimes::default();

    let t0 = Instant::now();
    let params = AssemblyParams {
        par: opts.par,
        memory_limit: opts.memory_limit,
    };
    let (particles, mut ops, source) = obtain_operators(spec, &opts.store, params, opts.quiet)?;
    // max |λ(L)| comes with the operators: stored, or computed right after the assembly.
    let extreme = match ops.extreme {
        Some(e) => e,
        None => {
            let e = spm_spectra::critical::extreme(spec, &particles, &ops, opts.par)?;
            ops.extreme = Some(e);
            e
        }
    };
    let obtained = t0.elapsed().as_secs_f64();
    wall.critical_step = if source.source == "store" {
        0.0
    } else {
        extreme.seconds
    };
    wall.assembly = obtained - wall.critical_step;
    let key = spm_store::key_of(spec)?;
    if let Some(ck) = &resume {
        ck.check_operator_key(&key)?;
    }
    let local = LocalContext::new(spec, &particles, &ops, opts.par)?;

    let scheme = crate::scheme_of(spec);
    let crit = Critical::from_extreme(&extreme, rho).for_scheme(scheme);
    let dt = time_step(spec, &crit)?;
    if let Some(ck) = &resume {
        ck.check_dt(dt)?;
    }
    let plan = plan::Plan::new(spec, particles.len(), dt);
    if let Some(e) = plan.problems(spec, &out).into_iter().next() {
        return Err(e);
    }

    let setup = CaseSetup {
        spec,
        particles: &particles,
        ops: &ops,
        local: &local,
        base_dir: &base_dir,
        out: &out,
        dt,
        last_row: plan.steps as i64 - 2,
        resume: resume.as_ref(),
    };
    let k = spec.load_cases().len();
    let mut terms = Vec::with_capacity(k);
    let mut cases = Vec::with_capacity(k);
    let mut deconvolution_gain = 0.0f64;
    for (q, (name, cs)) in spec.load_cases().into_iter().enumerate() {
        let (t, c, gain) = setup.case(q, k, name, cs)?;
        terms.push(t);
        cases.push(c);
        deconvolution_gain = deconvolution_gain.max(gain);
    }
    let operator_bytes = ops.bytes()
        + cases
            .iter()
            .flat_map(|c| c.receiver_rows.iter().flatten())
            .map(|row| std::mem::size_of_val(&row[..]))
            .sum::<usize>();
    let pre = pre_run::pre_run(
        spec,
        &particles,
        &ops,
        operator_bytes,
        crit.dt_critical,
        dt,
        deconvolution_gain,
    )?;
    wall.setup = started.elapsed().as_secs_f64() - wall.assembly - wall.critical_step;
    if !opts.quiet {
        pre_run::print(spec, &particles, &ops, &crit, &plan, wall.assembly, &pre);
    }
    let info = RunInfo {
        out,
        base_dir,
        source,
        key,
        rho,
        h: ops.h,
        scheme,
        crit,
        dt,
        steps: plan.steps,
        nnz: 9 * ops.system_blocks(),
        nnz_blocks: ops.system_blocks(),
        pre,
        wall,
        started,
        memory: Default::default(),
        particles,
    };
    Ok(Prepared {
        info,
        ops,
        terms,
        cases,
        resume,
    })
}

/// The first problem of the scene's time-function tables, read from `base_dir`.
fn first_problem(spec: &SceneSpec, base_dir: &Path) -> Result<(), RunError> {
    match time_function::problems(spec, base_dir).into_iter().next() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// What every load case of a run is set up from.
struct CaseSetup<'a> {
    spec: &'a SceneSpec,
    particles: &'a Particles,
    ops: &'a RunOperators,
    local: &'a LocalContext,
    base_dir: &'a Path,
    out: &'a Path,
    dt: f64,
    /// The last receiver row of the run.
    last_row: i64,
    resume: Option<&'a Checkpoint>,
}

impl CaseSetup<'_> {
    /// Load case `q` of `k`: its forcing and prescribed values, its receivers with their
    /// de-convolution rows, its recorder and energy log (restored on resume), and the largest
    /// absolute row sum of its de-convolution.
    fn case(
        &self,
        q: usize,
        k: usize,
        name: String,
        cs: SceneSpec,
    ) -> Result<(CaseTerms, CaseRun, f64), RunError> {
        let dir = if name.is_empty() {
            self.out.to_path_buf()
        } else {
            self.out.join(&name)
        };
        let (forcing, load_reports) =
            forcing::forcing(&cs, self.particles, self.ops, self.local, self.base_dir)?;
        let terms = CaseTerms {
            forcing,
            prescribed: self.prescribed(&cs)?,
        };
        let snapped = snap_receivers(self.particles, &cs.receivers, cs.deconvolution.method);
        let (receiver_rows, gain) = self.receiver_rows(&cs, &snapped)?;
        std::fs::create_dir_all(&dir).map_err(|e| RunError::io(&dir, e))?;
        let fresh = self.resume.is_none();
        let mut rec = recorder::Recorder::new(
            &dir.join("receivers"),
            snapped.clone(),
            receiver_rows.clone(),
            cs.output.record_every,
            self.last_row,
            self.dt,
            k,
            q,
            fresh,
        )?;
        let mut energy = match cs.output.energy_every {
            0 => None,
            every => Some(self.energy_log(&dir, every)?),
        };
        if let Some(ck) = self.resume {
            let st = ck.recorders.get(q).cloned().ok_or_else(|| {
                crate::checkpoint::refuse(
                    "the checkpoint has fewer load cases than the scene".into(),
                )
            })?;
            rec.restore(&dir.join("receivers"), st)?;
            if let (Some(e), Some(Some(st))) = (energy.as_mut(), ck.energy.get(q)) {
                e.restore(&dir.join("energy.csv"), st.clone())?;
            }
        }
        let case = CaseRun {
            name,
            dir,
            spec: cs,
            load_reports,
            snapped,
            receiver_rows,
            rec,
            energy,
        };
        Ok((terms, case, gain))
    }

    /// The prescribed displacements of fixed faces (eq. 30) of a load case.
    fn prescribed(&self, cs: &SceneSpec) -> Result<Option<Prescribed>, RunError> {
        let Some(points) = &self.ops.prescribed else {
            return Ok(None);
        };
        let mut terms = Vec::new();
        for (j, g) in cs.displacements.iter().enumerate() {
            let key = format!("displacements[{j}].time");
            let f = TimeFunction::from_spec(&g.time, self.base_dir, &key)?;
            terms.push((self.local.eq30_factors(points, g.face), g.displacement, f));
        }
        Ok(Some(Prescribed {
            points: points.clone(),
            terms,
        }))
    }

    /// The receivers' rows of the de-convolution (eq. 38, Van Cittert) or interpolation, and
    /// their largest absolute row sum (0 without).
    fn receiver_rows(
        &self,
        cs: &SceneSpec,
        snapped: &[SnappedReceiver],
    ) -> Result<(Option<Vec<recorder::ReceiverRow>>, f64), RunError> {
        Ok(match cs.deconvolution.method {
            DeconvolutionMethod::None => (None, 0.0),
            m @ (DeconvolutionMethod::Eq38 | DeconvolutionMethod::VanCittert) => {
                let at: Vec<usize> = snapped.iter().map(|r| r.particle).collect();
                let d = self
                    .local
                    .iterated_deconvolution_rows(&at, m, cs.deconvolution.iterations);
                let rows: Vec<recorder::ReceiverRow> = at.iter().map(|&a| d.row(a)).collect();
                let gain = pre_run::row_gain(&rows);
                (Some(rows), gain)
            }
            DeconvolutionMethod::Interpolate => {
                let at: Vec<spm_core::Vec3> = snapped
                    .iter()
                    .map(|r| spm_core::Vec3::from(r.position))
                    .collect();
                let rows = self
                    .local
                    .interpolation_at(&at)?
                    .into_iter()
                    .map(|row| row.into_iter().map(|(b, w)| (b as usize, w)).collect());
                (Some(rows.collect()), 0.0)
            }
        })
    }

    /// The energy log of a load case (`output.energy_every > 0`).
    fn energy_log(&self, dir: &Path, every: u64) -> Result<energy::EnergyLog, RunError> {
        let spec = self.spec;
        let reciprocal = spm_assembly::formulation::formulation(spec.formulation.variant)
            .reciprocal_mass(spec, self.particles);
        energy::EnergyLog::new(
            &dir.join("energy.csv"),
            every,
            &self.ops.weights.volume,
            &crate::forcing::densities(spec, self.particles)?,
            self.resume.is_none(),
            reciprocal,
        )
    }
}
