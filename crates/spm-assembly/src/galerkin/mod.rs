//! `formulation.variant = "galerkin"`: reproducing-kernel Galerkin with conforming strain
//! smoothing over sub-cells (docs/galerkin.md).
//!
//! The paper's kernel W (eq. 39) is corrected to reproduce linear fields (the reproducing
//! kernel of Liu, Jun & Zhang 1995; the corrective kernel of Chen et al. 1999):
//!
//! ψ_I(x) = V_I W(x − x_I, h) pᵀ(0) M(x)⁻¹ p(x_I − x),  M(x) = Σ_J V_J W(x − x_J, h) p(x_J − x) pᵀ(x_J − x),
//!
//! with p(y) = (1, y/h). The weak form's stiffness is integrated with strains smoothed over
//! cells, as in the stabilised conforming nodal integration of Chen, Wu, Yoon & You (2001),
//! here over every sub-cell of the particles' lattice cells (`subcells`³ per cell, default
//! 2³): on sub-cell s of volume V_s, by the divergence theorem with one point per face,
//!
//! g_sI = (1/V_s) Σ_{faces f of s} A_f n_f ψ_I(x_f),   K_IJ = Σ_s V_s [λ g_sI g_sJᵀ + μ g_sJ g_sIᵀ + μ (g_sI·g_sJ) I],
//!
//! i.e. K = Σ_s V_s B_sᵀ C B_s, plain sub-cell strain smoothing (Puso, Chen, Zywicz & Elmer's
//! 2008 stabilised form V_c B_cᵀCB_c + β Σ_s V_s (B_s − B_c)ᵀC(B_s − B_c) equals it at β = 1;
//! there is no β here).
//!
//! A linear field has the exact smoothed strain (ψ reproduces it, the face rule integrates it),
//! and Σ_s V_s g_sI = Σ_{boundary faces} A_f n_f ψ_I(x_f) (interior faces cancel) is exactly
//! what the traction term integrates with the same points, so the patch tests pass in every
//! row. K is symmetric positive semi-definite (a sum of V_s Bᵀ C B), with the rigid motions as
//! its null space on a free body. The mass is lumped to the cell volumes V_I, so the system
//! operator of a run is L = −V⁻¹ K (ρ ü = L u + f), similar to a symmetric matrix: real,
//! non-positive eigenvalues; with `reciprocal_mass = γ > 0` it is R L, R = I − γ dx² V⁻¹ D
//! ([`Reciprocal`]), still real and non-positive.
//!
//! The modules, in the order of the assembly: the lattice's cells and sub-cells (`cells`:
//! [`Cells`]); the shape functions and the interpolation rows of receivers (`shape`:
//! [`ShapeFunctions`], [`Rk`]); the smoothed strains and K, L (`strains`: [`assemble`]; the
//! sub-cell gradients, each face point evaluated once, in `gradients`; K and L streamed
//! plane by plane into L's final arrays in `system`); the
//! mass, lumped or reciprocal (`mass`: [`weights`], [`Reciprocal`]); the boundary integrals
//! — dashpots, traction loads, traction trace (`boundary`); point sources (`source`:
//! [`point_source_forcing`]); and a scene's whole set
//! (`set`: [`assemble_for_scene`]).

mod boundary;
mod cells;
mod gradients;
mod mass;
mod mirror;
pub(crate) mod set;
mod shape;
mod source;
mod strains;
mod system;
mod window;

pub use boundary::{dashpots, traction_forcing, traction_trace};
pub use cells::Cells;
pub use mass::{lumped_points, transmitting_points, weights, Reciprocal};
pub use mirror::Mirrors;
pub use set::{assemble_for_scene, filter_for_scene, stress_forcing};
pub use shape::{
    interpolation_at, interpolation_rows, InterpolationRow, MomentError, MomentTrouble, Rk,
    ShapeFunctions,
};
pub use source::{point_source_forces, point_source_forcing, PointSource};
pub use strains::{assemble, assemble_in, cell_densities, Assembled, SystemTarget};
