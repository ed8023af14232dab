//! The operators of the paper's formulation (and of `difference`) for a whole scene: each
//! operator of [`crate::operators`], the weights, the dashpots and prescribed points of the
//! boundary, all on the unfolded particle set when the scene has symmetry planes, then
//! folded onto the real particles. [`crate::formulation`] calls these for `paper` and
//! `difference`.

use crate::boundary::symmetry::{self as sym, evaluation_set};
use crate::boundary::{self as bc};
use crate::discretization::{AssemblyError, Discretization};
use crate::kernel::Kernel;
use crate::operator_set::{Dirichlet, OperatorSet};
use crate::paper::stiffness::{self, Diagonal};
use crate::paper::{deconvolution, filter};
use crate::run_operators::RunOperators;
use crate::weights::Weights;
use spm_core::{BlockCsr, ComponentOperator, Material, Par, ScalarCsr};
use spm_scene::spec::{BoundarySection, DeconvolutionMethod, FaceType, SceneSpec};
use spm_scene::symmetry::{unfold, Unfolded};
use spm_scene::{Neighbors, Particles};
use std::time::Instant;

/// The paper's (or `difference`'s) operators of `particles` with the scene's boundary types,
/// filter and de-convolution settings (every row of D; a run computes only its receivers'
/// rows, [`crate::LocalContext::deconvolution_rows`]). With symmetry planes, the operators
/// are those of the unfolded scene folded onto `particles` (`spm_scene::symmetry`).
pub(crate) fn operator_set(
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    material: Material,
    spec: &SceneSpec,
    diagonal: Diagonal,
    par: Par,
) -> Result<OperatorSet, AssemblyError> {
    let planes = spm_scene::symmetry::planes(&particles.domain, &spec.boundary)?;
    if planes.is_empty() {
        let raw = assemble_raw(
            particles,
            None,
            &spec.boundary,
            kernel,
            h,
            material,
            spec,
            diagonal,
            par,
        );
        return Ok(OperatorSet {
            h,
            weights: raw.weights,
            stiffness: raw.stiffness,
            boundary: raw.boundary,
            system: raw.system,
            traction: ComponentOperator::Scalar(raw.traction),
            filter: raw.filter.map(ComponentOperator::Scalar),
            deconvolution: raw.deconvolution.map(ComponentOperator::Scalar),
            dashpot: bc::with_layer_damping(spec, particles, raw.dashpot)?,
            dirichlet: raw.dirichlet,
            seconds: raw.seconds,
        });
    }
    let u = unfold(particles, &spec.boundary, kernel.support() * h)?;
    let raw = assemble_raw(
        &u.particles,
        Some(&u),
        &u.faces,
        kernel,
        h,
        material,
        spec,
        diagonal,
        par,
    );
    let t = Instant::now();
    let n = u.n_real;
    let mut weights = raw.weights;
    weights.truncate(n);
    let dirichlet = raw.dirichlet.map(|d| {
        let keep: Vec<usize> = (0..d.points.len()).filter(|&i| d.points[i] < n).collect();
        Dirichlet {
            points: keep.iter().map(|&i| d.points[i]).collect(),
            factors: d
                .factors
                .iter()
                .map(|f| keep.iter().map(|&i| f[i]).collect())
                .collect(),
        }
    });
    let mut ops = OperatorSet {
        h,
        weights,
        stiffness: sym::fold_block(&raw.stiffness, &u),
        boundary: sym::fold_block(&raw.boundary, &u),
        system: sym::fold_block(&raw.system, &u),
        traction: ComponentOperator::Diagonal(sym::fold_traction(&raw.traction, &u, particles)),
        filter: raw
            .filter
            .map(|f| ComponentOperator::Diagonal(sym::fold_scalar(&f, &u))),
        deconvolution: raw
            .deconvolution
            .map(|f| ComponentOperator::Diagonal(sym::fold_scalar(&f, &u))),
        dashpot: bc::with_layer_damping(
            spec,
            particles,
            raw.dashpot.map(|mut c| {
                c.truncate(3 * n);
                c
            }),
        )?,
        dirichlet,
        seconds: raw.seconds,
    };
    ops.seconds[2] += t.elapsed().as_secs_f64();
    Ok(ops)
}

/// The operators of one particle set before any folding.
struct Raw {
    weights: Weights,
    stiffness: BlockCsr,
    boundary: BlockCsr,
    system: BlockCsr,
    traction: ScalarCsr,
    filter: Option<ScalarCsr>,
    deconvolution: Option<ScalarCsr>,
    dashpot: Option<Vec<f64>>,
    dirichlet: Option<Dirichlet>,
    seconds: [f64; 3],
}

