//! Dotted key paths of a scene (`lattice.n`, `loads[0].min[2]`): `--set` overrides, the
//! repairs that let `spm check` read on past a bad key, and deserialisation errors in the
//! scene file's words (which key, what it must be) rather than serde's (`u64`,
//! `struct LatticeSection`, `internally tagged enum LoadSpec`).

mod path;
mod repair;
mod set;
mod words;

pub(crate) use repair::{repair, Repaired, Unrepairable};
pub(crate) use set::apply_override;
pub(crate) use words::{deserialize, syntax_problem};
