//! `[operators]`: how the stepping reads the assembled operators.

use serde::{Deserialize, Serialize};

/// The value type of the system operator L while stepping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// `f64` values (the assembled operator as it is).
    #[default]
    F64,
    /// L's block values rounded to `f32` at the start of the run, products accumulated in
    /// `f64` (state, forcing and every other operator stay `f64`): 40 bytes per block
    /// instead of 76, at a relative coefficient rounding of 6e-8. The store keeps `f64`.
    F32,
}

/// `[operators]`: how the stepping reads the operators.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorsSection {
    /// Default `f64`: the accuracy the assembly delivers; `f32` trades it for bytes moved
    /// per step (its cost in accuracy is measured by `spm study`).
    #[serde(default)]
    pub precision: Precision,
    /// Default `blocks` (9 values per 3×3 block, as assembled); `symmetric` stores exactly
    /// symmetric blocks as 6 values (the same products bit for bit); `stencil` stores the
    /// rows that repeat one interior stencil (to 1e-13 of max|L|) once. Bytes per step and
    /// speed: `spm bench`; accuracy: `spm study`.
    #[serde(default)]
    pub storage: spm_core::Storage,
}
