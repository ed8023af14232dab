use crate::kernel::{kernel_of, Kernel};
use crate::{
    boundary_conditions as bc, deconvolution, filter, operators, symmetry as sym, Weights,
};
use spm_core::memory::available_memory;
use spm_core::{BlockCsr, ComponentOperator, Material, Par, ScalarCsr};
use spm_scene::spec::{BoundarySection, DeconvolutionMethod, FaceType, Formulation};
use spm_scene::{Neighbors, Particles, SceneError, SceneSpec};
use std::time::Instant;

/// Everything an operator is evaluated from.
#[derive(Clone, Copy)]
pub struct Discretization<'a> {
    pub particles: &'a Particles,
    pub neighbors: &'a Neighbors,
    pub kernel: &'a dyn Kernel,
    /// Smoothing length h.
    pub h: f64,
    pub material: Material,
    pub formulation: Formulation,
}

impl Discretization<'_> {
    /// Support radius R = support·h (2h for the cubic spline).
    pub fn support_radius(&self) -> f64 {
        self.kernel.support() * self.h
    }
}

/// How to assemble.
#[derive(Clone, Copy, Debug)]
pub struct AssemblyParams {
    pub par: Par,
    /// Refuse to assemble when the estimated bytes exceed this; `None`: the machine's
    /// available memory (`MemAvailable` of /proc/meminfo), no limit where that is unknown.
    pub memory_limit: Option<u64>,
}

impl Default for AssemblyParams {
    fn default() -> Self {
        Self {
            par: Par::Rayon,
            memory_limit: None,
        }
    }
}

/// The displacement boundary (eq. 30): the prescribed points and, for each entry of the
/// scene's `[[displacements]]`, the eq. (30) factor of every prescribed point.
#[derive(Clone, Debug, PartialEq)]
pub struct Dirichlet {
    /// Particles on a `fixed` face, increasing.
    pub points: Vec<usize>,
    /// `factors[k][i]`: u at `points[i]` += `factors[k][i]` · g_k(t) for displacement entry k.
    pub factors: Vec<Vec<f64>>,
}

/// A failed assembly.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AssemblyError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The operators would not fit: the estimate and the limit, in bytes.
    #[error(
        "the operators of this scene need about {:.2} GB (estimate: {particles} particles, \
         about {pairs_per_particle:.0} neighbours each), above the limit of {:.2} GB; \
         reduce lattice.n or kernel.h_over_dx",
        *estimate as f64 / 1e9, *limit as f64 / 1e9
    )]
    TooLarge {
        estimate: u64,
        limit: u64,
        particles: u64,
        pairs_per_particle: f64,
    },
}

/// The assembled operators of one geometry (see the crate docs for shapes and equations).
#[derive(Clone, Debug)]
pub struct OperatorSet {
    /// Smoothing length h.
    pub h: f64,
    pub weights: Weights,
    /// K·V (eq. 21), 3N × 3N.
    pub stiffness: BlockCsr,
    /// Γ·A (eq. 22), 3N × 3N.
    pub boundary: BlockCsr,
    /// L = α(K·V + Γ·A), 3N × 3N.
    pub system: BlockCsr,
    /// Traction trace B (eq. 19), N × N_boundary.
    pub traction: ComponentOperator,
    /// Filter Φ (eq. 35), when the scene filters (α_f > 0).
    pub filter: Option<ComponentOperator>,
    /// De-convolution D (eq. 38), when the scene de-convolves.
    pub deconvolution: Option<ComponentOperator>,
    /// Dashpot coefficients per unit mass, 3N (eqs. 31–34), when a face is transmitting.
    pub dashpot: Option<Vec<f64>>,
    /// Prescribed displacements (eq. 30), when a face is fixed.
    pub dirichlet: Option<Dirichlet>,
    /// Seconds spent: neighbours, weights, operators.
    pub seconds: [f64; 3],
}

