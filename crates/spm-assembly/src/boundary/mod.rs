//! The boundaries of a box other than the free surface, shared by the formulations' set
//! builders: the transmitting boundary's dashpots (eqs. 31–34, [`dashpot`]), the
//! displacement boundary's prescribed points and eq. (30) factors ([`dirichlet`]), and the
//! symmetry planes, whose mirror particles are folded back onto the real ones
//! ([`symmetry`]).

pub mod dashpot;
pub mod dirichlet;
pub mod symmetry;

pub use dashpot::{dashpots, lumped_boundary_weight, lumped_weight_of, with_layer_damping};
pub use dirichlet::{eq30_factors, prescribed_points};
