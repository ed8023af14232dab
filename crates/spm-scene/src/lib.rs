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

mod geometry;
mod keys;
pub mod spec;

pub use geometry::{surface, symmetry};
pub use geometry::{AxisBox, Face, Facet, LatticeSpec, Neighbors, Particles};
pub use geometry::{LENGTH_RANGE, MAX_JITTER};
pub use spec::SceneSpec;

/// An invalid scene input; every variant names the offending key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A parameter out of its admissible range (`key` is its dotted path in a scene file):
    /// "`key` = `value`: expected `expected`".
    #[error("{key} = {value}: expected {expected}")]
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
        value: impl Shown,
        expected: impl Into<String>,
    ) -> Self {
        SceneError::Invalid {
            key: key.into(),
            value: value.shown(),
            expected: expected.into(),
        }
    }
}

/// A value as a [`SceneError`] shows it: numbers in the shortest form that reads back
/// ([`spm_core::Num`]: 1e300, not 301 digits), text as it is.
pub(crate) trait Shown {
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        spm_core::Num(*self).to_string()
    }
}

impl Shown for str {
    fn shown(&self) -> String {
        self.to_string()
    }
}

impl Shown for String {
    fn shown(&self) -> String {
        self.clone()
    }
}

impl<T: Shown + ?Sized> Shown for &T {
    fn shown(&self) -> String {
        (**self).shown()
    }
}

macro_rules! shown_as_display {
    ($($t:ty),*) => {$(
        impl Shown for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
shown_as_display!(i32, i64, u32, u64, usize);
