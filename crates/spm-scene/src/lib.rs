//! # spm-scene
//!
//! What a scene *is*, before any kernel is evaluated. Input: a scene file (TOML) or numbers
//! from the API. Output: a checked [`SceneSpec`], the particles of its box with their facets,
//! and neighbour lists. Nothing here knows about kernels or operators.
//!
//! ## The modules, in the order the data takes
//!
//! From the text a user writes to the points the operators are built on:
//!
//! 0. `file`: a scene file read from disk, at most 16 MiB of UTF-8 text
//!    ([`read_scene_file`]), before anything is parsed.
//! 1. `parse`: a scene file's text to a checked [`SceneSpec`] and back
//!    ([`SceneSpec::parse_with_overrides`], [`SceneSpec::check_text`],
//!    [`SceneSpec::to_toml`]; the embedded default scene of the paper's Section 7,
//!    [`SceneSpec::paper_default`]).
//! 2. `keys`: the dotted key paths of a scene's table (`lattice.n`, `loads[0].min[2]`): `--set`
//!    overrides, serde's and toml's errors in the scene's words, the repairs that let
//!    `spm check` read on past a bad key.
//! 3. `validate`: every value check the types do not make, each problem named by its key
//!    ([`SceneSpec::problems`], [`SceneSpec::validate`]): value ranges, the load cases, the
//!    edges of fixed faces; and the notes on a valid scene ([`SceneSpec::notes`]).
//! 4. [`spec`]: the scene's types (serde, unknown keys rejected), one file per part of the
//!    scene: lattice and kernel, material, formulation (every per-variant default and property
//!    of [`spec::Variant`]), operators, load case, time, output, reference; and what follows
//!    from them alone (the box, the lattice, the load cases of a scene).
//! 5. `geometry`: the [`AxisBox`] and its six [`Face`]s with what each face is
//!    ([`spec::BoundarySection`]); the [`Particles`] of its lattice (n per side including the
//!    boundary, or a spacing), each boundary point with its [`Facet`]s (outward normal and
//!    area share: one on a face, two on an edge, three at a corner), optional seeded jitter;
//!    the [`surface`] cells of boundary points; the [`Neighbors`] within the kernel support
//!    `2h`, found by cell lists, in a deterministic order, with a brute-force oracle; the
//!    mirror images of symmetry faces ([`symmetry`]).
//! 6. `error`: [`SceneError`], the one error type, naming the offending key.
//!
//! A module uses only modules after it in this list, never one before it (its
//! `use crate::…` lines show which): `parse` reads with `keys` and checks with `validate`
//! (the methods `validate` adds to [`SceneSpec`]); `keys` and `validate` know the types of
//! `spec`; `spec` is built on `geometry`'s box, faces and lattice; and `geometry` knows only
//! `error`. Within `spec`, `validate`, `keys` and `geometry` the files use their siblings
//! without cycles as well.

mod error;
mod file;
mod geometry;
mod keys;
mod parse;
pub mod spec;
mod validate;

pub use error::SceneError;
pub use file::{read_scene_file, SceneFileError, MAX_SCENE_FILE_BYTES};
pub use geometry::{surface, symmetry};
pub use geometry::{AxisBox, Face, Facet, LatticeSpec, Neighbors, Particles};
pub use geometry::{LENGTH_RANGE, MAX_JITTER};
pub use spec::SceneSpec;
