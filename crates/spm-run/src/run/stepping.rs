//! The second phase of a run: the time steps, with the receivers, snapshots, energy and
//! checkpoints they feed, until the end, a divergence or an interrupt.

use super::prepare::{CaseRun, RunInfo};
use crate::checkpoint::{scene_hash, Checkpoint};
use crate::{snapshots, OperatorSystem, RunError, RunOptions};
use spm_scene::spec::SceneSpec;
use spm_time::{Integrator, Scheme, SecondOrderSystem, State, StepError};
use std::time::Instant;

/// What the step loop leaves: the last state, why it stopped early (if it did), the step a
/// resumed run continued from, and the snapshots' report.
pub(crate) struct Stepped {
    pub state: State,
    pub failure: Option<RunError>,
    pub resumed_from_step: Option<u64>,
    pub snapshots: Option<snapshots::SnapshotReport>,
    /// Wall seconds of the steps (with the recording they do).
    pub seconds: f64,
}

/// Steps `sys` from rest (or from the checkpoint `resume`) to `info.steps`.
pub(crate) fn step_all(
    spec: &SceneSpec,
    opts: &RunOptions,
    info: &RunInfo,
    sys: &OperatorSystem<'_>,
    cases: &mut [CaseRun],
    resume: Option<Checkpoint>,
) -> Result<Stepped, RunError> {
    let (dt, steps) = (info.dt, info.steps);
    let n = sys.dofs();
    let t0 = Instant::now();
    let bar = progress_bar(steps, opts.quiet);
    let mut integrator = Integrator::new(info.scheme, dt, n);
    let (mut state, first) = match resume {
        Some(ck) => resumed_state(ck, info.scheme, n, dt)?,
        None => {
            let s = integrator.start(sys, vec![0.0; n], &vec![0.0; n]);
            for c in cases.iter_mut() {
                c.rec.push(-1, &s.u_prev)?;
            }
            (s, 1)
        }
    };
    let resumed_from_step = (first > 1).then_some(first - 1);
    let mut snaps = snapshots_of(spec, info, cases)?;
    if let Some(sn) = snaps.as_mut() {
        sn.after_step(first - 1, &state.u, &state.u_prev)?;
    }
    let mut work = vec![
        0.0;
        if cases.iter().any(|c| c.energy.is_some()) {
            n
        } else {
            0
        }
    ];
    let mut last_checkpoint = Instant::now();
    let mut failure = None;
    for step_no in first..=steps {
        if let Err(StepError::Diverged {
            step, dof, value, ..
        }) = integrator.step(sys, &mut state)
        {
            failure = Some(diverged(info, cases.len(), step, dof, value, state.t));
            break;
        }
        for c in cases.iter_mut() {
            c.rec.push(step_no as i64 - 1, &state.u_prev)?;
        }
        if let Some(sn) = snaps.as_mut() {
            sn.after_step(step_no, &state.u, &state.u_prev)?;
        }
        sample_energy(sys, cases, &state, dt, &mut work)?;
        let o = &spec.output;
        let due = (o.checkpoint_every > 0 && step_no % o.checkpoint_every == 0)
            || (o.checkpoint_minutes > 0.0
                && last_checkpoint.elapsed().as_secs_f64() >= 60.0 * o.checkpoint_minutes);
        let interrupt = opts
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed));
        if (due || interrupt) && step_no < steps {
            checkpoint(spec, info, cases, &state).write(&info.out)?;
            last_checkpoint = Instant::now();
            if interrupt {
                failure = Some(RunError::Interrupted {
                    step: state.step,
                    t: state.t,
                    steps,
                    out: info.out.clone(),
                });
                break;
            }
        }
        if opts.abort_after_step == Some(step_no) {
            // A simulated crash (tests of checkpoint and resume): no clean-up at all.
            std::process::abort();
        }
        if step_no % 16 == 0 {
            bar.set_position(step_no);
        }
    }
    bar.finish_and_clear();
    let seconds = t0.elapsed().as_secs_f64();
    let snapshots = snaps.as_mut().map(|s| s.finish()).transpose()?;
    Ok(Stepped {
        state,
        failure,
        resumed_from_step,
        snapshots,
        seconds,
    })
}

