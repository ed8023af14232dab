//! The operators of `galerkin` for a whole scene (crate::galerkin): the operator set of
//! `spm export` and the patch tests, the run operators, and the traction forcing of a
//! uniform stress. [`crate::formulation`] calls these for `galerkin`.

use super::boundary::{dashpots, traction_forcing, traction_trace};
use super::mass::{lumped_points, transmitting_points, weights, Reciprocal};
use super::shape::{interpolation_rows, Rk};
use super::strains::{assemble_in, assemble_system_in, Assembled, SystemTarget};
use crate::discretization::AssemblyError;
use crate::kernel::Kernel;
use crate::operator_set::OperatorSet;
use crate::run_operators::RunOperators;
use crate::weights::Weights;
use spm_core::{BlockCsr, ComponentOperator, Mat3, Par, ScalarCsr};
use spm_scene::spec::{BoundarySection, DeconvolutionMethod, SceneSpec};
use spm_scene::Particles;
use std::time::Instant;

/// The `galerkin` operator set (crate::galerkin): `stiffness` is −K (so that, as for the
/// paper, ρ ü = V⁻¹·stiffness·u + …), `boundary` is empty (the free surface is natural),
/// `system` is L = −V⁻¹K, `traction` the trace of [`crate::galerkin::traction_trace`],
/// `deconvolution` the interpolation rows ψ_I(x_a) when `deconvolution.method = interpolate`.
pub(crate) fn operator_set(
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    spec: &SceneSpec,
    par: Par,
) -> Result<OperatorSet, AssemblyError> {
    let t1 = Instant::now();
    let weights = weights(particles, kernel);
    let t2 = Instant::now();
    let (g, dashpot) = assemble_for_scene(spec, particles, kernel, h, par)?;
    let n = particles.len();
    let stiffness = BlockCsr::from_rows(
        n,
        (0..n)
            .map(|a| g.stiffness.row(a).map(|(j, m)| (j as u32, -m)).collect())
            .collect(),
    );
    let filter = filter_for_scene(spec, particles, kernel, h, &weights, par)?;
    let deconvolution = match spec.deconvolution.method {
        DeconvolutionMethod::Interpolate => Some(interpolation_rows(
            particles,
            kernel,
            h,
            &(0..n).collect::<Vec<_>>(),
            Rk::of(spec),
        )?),
        _ => None,
    };
    let traction = traction_trace(particles, kernel, h, Rk::of(spec), &spec.boundary)?;

    let t3 = Instant::now();
    Ok(OperatorSet {
        h,
        weights,
        stiffness,
        boundary: BlockCsr::from_rows(n, vec![Vec::new(); n]),
        system: g.system,
        traction,
        filter: filter.map(ComponentOperator::Scalar),
        deconvolution,
        dashpot,
        dirichlet: None,
        seconds: [0.0, (t2 - t1).as_secs_f64(), (t3 - t2).as_secs_f64()],
    })
}

/// The `galerkin` run operators: L = −V⁻¹K (into `target`), the cell-volume weights, Φ when
/// asked, the nodal dashpots (crate::galerkin).
pub(crate) fn run_operators(
    spec: &SceneSpec,
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    target: SystemTarget,
    par: Par,
) -> Result<RunOperators, AssemblyError> {
    let t0 = Instant::now();
    let weights = weights(particles, kernel);
    let filter =
        filter_for_scene(spec, particles, kernel, h, &weights, par)?.map(ComponentOperator::Scalar);
    let t1 = Instant::now();
    let (g, dashpot) = for_scene(spec, particles, kernel, h, Some(target), par)?;
    let t2 = Instant::now();
    Ok(RunOperators {
        h,
        particles: particles.len(),
        weights,
        system: g.system,
        stepping: g.stepping,
        filter,
        dashpot,
        prescribed: None,
        seconds: [0.0, (t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64()],
        extreme: None,
    })
}

/// The forcing per unit volume of the tractions σ n of a uniform stress σ on the six faces:
/// Σ over the faces of (1/V_I) ∫_face ψ_I σ n dS, each face with its own normal
/// ([`traction_forcing`]), times the reciprocal-mass factor when γ > 0 (the
/// constant-strain patch test's forcing).
pub fn stress_forcing(
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    rk: Rk,
    sigma: &Mat3,
    faces: &BoundarySection,
) -> Result<Vec<f64>, AssemblyError> {
    let mut y = vec![0.0; 3 * p.len()];
    for face in spm_scene::Face::ALL {
        let (u, v) = spm_scene::surface::tangential_axes(face);
        let rect = spm_scene::surface::FaceRect {
            u: [p.domain.min[u], p.domain.max[u]],
            v: [p.domain.min[v], p.domain.max[v]],
        };
        let t = sigma * face.normal();
        let f = traction_forcing(p, kernel, h, face, &rect, &|_| t, rk)?;
        for (a, b) in y.iter_mut().zip(&f) {
            *a += b;
        }
    }
    if rk.gamma > 0.0 {
        let fixed = transmitting_points(p, faces);
        y = Reciprocal::new(p, rk.gamma, &fixed).apply(&y);
    }
    Ok(y)
}

/// K and L of a scene's particles with its `[formulation]` options (the reciprocal mass off
/// its transmitting faces), and the dashpots when a face is transmitting: what a run and a
/// full operator set both build.
pub fn assemble_for_scene(
    spec: &spm_scene::SceneSpec,
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    par: Par,
) -> Result<(Assembled, Option<Vec<f64>>), AssemblyError> {
    for_scene(spec, p, kernel, h, None, par)
}

/// [`assemble_for_scene`], with K (`system_only` `None`) or without it: a run steps with L
/// alone, which is then assembled into its target without ever holding the whole of K.
fn for_scene(
    spec: &spm_scene::SceneSpec,
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    system_only: Option<SystemTarget>,
    par: Par,
) -> Result<(Assembled, Option<Vec<f64>>), AssemblyError> {
    let field = spec.material_field()?;
    let fixed = lumped_points(spec, p)?;
    let rk = Rk::of(spec);
    let g = match system_only {
        None => assemble_in(p, kernel, h, &field, rk, &fixed, par)?,
        Some(t) => assemble_system_in(p, kernel, h, &field, rk, &fixed, t, par)?,
    };
    let dashpot = spec
        .boundary
        .any_dashpots()
        .then(|| dashpots(p, &spec.boundary, &field));
    let dashpot = crate::boundary::with_layer_damping(spec, p, dashpot)?;
    Ok((g, dashpot))
}

/// The filter Φ of eq. (35) on a `galerkin` scene's particles and cell volumes, when
/// `filter.alpha > 0` (not needed for stability; available as for the paper).
pub fn filter_for_scene(
    spec: &spm_scene::SceneSpec,
    p: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    weights: &Weights,
    par: Par,
) -> Result<Option<ScalarCsr>, AssemblyError> {
    if spec.filter.alpha <= 0.0 {
        return Ok(None);
    }
    let neighbors = spm_scene::Neighbors::build(&p.positions, kernel.support() * h, par);
    let d = crate::discretization::Discretization {
        particles: p,
        neighbors: &neighbors,
        kernel,
        h,
        material: spec.material()?,
        formulation: spec.formulation,
    };
    Ok(Some(crate::paper::filter::filter(
        &d,
        weights,
        spec.filter.alpha,
        par,
    )))
}
