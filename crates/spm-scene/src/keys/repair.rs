//! The repairs that let `spm check` read on past a bad key: the key given the embedded
//! default's value, or removed.

use super::path::{join, parent, remove_path, segments, set_path, value_at};
use super::words::{deserialize, Failure};
use crate::spec::{fill_variant_defaults, DEFAULT_SCENE_TOML};

/// How [`repair`] changed a table.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Repaired {
    /// A value replaced by the embedded default's, or a key removed.
    InPlace,
    /// An entry of the list at this path removed: its later entries shifted.
    EntryRemoved(String),
}

/// Nothing in the table could be changed to get past a failure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Unrepairable;

/// The embedded default scene's value (defaults filled in) at a dotted key without indices
/// (`kernel.h_over_dx`).
fn default_value(path: &str) -> Option<toml::Value> {
    if path.contains('[') {
        return None;
    }
    // Every key, the defaults filled in: the embedded scene as read (it is valid), serialised.
    let mut table: toml::Table = DEFAULT_SCENE_TOML.parse().ok()?;
    fill_variant_defaults(&mut table);
    let spec = deserialize(&table).ok()?;
    let root = toml::Value::try_from(&spec).ok()?;
    value_at(&root, &segments(path)?).cloned()
}

/// Repairs `table` after `failure` so that reading it again can report the next problem
/// instead of this one or one that follows from it: a key of the wrong type or missing takes
/// the embedded default's value where that exists (`lattice.n`, `domain.max` for a bad
/// `domain.max[0]`); an entry of a list (`loads[0]`, `cases[1].receivers[2]`) that does not
/// read is removed, and the list's path returned (its entries shift, so what the value
/// checks say of that list is not about the user's entries); an unknown key is removed.
/// [`Unrepairable`] when nothing can be repaired.
pub(crate) fn repair(table: &mut toml::Table, failure: &Failure) -> Result<Repaired, Unrepairable> {
    let target = match &failure.missing {
        Some(f) => join(&failure.path, f),
        None => failure.path.clone(),
    };
    if let Some(k) = &failure.unknown {
        // The path ends in the key, or (inside a tagged entry) names the table that has it.
        let p = &failure.path;
        let key = if p == k || p.ends_with(&format!(".{k}")) {
            p.clone()
        } else {
            join(p, k)
        };
        return if remove_path(table, &key) {
            Ok(Repaired::InPlace)
        } else {
            Err(Unrepairable)
        };
    }
    let root = toml::Value::Table(table.clone());
    let mut at = Some(target.as_str());
    while let Some(p) = at {
        let is_entry = p.ends_with(']')
            && segments(p)
                .and_then(|s| value_at(&root, &s).map(toml::Value::is_table))
                .unwrap_or(false);
        if is_entry {
            let list = parent(p).unwrap_or(p).to_string();
            return if remove_path(table, p) {
                Ok(Repaired::EntryRemoved(list))
            } else {
                Err(Unrepairable)
            };
        }
        if let Some(v) = default_value(p) {
            return if set_path(table, p, v) {
                Ok(Repaired::InPlace)
            } else {
                Err(Unrepairable)
            };
        }
        at = parent(p);
    }
    if failure.missing.is_none() && failure.path != "." && remove_path(table, &target) {
        Ok(Repaired::InPlace)
    } else {
        Err(Unrepairable)
    }
}
