//! # spm-assembly
//!
//! Compiles the paper's very weak kernel estimate (Ding et al. 2005, eqs. 14–29, 35, 38) into
//! global sparse operators, once per geometry:
//!
//! | operator | eq. | type | shape |
//! |---|---|---|---|
//! | stiffness term K·V | 21 | [`BlockCsr`] | 3N × 3N |
//! | boundary term Γ·A | 22 | [`BlockCsr`] | 3N × 3N (columns of boundary points) |
//! | system L = α(K·V + Γ·A) | 23, 28–29 | [`BlockCsr`] | 3N × 3N |
//! | traction trace B | 19 | [`ScalarCsr`] | N × N_boundary, per component |
//! | filter Φ | 35 | [`ScalarCsr`] | N × N |
//! | de-convolution D | 38 | [`ScalarCsr`] | N × N |
//!
//! The semi-discrete system is ρ ü = L u + (B ⊗ I₃) T + f. Inputs: a [`SceneSpec`] (or the
//! [`Particles`], [`Neighbors`], kernel, h, material and [`Formulation`] directly). Every
//! operator is assembled row by row (one writer per row), in parallel with rayon when asked,
//! bit-identical to the serial assembly. Conventions and options: `FORMULATION.md`; the
//! `galerkin` variant: docs/galerkin.md.
//!
//! The modules, in the order data flows through them:
//!
//! - [`memory`]: a scene's operator bytes, estimated before anything is
//!   allocated, against the machine's available memory;
//! - [`kernel`]: the smoothing kernel W and its derivatives; [`Discretization`]: particles,
//!   neighbours, kernel, h, material and formulation, what every operator is evaluated from;
//! - [`formulation`]: the one place where `formulation.variant` is dispatched — the
//!   [`Formulation`](formulation::Formulation) of `paper`/`difference` or `galerkin` says
//!   what is assembled and how a run treats it;
//! - [`paper`]: the paper's formulation — geometric factors, the [`Weights`] V, A, α, the
//!   operators K·V, Γ·A, L and B, the filter Φ and the de-convolution D, and a scene's set of
//!   them;
//! - [`galerkin`]: reproducing-kernel Galerkin — cells, shape functions, smoothed strains,
//!   mass (lumped or reciprocal), its boundary integrals, and a scene's set;
//! - [`boundary`]: what both formulations' sets share at the boundary — the transmitting
//!   faces' dashpots, the displacement boundary and the folding of symmetry planes;
//! - the results: [`OperatorSet`] (every operator, for export and the patch tests) from
//!   [`assemble_scene`], [`RunOperators`] (what a run steps with, stored by spm-store) from
//!   [`assemble_run`], and [`LocalContext`], what one load case adds from the stored weights;
//! - [`patch`]: the patch tests of an operator set. Writing operators to files (Matrix
//!   Market, scipy `.npz`) is spm-output's.

mod assemble;
pub mod boundary;
mod discretization;
pub mod formulation;
pub mod galerkin;
pub mod kernel;
mod local;
pub mod memory;
mod operator_set;
pub mod paper;
pub mod patch;
pub mod quadrature;
mod rows;
pub mod run_operators;
pub mod weights;

pub use assemble::{assemble, assemble_run, assemble_run_into, assemble_scene};
pub use discretization::{AssemblyError, AssemblyParams, Discretization};
pub use galerkin::SystemTarget;
pub use kernel::{CubicSpline, Kernel};
pub use local::LocalContext;
pub use memory::{
    check_memory_limit, estimate_bytes, lattice_pairs, memory_estimate, memory_estimate_into,
    AssemblyShape, MemoryEstimate,
};
pub use operator_set::{Dirichlet, OperatorSet};
pub use run_operators::{Extreme, ExtremeMethod, MismatchError, RunOperators};
/// The machine's available memory, the default limit of [`AssemblyParams::memory_limit`]
/// (now in spm-core, beside the other facts about the machine).
pub use spm_core::memory::available_memory;
pub use weights::Weights;

pub use spm_core::{BlockCsr, ScalarCsr};
pub use spm_scene::spec::Formulation;
pub use spm_scene::{Neighbors, Particles, SceneSpec};

// The modules under their former paths.
pub use boundary as boundary_conditions;
pub use boundary::symmetry;
pub use paper::{deconvolution, filter, geometry_factor, stiffness};

/// The paper's operators under their former path ([`stiffness`]); [`operators::system`]
/// takes the diagonal of L from the variant of the discretisation's formulation.
pub mod operators {
    use crate::discretization::Discretization;
    pub use crate::paper::stiffness::{
        boundary, boundary_block, stiffness, stiffness_block, stress_forcing, traction, Diagonal,
    };
    use crate::weights::Weights;
    use spm_core::{BlockCsr, Par};

    /// L = α (K·V + Γ·A) (eqs. 23, 28–29), with `difference`'s zero row sums when the
    /// formulation asks for them ([`crate::paper::stiffness::system`]).
    pub fn system(d: &Discretization, w: &Weights, par: Par) -> BlockCsr {
        let diagonal = crate::formulation::formulation(d.formulation.variant).diagonal();
        crate::paper::stiffness::system(d, w, diagonal, par)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The interior lattice sum Σ_b K(x_ab) V_b = K0 I / dx² of the paper's operator (the
    /// constant patch test fails in the interior): K0 is a property of the kernel and h/dx
    /// alone. An independent prototype measured K0 ≈ −0.056, −0.524, −0.224, −0.010
    /// (FORMULATION.md); these are our values to 10 digits.
    #[test]
    fn interior_lattice_sum_k0() {
        let k0 = [
            (1.0, -0.05592264160),
            (1.2, -0.5239291480),
            (1.5, -0.2239405204),
            (2.0, -0.01002898251),
        ];
        for (hdx, expected) in k0 {
            let spec = SceneSpec::parse_with_overrides(
                spm_scene::spec::DEFAULT_SCENE_TOML,
                &[
                    // The paper's operator (the embedded scene's default is galerkin, whose
                    // rows sum to zero: it passes the constant patch test).
                    "formulation.variant=paper".into(),
                    format!("kernel.h_over_dx={hdx}"),
                    "lattice.n=17".into(),
                    "domain.max=[8,8,8]".into(),
                ],
            )
            .unwrap();
            let (p, ops) = assemble_scene(&spec, AssemblyParams::default()).unwrap();
            let centre = p.len() / 2;
            let dx = p.dx();
            let s: spm_core::Mat3 = ops
                .stiffness
                .row(centre)
                .map(|(_, m)| m)
                .sum::<spm_core::Mat3>()
                * (dx * dx);
            let off = s - spm_core::Mat3::identity() * s[(0, 0)];
            for i in 0..3 {
                assert!(
                    (s[(i, i)] - expected).abs() < 1e-10,
                    "h/dx {hdx}: K0 = {}",
                    s[(i, i)]
                );
            }
            // Off-diagonal: cancellation of O(1) terms, rounding of ~300 terms of size ≤ 10.
            assert!(
                off.norm() < 1e4 * f64::EPSILON,
                "h/dx {hdx}: off-diagonal {off}"
            );
        }
    }
}
