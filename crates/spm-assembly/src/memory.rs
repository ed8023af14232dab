//! What assembling a scene needs, estimated before anything is allocated, and the refusal of
//! a scene whose operators would not fit ([`check_memory_limit`]).

use crate::discretization::{AssemblyError, AssemblyParams};
use crate::formulation::formulation;
use crate::kernel::{kernel_of, Kernel};
use spm_core::memory::available_memory;
use spm_scene::SceneSpec;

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
    let radius =
        formulation(spec.formulation.variant).coupling_radius(&spec.formulation, support, dx);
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
