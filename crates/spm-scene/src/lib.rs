//! # spm-scene
//!
//! What a scene *is*, before any kernel is evaluated:
//!
//! - [`AxisBox`] and its six [`Face`]s;
//! - [`Particles`]: the lattice of points in the box (n per side including the boundary, or a
//!   spacing), each boundary point with its [`Facet`]s (outward normal and area share: one on a
//!   face, two on an edge, three at a corner), optional seeded jitter;
//! - [`Neighbors`]: every pair within the kernel support `2h`, found by cell lists, in a
//!   deterministic order, with a brute-force oracle;
//! - [`SceneSpec`]: the TOML scene file (serde, unknown keys rejected), with the embedded
//!   default scene of the paper's Section 7.
//!
//! Input: numbers from a scene file or the API. Output: positions, facets and neighbour lists.
//! Nothing here knows about kernels or operators.

mod error;
mod geometry;
mod keys;
mod parse;
pub mod spec;
mod validate;

pub use error::SceneError;
pub use geometry::{surface, symmetry};
pub use geometry::{AxisBox, Face, Facet, LatticeSpec, Neighbors, Particles};
pub use geometry::{LENGTH_RANGE, MAX_JITTER};
pub use spec::SceneSpec;
