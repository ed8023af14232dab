//! What assembling a scene needs, estimated before anything is allocated, and the refusal of
//! a scene whose operators would not fit ([`check_memory_limit`]).

use crate::discretization::{AssemblyError, AssemblyParams};
use crate::formulation::formulation;
use crate::galerkin::SystemTarget;
use crate::kernel::{kernel_of, Kernel};
use spm_core::memory::available_memory;
use spm_scene::spec::Variant;
use spm_scene::SceneSpec;

/// Bytes of the process that do not scale with the scene (the binary, the thread pool):
/// the peak of `spm run` at 3³ and 5³ is 8.6 MB.
pub const BASE_BYTES: f64 = 9e6;

/// Bytes per particle of the per-particle arrays an assembly holds (positions, lattice
/// data, volumes and weights, row pointers, the row factors and reciprocal-mass rows of
/// `galerkin`, the dashpots), measured.
pub const PER_PARTICLE_BYTES: f64 = 300.0;

/// Calls `f` with every lattice offset d with |d · spacing| ≤ radius (to rounding: the
/// neighbour search keeps points at exactly the support radius).
fn offsets_within(spacing: [f64; 3], radius: f64, mut f: impl FnMut([i64; 3])) {
    let limit = radius * radius * (1.0 + 1e-9);
    let reach = [0, 1, 2].map(|k| (radius / spacing[k]).floor() as i64);
    for dz in -reach[2]..=reach[2] {
        for dy in -reach[1]..=reach[1] {
            for dx in -reach[0]..=reach[0] {
                let d = [dx, dy, dz];
                let r2: f64 = (0..3).map(|k| (d[k] as f64 * spacing[k]).powi(2)).sum();
                if r2 <= limit {
                    f(d);
                }
            }
        }
    }
}

/// The ordered pairs (a, b) of lattice points, a included, within `radius`: for each
/// lattice offset d with |d · spacing| ≤ radius, the Π_k (n_k − |d_k|) points a with a + d
/// on the lattice (the jitter-free lattice; the rows near the box's faces have fewer).
pub fn lattice_pairs(dims: [usize; 3], spacing: [f64; 3], radius: f64) -> f64 {
    let mut pairs = 0.0;
    offsets_within(spacing, radius, |d| {
        pairs += (0..3)
            .map(|k| (dims[k] as f64 - d[k].unsigned_abs() as f64).max(0.0))
            .product::<f64>();
    });
    pairs
}

/// What the memory estimate of an assembly needs to know of the scene's formulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AssemblyShape {
    /// The paper's formulation (and `difference`): L and the scalar filter Φ (when `filter`)
    /// over the neighbours within the kernel's support.
    Paper { filter: bool },
    /// `galerkin`: L streamed plane by plane (crate::galerkin::system), the sub-cell
    /// gradients of `split`³ sub-cells per cell over a support radius `support`, with the
    /// particles up to `jitter` spacings off their lattice planes.
    Galerkin {
        support: f64,
        split: usize,
        jitter: f64,
    },
}