/// An estimate of the bytes that assembling a lattice of `dims` points with spacing
/// `spacing` and support radius `radius` needs, made before anything is allocated.
///
/// Pairs per particle are taken as the lattice points in the support ball, `4/3 π R³ / ΔV + 1`
/// (capped by N); each pair costs 4 B of neighbour index, 76 B in each of K·V and L (a block
/// and its column) and 12 B in each scalar N × N operator; the pairs of the boundary term and
/// the traction trace scale with the boundary points. Intermediate per-row lists can double
/// the peak of the largest operator, which the factor 2 on one block operator accounts for.
pub fn estimate_bytes(dims: [usize; 3], spacing: [f64; 3], radius: f64) -> (u64, f64) {
    let n = dims.iter().map(|&d| d as f64).product::<f64>();
    let interior = dims
        .iter()
        .map(|&d| d.saturating_sub(2) as f64)
        .product::<f64>();
    let nb = n - interior;
    let cell: f64 = spacing.iter().product();
    let ball = (4.0 / 3.0 * std::f64::consts::PI * radius.powi(3) / cell + 1.0).min(n);
    let pairs = n * ball;
    let boundary_pairs = nb * ball;
    let bytes =
        pairs * (4.0 + 3.0 * 76.0 + 2.0 * 12.0) + boundary_pairs * (76.0 + 12.0) + n * 200.0;
    (bytes as u64, ball)
}

/// What assembling a scene is expected to need, computed before anything is allocated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// Bytes ([`estimate_bytes`]).
    pub bytes: u64,
    pub particles: u64,
    /// Blocks per row of L assumed: the lattice points within `radius`.
    pub pairs_per_particle: f64,
    /// Coupling radius of L: the kernel's support for the paper's formulation; twice it for
    /// galerkin (two shape functions meet in a sub-cell), plus one spacing with the
    /// reciprocal mass (its Laplacian couples face neighbours).
    pub radius: f64,
}

/// The memory estimate of `spec` (validated first).
pub fn memory_estimate(spec: &SceneSpec) -> Result<MemoryEstimate, AssemblyError> {
    spec.validate()?;
    let (dims, spacing, dx) = spec.lattice_geometry()?;
    let support = kernel_of(spec.kernel.kind).support() * spec.kernel.h_over_dx * dx;
    let radius = match spec.formulation.variant {
        spm_scene::spec::Variant::Galerkin => {
            2.0 * support
                + if spec.formulation.reciprocal_mass > 0.0 {
                    dx
                } else {
                    0.0
                }
        }
        _ => support,
    };
    let (bytes, ball) = estimate_bytes(dims, spacing, radius);
    Ok(MemoryEstimate {
        bytes,
        particles: dims.iter().map(|&d| d as u64).product(),
        pairs_per_particle: ball,
        radius,
    })
}

/// Validates the scene and refuses it when its estimated operator bytes exceed the limit
/// (`params.memory_limit`, else the machine's available memory), before anything is
/// allocated; returns the estimate.
pub fn check_memory_limit(
    spec: &SceneSpec,
    params: &AssemblyParams,
) -> Result<MemoryEstimate, AssemblyError> {
    let est = memory_estimate(spec)?;
    let limit = params.memory_limit.or_else(available_memory);
    if let Some(limit) = limit {
        if est.bytes > limit {
            return Err(AssemblyError::TooLarge {
                estimate: est.bytes,
                limit,
                particles: est.particles,
                pairs_per_particle: est.pairs_per_particle,
            });
        }
    }
    Ok(est)
}

/// [`check_memory_limit`], then the kernel and h.
pub(crate) fn check_memory(
    spec: &SceneSpec,
    params: &AssemblyParams,
) -> Result<(Box<dyn Kernel>, f64), AssemblyError> {
    check_memory_limit(spec, params)?;
    let (_, _, dx) = spec.lattice_geometry()?;
    Ok((kernel_of(spec.kernel.kind), spec.kernel.h_over_dx * dx))
}

