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

mod case;
mod geometry;
mod lattice;
mod neighbors;
pub mod spec;
pub mod surface;
pub mod symmetry;

pub use geometry::{AxisBox, Face};
pub use lattice::{Facet, LatticeSpec, Particles, MAX_JITTER};
pub use neighbors::Neighbors;
pub use spec::SceneSpec;

/// An invalid scene input; every variant names the offending key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A parameter out of its admissible range (`key` is its dotted path in a scene file).
    #[error("{key} = {value}: {expected}")]
    Invalid {
        key: String,
        value: String,
        expected: String,
    },
    /// The scene file does not parse (unknown key, wrong type, …).
    #[error("scene file: {0}")]
    Parse(String),
    /// The material is out of range.
    #[error(transparent)]
    Material(#[from] spm_core::MaterialError),
}

impl SceneError {
    pub(crate) fn invalid(
        key: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        SceneError::Invalid {
            key: key.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}