#[allow(clippy::too_many_arguments)]
fn assemble_raw(
    particles: &Particles,
    unfolded: Option<&Unfolded>,
    faces: &BoundarySection,
    kernel: &dyn Kernel,
    h: f64,
    material: Material,
    spec: &SceneSpec,
    diagonal: Diagonal,
    par: Par,
) -> Raw {
    let t0 = Instant::now();
    let neighbors = Neighbors::build(&particles.positions, kernel.support() * h, par);
    let t1 = Instant::now();
    let d = Discretization {
        particles,
        neighbors: &neighbors,
        kernel,
        h,
        material,
        formulation: spec.formulation,
    };
    // A mirror particle's weights are its source's (its own neighbourhood is cut off at the
    // edge of the mirror layer; by symmetry the source's is the right one).
    let weights = Weights::compute_with_images(&d, unfolded.map(|u| &u.source[..]), par);
    let t2 = Instant::now();
    let stiffness = stiffness::stiffness(&d, &weights, par);
    let boundary = stiffness::boundary(&d, &weights, par);
    let system = stiffness::system(&d, &weights, diagonal, par);
    let traction = stiffness::traction(&d, &weights, par);
    let filter =
        (spec.filter.alpha > 0.0).then(|| filter::filter(&d, &weights, spec.filter.alpha, par));
    let deconvolution = match spec.deconvolution.method {
        DeconvolutionMethod::None | DeconvolutionMethod::Interpolate => None,
        // One sweep of eq. (38); S (and so any number of sweeps of either iteration) follows
        // from it: S_aa = 1/D_aa, S_ab = −D_ab/D_aa.
        DeconvolutionMethod::Eq38 | DeconvolutionMethod::VanCittert => {
            Some(deconvolution::deconvolution(&d, &weights, None, par))
        }
    };
    let dashpot = faces.any_dashpots().then(|| {
        let lumped = bc::lumped_boundary_weight(&d, &weights, par);
        bc::dashpots(&d, faces, &lumped)
    });
    let dirichlet = faces.any(FaceType::Fixed).then(|| {
        let points = bc::prescribed_points(&d, faces);
        let factors = spec
            .displacements
            .iter()
            .map(|g| {
                let mut on_face = vec![false; particles.len()];
                for &a in &particles.boundary {
                    on_face[a] = particles.facets_of(a).iter().any(|f| f.face == g.face);
                }
                bc::eq30_factors(&d, &weights, &points, &on_face)
            })
            .collect();
        Dirichlet { points, factors }
    });
    let t3 = Instant::now();
    Raw {
        weights,
        stiffness,
        boundary,
        system,
        traction,
        filter,
        deconvolution,
        dashpot,
        dirichlet,
        seconds: [
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            (t3 - t2).as_secs_f64(),
        ],
    }
}

/// The paper's (or `difference`'s) [`RunOperators`]: L, Φ when the scene filters, the
/// dashpots and prescribed points when a face asks for them, folded over symmetry planes.
pub(crate) fn run_operators(
    spec: &SceneSpec,
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    diagonal: Diagonal,
    par: Par,
) -> Result<RunOperators, AssemblyError> {
    let t0 = Instant::now();
    let u = evaluation_set(spec, particles, kernel.support() * h)?;
    let set = u.as_ref().map_or(particles, |u| &u.particles);
    let faces = u.as_ref().map_or(spec.boundary, |u| u.faces);
    let neighbors = Neighbors::build(&set.positions, kernel.support() * h, par);
    let t1 = Instant::now();
    let d = Discretization {
        particles: set,
        neighbors: &neighbors,
        kernel,
        h,
        material: spec.material()?,
        formulation: spec.formulation,
    };
    let mut weights = Weights::compute_with_images(&d, u.as_ref().map(|u| &u.source[..]), par);
    let t2 = Instant::now();
    let system = stiffness::system(&d, &weights, diagonal, par);
    let filter =
        (spec.filter.alpha > 0.0).then(|| filter::filter(&d, &weights, spec.filter.alpha, par));
    let dashpot = faces.any_dashpots().then(|| {
        let lumped = bc::lumped_boundary_weight(&d, &weights, par);
        bc::dashpots(&d, &faces, &lumped)
    });
    let n = particles.len();
    let prescribed = faces.any(FaceType::Fixed).then(|| {
        bc::prescribed_points(&d, &faces)
            .into_iter()
            .filter(|&a| a < n)
            .collect()
    });
    let (system, filter, dashpot) = match &u {
        None => (system, filter.map(ComponentOperator::Scalar), dashpot),
        Some(u) => {
            weights.truncate(n);
            (
                sym::fold_block(&system, u),
                filter.map(|f| ComponentOperator::Diagonal(sym::fold_scalar(&f, u))),
                dashpot.map(|mut c| {
                    c.truncate(3 * n);
                    c
                }),
            )
        }
    };
    let dashpot = bc::with_layer_damping(spec, particles, dashpot)?;
    let t3 = Instant::now();
    Ok(RunOperators {
        h,
        particles: n,
        weights,
        system,
        stepping: None,
        filter,
        dashpot,
        prescribed,
        seconds: [
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            (t3 - t2).as_secs_f64(),
        ],
        extreme: None,
    })
}
