//! `--set KEY=VALUE`: a value in TOML syntax (or a bare word) set at a dotted key path of a
//! scene's table.

use super::path::{segments, Seg};
use super::words::{toml_range_message, TOML_INTEGER};
use crate::error::SceneError;

/// What a `--set` value must be when it is not a TOML value.
const TOML_VALUE: &str = "a TOML value: a number, true or false, \"text\", [an, array] or \
                          {a = table}; a bare word or path (a letter or / first) is taken as text";

/// The value of `--set KEY=VALUE`: TOML, or text for a bare word or path (`--set
/// formulation.variant=paper`, `--set 'loads[0].time.file=./f.csv'`). Anything else that is not TOML (an integer beyond TOML's
/// 64 bits, `1e400`, `[1,`) is refused here, with what it must be, instead of reaching the
/// key as text ("invalid type: string").
fn override_value(key: &str, raw: &str) -> Result<toml::Value, SceneError> {
    let e = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => return Ok(t.remove("v").expect("the key just written")),
        Err(e) => e,
    };
    let text = raw.starts_with(|c: char| c.is_alphabetic() || c == '/')
        || raw.starts_with("./")
        || raw.starts_with("../");
    if text {
        return Ok(toml::Value::String(raw.to_string()));
    }
    let digits = raw.strip_prefix(['+', '-']).unwrap_or(raw).replace('_', "");
    let expected = if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
        TOML_INTEGER.to_string()
    } else if let Some(range) = toml_range_message(e.message()) {
        range.to_string()
    } else {
        format!("{TOML_VALUE} ({})", e.message().trim())
    };
    Err(SceneError::invalid(format!("--set {key}"), raw, expected))
}

/// Sets `KEY=VALUE` in a scene's TOML table, `KEY` a dotted path whose steps may index an
/// existing array entry (`loads[0].min[2]=1`); tables on the way are created as needed.
pub(crate) fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), SceneError> {
    let Some((key, raw)) = assignment.split_once('=') else {
        return Err(SceneError::invalid(
            "--set",
            assignment,
            "KEY=VALUE with a dotted KEY",
        ));
    };
    let (key, raw) = (key.trim(), raw.trim());
    let Some(segs) = segments(key).filter(|s| matches!(s.first(), Some(Seg::Key(_)))) else {
        return Err(SceneError::invalid(
            "--set",
            assignment,
            "a dotted key such as lattice.n or loads[0].min",
        ));
    };
    let value = override_value(key, raw)?;
    let mut root = toml::Value::Table(std::mem::take(table));
    let r = set_in(&mut root, &segs, "", value);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    r.map_err(|e| SceneError::invalid(format!("--set {key}"), raw, e.to_string()))
}

/// Sets the value at `segs` below `cur` (whose path is `here`), creating tables on the way;
/// what the path should have been when it leads through something else.
fn set_in(
    cur: &mut toml::Value,
    segs: &[Seg],
    here: &str,
    value: toml::Value,
) -> Result<(), PathError> {
    let Some((s, rest)) = segs.split_first() else {
        *cur = value;
        return Ok(());
    };
    let next = match s {
        Seg::Key(k) if here.is_empty() => k.clone(),
        Seg::Key(k) => format!("{here}.{k}"),
        Seg::Index(i) => format!("{here}[{i}]"),
    };
    match (s, cur) {
        (Seg::Key(k), toml::Value::Table(t)) => {
            let c = t
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            set_in(c, rest, &next, value)
        }
        (Seg::Index(i), toml::Value::Array(a)) => {
            let len = a.len();
            match a.get_mut(*i) {
                Some(c) => set_in(c, rest, &next, value),
                None => Err(PathError {
                    path: here.to_string(),
                    expected: Expected::ExistingEntry { len },
                }),
            }
        }
        (Seg::Index(_), _) => Err(PathError {
            path: here.to_string(),
            expected: Expected::Array,
        }),
        (Seg::Key(_), _) => Err(PathError {
            path: here.to_string(),
            expected: Expected::Table,
        }),
    }
}

/// Why a `--set` key cannot be followed: the step at `path` is not what the key needs there.
#[derive(Clone, Debug, PartialEq)]
struct PathError {
    /// The key path up to that step (`loads`, `domain.max`).
    path: String,
    expected: Expected,
}

/// What a key path needs at one of its steps.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expected {
    /// An index below `len`, the number of entries of the array there.
    ExistingEntry { len: usize },
    /// An array, to take an index.
    Array,
    /// A table, to take a key.
    Table,
}

impl std::fmt::Display for PathError {
    /// What the key must be, as the `expected` of a [`SceneError::Invalid`].
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let here = &self.path;
        match self.expected {
            Expected::ExistingEntry { len } => write!(
                f,
                "an index of an existing entry: `{here}` has {} (indices from 0)",
                if len == 1 {
                    "1 entry".to_string()
                } else {
                    format!("{len} entries")
                }
            ),
            Expected::Array => write!(f, "`{here}` to be an array (it is not)"),
            Expected::Table => write!(f, "`{here}` to be a table (it is not)"),
        }
    }
}