/// Builds the scene's particles and assembles every operator the scene needs (the filter
/// only when `filter.alpha > 0`, D only when de-convolution is on), after checking the
/// memory estimate.
pub fn assemble_scene(
    spec: &SceneSpec,
    params: AssemblyParams,
) -> Result<(Particles, OperatorSet), AssemblyError> {
    let (kernel, h) = check_memory(spec, &params)?;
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
/// rows, [`crate::LocalContext::deconvolution_rows`]).
/// With symmetry planes, the operators are those of the unfolded scene folded onto
/// `particles` (`spm_scene::symmetry`).
pub fn assemble(
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    material: Material,
    spec: &SceneSpec,
    par: Par,
) -> Result<OperatorSet, AssemblyError> {
    if spec.formulation.variant == spm_scene::spec::Variant::Galerkin {
        return assemble_galerkin(particles, kernel, h, spec, par);
    }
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
            dashpot: raw.dashpot,
            dirichlet: raw.dirichlet,
            seconds: raw.seconds,
        });
    }
    let u = spm_scene::symmetry::unfold(particles, &spec.boundary, kernel.support() * h)?;
    let raw = assemble_raw(
        &u.particles,
        Some(&u),
        &u.faces,
        kernel,
        h,
        material,
        spec,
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
        dashpot: raw.dashpot.map(|mut c| {
            c.truncate(3 * n);
            c
        }),
        dirichlet,
        seconds: raw.seconds,
    };
    ops.seconds[2] += t.elapsed().as_secs_f64();
    Ok(ops)
}

/// The `galerkin` operator set (crate::galerkin): `stiffness` is −K (so that, as for the
/// paper, ρ ü = V⁻¹·stiffness·u + …), `boundary` is empty (the free surface is natural),
/// `system` is L = −V⁻¹K, `traction` the trace of [`crate::galerkin::traction_trace`],
/// `deconvolution` the interpolation rows ψ_I(x_a) when `deconvolution.method = interpolate`.
fn assemble_galerkin(
    particles: &Particles,
    kernel: &dyn Kernel,
    h: f64,
    spec: &SceneSpec,
    par: Par,
) -> Result<OperatorSet, AssemblyError> {
    use crate::galerkin;
    let t1 = Instant::now();
    let weights = galerkin::weights(particles, kernel);
    let t2 = Instant::now();
    let (g, dashpot) = galerkin::assemble_for_scene(spec, particles, kernel, h, par)?;
    let n = particles.len();
    let stiffness = BlockCsr::from_rows(
        n,
        (0..n)
            .map(|a| g.stiffness.row(a).map(|(j, m)| (j as u32, -m)).collect())
            .collect(),
    );
    let filter = galerkin::filter_for_scene(spec, particles, kernel, h, &weights, par)?;
    let deconvolution = match spec.deconvolution.method {
        DeconvolutionMethod::Interpolate => Some(galerkin::interpolation_rows(
            particles,
            kernel,
            h,
            &(0..n).collect::<Vec<_>>(),
            galerkin::Rk::of(&spec.formulation),
        )?),
        _ => None,
    };
    let traction =
        galerkin::traction_trace(particles, kernel, h, galerkin::Rk::of(&spec.formulation))?;

    let t3 = Instant::now();
    Ok(OperatorSet {
        h,
        weights,
        stiffness,
        boundary: BlockCsr::from_rows(n, vec![Vec::new(); n]),
        system: g.system,
        traction: ComponentOperator::Scalar(traction),
        filter: filter.map(ComponentOperator::Scalar),
        deconvolution: deconvolution.map(ComponentOperator::Scalar),
        dashpot,
        dirichlet: None,
        seconds: [0.0, (t2 - t1).as_secs_f64(), (t3 - t2).as_secs_f64()],
    })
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
    unfolded: Option<&spm_scene::symmetry::Unfolded>,
    faces: &BoundarySection,
    kernel: &dyn Kernel,
    h: f64,
    material: Material,
    spec: &SceneSpec,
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
    let stiffness = operators::stiffness(&d, &weights, par);
    let boundary = operators::boundary(&d, &weights, par);
    let system = operators::system(&d, &weights, par);
    let traction = operators::traction(&d, &weights, par);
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
    let dashpot = faces.any(FaceType::Transmitting).then(|| {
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
