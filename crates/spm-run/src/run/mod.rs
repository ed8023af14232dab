//! A run in three phases, in the order the data flows: [`prepare`] (scene checks, output
//! directory or checkpoint, operators from the store or assembled, Δt, each load case's
//! forcing, receivers and logs, the pre-run report), [`stepping`] (the time steps and what
//! they record), [`finish`] (reference, receivers' files, figures, `summary.json`).

mod finish;
mod prepare;
mod stepping;

use crate::{OperatorSystem, RunError, RunOptions, Summary};
use spm_assembly::RunOperators;
use spm_scene::spec::{Precision, SceneSpec};
use spm_time::{Scheme, SecondOrderSystem};

/// Runs a scene; outputs go to `opts.out` (with `[[cases]]`, each case's to `OUT/NAME/`).
/// On divergence the receivers recorded so far and a `summary.json` with
/// `status = "diverged"` are kept, and the error says where it happened. With
/// `opts.resume`, continues the run in `opts.out` from its checkpoint, with the scene saved
/// there. A `receivers_file` is read first ([`crate::stations::resolve`], relative to
/// `opts.base_dir`): the run, and its `OUT/scene.toml`, have its stations as receivers; so
/// is a `material.model` ([`SceneSpec::with_model`], its path made absolute there).
pub fn run(spec: &SceneSpec, opts: &RunOptions) -> Result<Summary, RunError> {
    let resolved = crate::stations::resolve(spec, &opts.base_dir)?;
    let resolved = resolved.with_model(&opts.base_dir)?;
    let spec = &resolved;
    let prepare::Prepared {
        mut info,
        mut ops,
        terms,
        mut cases,
        resume,
    } = prepare::prepare(spec, opts)?;
    // The receivers' rows are the operators the run holds besides the stored ones.
    let receiver_rows = info.pre.operator_bytes.saturating_sub(ops.bytes());
    let stepping = stepping_matrix(spec, opts, &mut ops);
    let sys = OperatorSystem::new(&ops, info.rho, &terms, spec.filter.levels, opts.par)
        .with_stepping(stepping);
    let bytes_per_step = bytes_per_step(&sys, &ops, info.scheme);
    info.memory = crate::summary::MemoryReport {
        operators_bytes: ops.bytes() - ops.system.bytes() + sys.system_bytes() + receiver_rows,
        state_bytes: state_bytes(&sys, &terms, info.scheme),
        ..Default::default()
    };
    let stepped = stepping::step_all(spec, opts, &info, &sys, &mut cases, resume)?;
    info.wall.stepping = stepped.seconds;
    finish::finish(spec, info, &cases, stepped, bytes_per_step)
}

/// L in the scene's `operators.storage` and `precision` when that is not the assembled f64
/// blocks. The f64 L is then not read again (Δt_c is measured): it is freed, so the run
/// holds L once, as it steps with it.
fn stepping_matrix(
    spec: &SceneSpec,
    opts: &RunOptions,
    ops: &mut RunOperators,
) -> Option<spm_core::StepMatrix> {
    let f32 = spec.operators.precision == Precision::F32;
    let storage = spec.operators.storage;
    if !f32 && storage == spm_core::Storage::Blocks {
        return None;
    }
    // Assembled straight into the stencil storage, or converted from L's blocks.
    let m = ops
        .stepping
        .take()
        .unwrap_or_else(|| spm_core::StepMatrix::build(&ops.system, storage, f32, opts.par));
    ops.system = spm_core::BlockCsr::empty(ops.system.nrows());
    if !opts.quiet {
        eprintln!(
            "  stepping L: {} ({}), {:.1} MB",
            m.describe(),
            m.summary(),
            m.bytes() as f64 / 1e6
        );
    }
    Some(m)
}

/// Bytes of the stepping state ([`crate::summary::MemoryReport::state_bytes`]): the
/// integrator's levels (uⁿ⁻¹, uⁿ; generalized-α also vⁿ, aⁿ) and its two work vectors over the
/// 3N·k unknowns, the dashpots expanded over the cases, and the loads' forcing entries.
fn state_bytes(
    sys: &OperatorSystem<'_>,
    terms: &[crate::system::CaseTerms],
    scheme: Scheme,
) -> usize {
    let dofs = sys.dofs();
    let levels = if scheme == Scheme::CentralDifference {
        2
    } else {
        4
    };
    let dashpot = sys.dashpot.as_ref().map_or(0, |d| 8 * d.len());
    let forcing: usize = terms
        .iter()
        .flat_map(|t| &t.forcing)
        .map(|f| std::mem::size_of_val(&f.entries[..]))
        .sum();
    8 * dofs * (levels + 2) + dashpot + forcing
}

/// Bytes one step reads and writes at the least ([`Summary::bytes_per_step`]).
fn bytes_per_step(sys: &OperatorSystem<'_>, ops: &RunOperators, scheme: Scheme) -> usize {
    let state = 8 * sys.dofs();
    let filter = ops.filter.as_ref().map_or(0, |f| f.bytes() + 2 * state);
    let alpha = if scheme == Scheme::CentralDifference {
        0
    } else {
        4 * state
    };
    sys.system_bytes() + filter + 5 * state + alpha
}