/// An estimate of the peak bytes of assembling a run's operators ([`crate::assemble_run`])
/// on a lattice of `dims` points with spacing `spacing`, L coupling points closer than
/// `radius`, made before anything is allocated; with the blocks per interior row of L, taken
/// as the lattice points in the ball, 4/3 π R³ / ΔV + 1 (capped by N).
///
/// The terms, with P_L the pairs of L ([`lattice_pairs`]) and N the particles:
/// - L itself: 76 B a pair (a 3×3 block and its column) and 8 B a row;
/// - the per-particle arrays, [`PER_PARTICLE_BYTES`], and [`BASE_BYTES`];
/// - `paper`: the neighbour lists (4 B a pair) and Φ (12 B a pair) when filtered;
/// - `galerkin`: K's pattern (4 B a pair of K, the pairs within twice the support); and
///   the window of the streamed assembly, per particle of one lattice plane: the sub-cell
///   layers within a support of the plane (split² sub-cells each, 36 B an entry — gradient,
///   particle and holder — with an entry per particle within a support plus half a sub-cell
///   of a face point) and the blocks of K on three planes (72 B a pair of K).
///
/// No per-row lists or second copy of L are held, so there is no factor on L.
///
/// With L written straight into the stencil storage ([`SystemTarget::Stencil`], `galerkin`)
/// L's 76 B a pair become one lattice plane of L (its pattern, the row lists it is gathered
/// from and its blocks: 84 B a pair of the plane), the class marks and assignments (12 B a
/// row) and the explicit rows, taken as the rows within the coupling radius of three faces at
/// once (the corners; the rows along an edge repeat: 76 B a pair), and the classes' blocks,
/// taken as one class per face signature of a row that is not a corner's (an offset, the
/// block in f64 and its padded column copy: 176 B a block).
pub fn estimate_bytes(
    dims: [usize; 3],
    spacing: [f64; 3],
    radius: f64,
    shape: AssemblyShape,
    target: SystemTarget,
) -> (u64, f64) {
    let n = dims.iter().map(|&d| d as f64).product::<f64>();
    let cell: f64 = spacing.iter().product();
    let dx = spacing.iter().cloned().fold(0.0, f64::max);
    let pairs = lattice_pairs(dims, spacing, radius);
    // Blocks per interior row: the lattice points in the support ball.
    let ball = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3) / cell + 1.0;
    let streams_stencil = matches!(
        (shape, target),
        (AssemblyShape::Galerkin { .. }, SystemTarget::Stencil { .. })
    );
    let l_bytes = if streams_stencil {
        let plane = dims[0] as f64 * dims[1] as f64;
        let reach = [0, 1, 2].map(|k| (radius / spacing[k]).ceil().min(dims[k] as f64));
        let corners = 8.0 * reach.iter().product::<f64>();
        // The rows' face signatures (within reach of the low face, of the high face, or
        // of neither, per axis) that are not corners: the classes, each an offset, an f64
        // block and its padded column copy (176 B) per block.
        let signatures: f64 = reach.iter().map(|r| 2.0 * r + 1.0).product();
        let classes = (signatures - corners).clamp(1.0, n);
        pairs / n * (plane * 84.0 + corners.min(n) * 76.0 + classes * 176.0) + n * 12.0
    } else {
        pairs * 76.0
    };
    let mut bytes = l_bytes + n * (8.0 + PER_PARTICLE_BYTES) + BASE_BYTES;
    match shape {
        AssemblyShape::Paper { filter } => {
            bytes += pairs * (4.0 + if filter { 12.0 } else { 0.0 });
        }
        AssemblyShape::Galerkin {
            support,
            split,
            jitter,
        } => {
            let k_pairs = lattice_pairs(dims, spacing, 2.0 * support);
            let plane = dims[0] as f64 * dims[1] as f64;
            let split = split.max(1) as f64;
            let dz = spacing[2];
            let layers = ((2.0 * support / dz + 2.0 * jitter) * split).ceil() + 2.0;
            let reach = support / dx + 0.5 / split;
            let entries = 4.0 / 3.0 * std::f64::consts::PI * reach.powi(3) * dx.powi(3) / cell;
            let window = layers * split * split * entries * 36.0 + 3.0 * k_pairs / n * 72.0;
            bytes += k_pairs * 4.0 + plane * window;
        }
    }
    (bytes as u64, ball.min(n))
}

/// What assembling a scene is expected to need, computed before anything is allocated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// Bytes at the peak of assembling a run's operators ([`estimate_bytes`]).
    pub bytes: u64,
    pub particles: u64,
    /// Blocks per row of L assumed: the lattice points within `radius`.
    pub pairs_per_particle: f64,
    /// Coupling radius of L: the kernel's support for the paper's formulation; twice it for
    /// galerkin (two shape functions meet in a sub-cell), plus one spacing with the
    /// reciprocal mass (its Laplacian couples face neighbours).
    pub radius: f64,
}

/// The memory estimate of `spec` (validated first), L assembled as blocks.
pub fn memory_estimate(spec: &SceneSpec) -> Result<MemoryEstimate, AssemblyError> {
    memory_estimate_into(spec, SystemTarget::Blocks)
}

/// The memory estimate of `spec` with L written into `target` ([`estimate_bytes`]).
pub fn memory_estimate_into(
    spec: &SceneSpec,
    target: SystemTarget,
) -> Result<MemoryEstimate, AssemblyError> {
    spec.validate()?;
    let (dims, spacing, dx) = spec.lattice_geometry()?;
    let support = kernel_of(spec.kernel.kind).support() * spec.kernel.h_over_dx * dx;
    let radius =
        formulation(spec.formulation.variant).coupling_radius(&spec.formulation, support, dx);
    let shape = match spec.formulation.variant {
        Variant::Galerkin => AssemblyShape::Galerkin {
            support,
            split: spec.formulation.subcells as usize,
            jitter: spec.lattice.jitter,
        },
        _ => AssemblyShape::Paper {
            filter: spec.filter.alpha > 0.0,
        },
    };
    let (bytes, ball) = estimate_bytes(dims, spacing, radius, shape, target);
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
    target: SystemTarget,
) -> Result<MemoryEstimate, AssemblyError> {
    let est = memory_estimate_into(spec, target)?;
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
    target: SystemTarget,
) -> Result<(Box<dyn Kernel>, f64), AssemblyError> {
    check_memory_limit(spec, params, target)?;
    let (_, _, dx) = spec.lattice_geometry()?;
    Ok((kernel_of(spec.kernel.kind), spec.kernel.h_over_dx * dx))
}
