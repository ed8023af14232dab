//! The entry points: a scene's particles and every operator it needs ([`assemble_scene`]),
//! or only what a run steps with ([`assemble_run`]), after the memory check; the scene's
//! formulation ([`crate::formulation`]) says what is assembled.

use crate::discretization::{AssemblyError, AssemblyParams};
use crate::formulation::formulation;
use crate::galerkin::SystemTarget;
use crate::kernel::Kernel;
use crate::memory::check_memory;
use crate::operator_set::OperatorSet;
use crate::run_operators::RunOperators;
use spm_core::{Material, Par};
use spm_scene::{Particles, SceneSpec};

/// Builds the scene's particles and assembles every operator the scene needs (the filter
/// only when `filter.alpha > 0`, D only when de-convolution is on), after checking the
/// memory estimate.
pub fn assemble_scene(
    spec: &SceneSpec,
    params: AssemblyParams,
) -> Result<(Particles, OperatorSet), AssemblyError> {
    let (kernel, h) = check_memory(spec, &params, SystemTarget::Blocks)?;
    let particles = spec.particles()?;
    let ops = assemble(
        &particles,
        kernel.as_ref(),
        h,
        spec.material()?,
        spec,
        params.par,
    )?;
    Ok((particles, ops))
}

/// Assembles the operators of `particles` with the scene's formulation, boundary types,
/// filter and de-convolution settings (every row of D; a run computes only its receivers'
/// rows, [`crate::LocalContext::deconvolution_rows`]). With symmetry planes, the operators
/// are those of the unfolded scene folded onto `particles` (`spm_scene::symmetry`).
pub fn assemble(
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    material: Material,
    spec: &SceneSpec,
    par: Par,
) -> Result<OperatorSet, AssemblyError> {
    formulation(spec.formulation.variant).operator_set(particles, kernel, h, material, spec, par)
}

/// Builds the scene's particles and its [`RunOperators`] (only the parts the scene uses).
pub fn assemble_run(
    spec: &SceneSpec,
    params: AssemblyParams,
) -> Result<(Particles, RunOperators), AssemblyError> {
    assemble_run_into(spec, params, SystemTarget::Blocks)
}

/// [`assemble_run`], L written into `target`: with [`SystemTarget::Stencil`] a formulation
/// that streams L (`galerkin`) writes it straight into [`RunOperators::stepping`] and leaves
/// `system` empty (L is never held as blocks); the memory check is then the stencil
/// assembly's ([`crate::memory::memory_estimate_into`]).
pub fn assemble_run_into(
    spec: &SceneSpec,
    params: AssemblyParams,
    target: SystemTarget,
) -> Result<(Particles, RunOperators), AssemblyError> {
    let (kernel, h) = check_memory(spec, &params, target)?;
    let particles = spec.particles()?;
    let ops = formulation(spec.formulation.variant).run_operators(
        spec,
        &particles,
        kernel.as_ref(),
        h,
        target,
        params.par,
    )?;
    Ok((particles, ops))
}