/// The state saved in a checkpoint, and the first step after it.
fn resumed_state(
    ck: Checkpoint,
    scheme: Scheme,
    n: usize,
    dt: f64,
) -> Result<(State, u64), RunError> {
    let rates = if scheme == Scheme::CentralDifference {
        0
    } else {
        n
    };
    if ck.u.len() != n || ck.u_prev.len() != n || ck.v.len() != rates || ck.a.len() != rates {
        return Err(crate::checkpoint::refuse(
            "the checkpoint's state does not fit the scene".into(),
        ));
    }
    let step = ck.step;
    let state = State {
        u_prev: ck.u_prev,
        u: ck.u,
        v: ck.v,
        a: ck.a,
        t: step as f64 * dt,
        step,
    };
    Ok((state, step + 1))
}

/// The snapshot writer of the run (none without `output.snapshot_every`/`snapshot_times`).
fn snapshots_of(
    spec: &SceneSpec,
    info: &RunInfo,
    cases: &[CaseRun],
) -> Result<Option<snapshots::Snapshots>, RunError> {
    let snapshot_cases: Vec<snapshots::SnapshotCase<'_>> = cases
        .iter()
        .map(|c| snapshots::SnapshotCase {
            dir: c.dir.clone(),
            loads: &c.spec.loads,
            receivers: &c.snapped,
        })
        .collect();
    snapshots::Snapshots::new(
        spec,
        &info.particles,
        &snapshot_cases,
        info.dt,
        info.steps.saturating_sub(1),
    )
}

/// Where the state diverged: unknown `dof` of the k interleaved load cases.
fn diverged(info: &RunInfo, k: usize, step: u64, dof: usize, value: f64, t: f64) -> RunError {
    let unknown = dof / k;
    let a = unknown / 3;
    let x = info.particles.positions[a];
    RunError::Diverged {
        step,
        t,
        particle: a,
        component: unknown % 3,
        position: [x.x, x.y, x.z],
        value,
        out: info.out.clone(),
    }
}

/// The energy of every load case whose log is due at this step.
fn sample_energy(
    sys: &OperatorSystem<'_>,
    cases: &mut [CaseRun],
    state: &State,
    dt: f64,
    work: &mut [f64],
) -> Result<(), RunError> {
    if !cases
        .iter()
        .any(|c| c.energy.as_ref().is_some_and(|e| e.due(state.step)))
    {
        return Ok(());
    }
    // Central differences' energy pairs uⁿ⁺¹ with A uⁿ, generalized-α's A uⁿ⁺¹.
    let u = if state.v.is_empty() {
        &state.u_prev
    } else {
        &state.u
    };
    sys.apply(u, work);
    let k = cases.len();
    for (q, c) in cases.iter_mut().enumerate() {
        if let Some(e) = c.energy.as_mut() {
            if e.due(state.step) {
                e.sample(work, state, dt, k, q)?;
            }
        }
    }
    Ok(())
}

/// The checkpoint of the run at `state`.
fn checkpoint(spec: &SceneSpec, info: &RunInfo, cases: &[CaseRun], state: &State) -> Checkpoint {
    Checkpoint {
        scene_hash: scene_hash(spec),
        operator_key: info.key.0,
        base_dir: info.base_dir.clone(),
        dt: info.dt,
        step: state.step,
        u_prev: state.u_prev.clone(),
        u: state.u.clone(),
        v: state.v.clone(),
        a: state.a.clone(),
        recorders: cases.iter().map(|c| c.rec.state()).collect(),
        energy: cases
            .iter()
            .map(|c| c.energy.as_ref().map(|e| e.state()))
            .collect(),
    }
}

fn progress_bar(steps: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(steps),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "  stepping [{bar:40}] {pos}/{len} steps, {per_sec}, eta {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}
