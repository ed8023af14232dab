//! Dotted key paths of a scene (`lattice.n`, `loads[0].min[2]`): `--set` overrides, the
//! repairs that let `spm check` read on past a bad key, and deserialisation errors in the
//! scene file's words (which key, what it must be) rather than serde's (`u64`,
//! `struct LatticeSection`, `internally tagged enum LoadSpec`).

use crate::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use crate::SceneError;

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// The steps of a path as serde_path_to_error prints it (`cases[0].loads[1].min`); `None`
/// for an empty step or an index that is not a number.
fn segments(path: &str) -> Option<Vec<Seg>> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if key.is_empty() && (segs.is_empty() || rest.is_empty()) {
            return None;
        }
        if !key.is_empty() {
            segs.push(Seg::Key(key.to_string()));
        }
        if !rest.is_empty() {
            for idx in format!("[{rest}").split('[').skip(1) {
                let i = idx.strip_suffix(']')?.parse().ok()?;
                segs.push(Seg::Index(i));
            }
        }
    }
    Some(segs)
}

/// The value at `segs` below `v`.
fn value_at<'a>(v: &'a toml::Value, segs: &[Seg]) -> Option<&'a toml::Value> {
    segs.iter().try_fold(v, |cur, s| match (s, cur) {
        (Seg::Key(k), toml::Value::Table(t)) => t.get(k),
        (Seg::Index(i), toml::Value::Array(a)) => a.get(*i),
        _ => None,
    })
}

/// The path of a failure: its key path, "." for the top level.
fn join(path: &str, field: &str) -> String {
    if path == "." {
        field.to_string()
    } else {
        format!("{path}.{field}")
    }
}

/// The path one step up (`loads[0].min` → `loads[0]` → `loads`), `None` at the top.
fn parent(path: &str) -> Option<&str> {
    let cut = path.rfind(['.', '['])?;
    (cut > 0).then(|| &path[..cut])
}

/// The embedded default scene's value (defaults filled in) at a dotted key without indices
/// (`kernel.h_over_dx`).
pub(crate) fn default_value(path: &str) -> Option<toml::Value> {
    if path.contains('[') {
        return None;
    }
    // Every key, the defaults filled in: the embedded scene as parsed, serialised.
    let spec = SceneSpec::parse(DEFAULT_SCENE_TOML).ok()?;
    let root = toml::Value::try_from(&spec).ok()?;
    value_at(&root, &segments(path)?).cloned()
}

/// Applies `f` to the value at `path` of `table` (tables on the way must exist).
fn with_value<R>(
    table: &mut toml::Table,
    path: &str,
    f: impl FnOnce(&mut toml::Value) -> R,
) -> Option<R> {
    let segs = segments(path)?;
    let mut root = toml::Value::Table(std::mem::take(table));
    let r = (|| {
        let cur = segs.iter().try_fold(&mut root, |cur, s| match (s, cur) {
            (Seg::Key(k), toml::Value::Table(t)) => t.get_mut(k),
            (Seg::Index(i), toml::Value::Array(a)) => a.get_mut(*i),
            _ => None,
        })?;
        Some(f(cur))
    })();
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    r
}

/// Sets the value at a dotted key without indices (tables created as needed); false for a
/// path through a non-table.
fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> bool {
    let parts: Vec<&str> = path.split('.').collect();
    let mut cur = table;
    for (i, p) in parts.iter().enumerate() {
        if i + 1 == parts.len() {
            cur.insert((*p).to_string(), value);
            return true;
        }
        let entry = cur
            .entry((*p).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        match entry.as_table_mut() {
            Some(t) => cur = t,
            None => return false,
        }
    }
    false
}

/// Removes the value at a path (`loads[0]`, `lattice.colour`); false when there is none.
fn remove_path(table: &mut toml::Table, path: &str) -> bool {
    let Some(segs) = segments(path) else {
        return false;
    };
    let Some((last, up)) = segs.split_last() else {
        return false;
    };
    let mut root = toml::Value::Table(std::mem::take(table));
    let removed = (|| {
        let cur = up.iter().try_fold(&mut root, |cur, s| match (s, cur) {
            (Seg::Key(k), toml::Value::Table(t)) => t.get_mut(k),
            (Seg::Index(i), toml::Value::Array(a)) => a.get_mut(*i),
            _ => None,
        })?;
        match (last, cur) {
            (Seg::Key(k), toml::Value::Table(t)) => t.remove(k).map(|_| ()),
            (Seg::Index(i), toml::Value::Array(a)) if *i < a.len() => {
                a.remove(*i);
                Some(())
            }
            _ => None,
        }
    })()
    .is_some();
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    removed
}

/// What an integer must be that TOML cannot hold.
const TOML_INTEGER: &str =
    "an integer from -9223372036854775808 to 9223372036854775807 (TOML's integers are 64-bit \
     signed)";

/// What a number must be that f64 cannot hold.
const TOML_FLOAT: &str = "a number of magnitude at most 1.7976931348623157e308 (f64)";

/// toml's message for a number it cannot hold, in the scene's words; `None` for any other.
fn toml_range_message(message: &str) -> Option<&'static str> {
    let m = message.trim();
    if m == "u64 value was too large"
        || m == "integer number overflowed"
        || (m.starts_with("invalid type: integer `") && m.contains("` as i128"))
        || (m.starts_with("invalid type: integer `") && m.contains("` as u128"))
    {
        Some(TOML_INTEGER)
    } else if m == "floating-point number overflowed" {
        Some(TOML_FLOAT)
    } else {
        None
    }
}

/// A TOML syntax error of a scene file, as a problem: toml's text (line, column, the line
/// itself), with a number TOML or f64 cannot hold said as what it must be instead of
/// "u64 value was too large".
pub(crate) fn syntax_problem(e: &toml::de::Error) -> SceneError {
    let text = e.to_string();
    SceneError::Parse(match toml_range_message(e.message()) {
        Some(expected) => text.replace(e.message().trim(), &format!("expected {expected}")),
        None => text,
    })
}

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
    r.map_err(|expected| SceneError::invalid(format!("--set {key}"), raw, expected))
}

/// Sets the value at `segs` below `cur` (whose path is `here`), creating tables on the way;
/// what the path should have been when it leads through something else.
fn set_in(
    cur: &mut toml::Value,
    segs: &[Seg],
    here: &str,
    value: toml::Value,
) -> Result<(), String> {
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
                None => Err(format!(
                    "an index of an existing entry: `{here}` has {} (indices from 0)",
                    if len == 1 {
                        "1 entry".to_string()
                    } else {
                        format!("{len} entries")
                    }
                )),
            }
        }
        (Seg::Index(_), _) => Err(format!("`{here}` to be an array (it is not)")),
        (Seg::Key(_), _) => Err(format!("`{here}` to be a table (it is not)")),
    }
}

/// A deserialisation failure of a scene's table: where, and the problem as a user reads it.
pub(crate) struct Failure {
    /// The key path serde_path_to_error reports ("." for the top level).
    path: String,
    /// The field of a "missing field" failure.
    missing: Option<String>,
    /// The key of an "unknown field" failure (removing it repairs the table).
    unknown: Option<String>,
    pub(crate) problem: SceneError,
}

/// The scene of a table, or its first deserialisation failure in the scene's words.
// A failure ends the parse (or starts a repair): a cold path, not worth a box.
#[allow(clippy::result_large_err)]
pub(crate) fn deserialize(table: &toml::Table) -> Result<SceneSpec, Failure> {
    let e = match serde_path_to_error::deserialize::<_, SceneSpec>(table.clone()) {
        Ok(spec) => return Ok(spec),
        Err(e) => e,
    };
    let path = e.path().to_string();
    // toml's own Display adds "in `key`" and a newline: the path is printed here already.
    let raw = e.into_inner().message().trim().to_string();
    let missing = raw
        .strip_prefix("missing field `")
        .and_then(|m| m.split('`').next())
        .map(str::to_string);
    let unknown = raw
        .strip_prefix("unknown field `")
        .and_then(|m| m.split('`').next())
        .map(str::to_string);
    let at = if missing.is_none() && unknown.is_none() {
        inner_path(table, &path, &raw)
    } else {
        path.clone()
    };
    let message = in_scene_words(table, &at, &raw);
    let shown = if at == "." { "(top level)" } else { &at };
    Err(Failure {
        problem: SceneError::Parse(format!("{shown}: {message}")),
        path,
        missing,
        unknown,
    })
}

/// The key inside a tagged entry (`loads[i]`, a `time` function: `type = "…"` tables, which
/// serde reads whole, so its path stops at the entry) that a failure at `path` is about: the
/// entry's key whose removal changes the failure, followed down while it is itself a tagged
/// entry. (Removing the culprit repairs or changes the failure; removing another key does
/// not, as serde reports a missing field only after it has read every present one.)
fn inner_path(table: &toml::Table, path: &str, raw: &str) -> String {
    let mut at = path.to_string();
    let root = toml::Value::Table(table.clone());
    while let Some(toml::Value::Table(entry)) = segments(&at).and_then(|s| value_at(&root, &s)) {
        if !entry.contains_key("type") {
            break;
        }
        let culprit = entry.keys().filter(|k| *k != "type").find(|k| {
            let mut probe = table.clone();
            remove_path(&mut probe, &join(&at, k));
            match serde_path_to_error::deserialize::<_, SceneSpec>(probe) {
                Ok(_) => true,
                Err(e) => e.path().to_string() != path || e.into_inner().message().trim() != raw,
            }
        });
        match culprit {
            Some(k) => at = join(&at, k),
            // No other key: the tag itself, when it is not a word.
            None if !entry["type"].is_str() => {
                at = join(&at, "type");
                break;
            }
            None => break,
        }
    }
    at
}

/// A serde message with its internals replaced by what the key must be: Rust types (`u64`,
/// `f64`), struct and enum names, toml's "expected string only" for a word key given
/// something else (the words listed instead), and numbers of hundreds of digits
/// (`floating point \`1000…0.0\``, serde prints every digit) in the shortest form.
fn in_scene_words(table: &toml::Table, path: &str, message: &str) -> String {
    if message == "invalid type: unit variant, expected string only" {
        let root = toml::Value::Table(table.clone());
        let given = segments(path)
            .and_then(|s| value_at(&root, &s).map(describe))
            .unwrap_or_else(|| "a value that is not text".into());
        let words = enum_words(table, path).unwrap_or_else(|| "one of its words".into());
        return format!("invalid type: {given}, expected {words} (a string)");
    }
    let (head, expected) = match message.rsplit_once(", expected ") {
        Some((h, x)) => (h, Some(x)),
        None => (message, None),
    };
    let mut out = shorten_numbers(head);
    if let Some(x) = expected {
        out.push_str(", expected ");
        match (x, enum_words(table, path)) {
            ("string or map" | "variant identifier", Some(words)) => {
                out.push_str(&format!("{words} (a string)"))
            }
            _ => out.push_str(&plain_expected(x)),
        }
    }
    out
}

/// What serde's "expected …" means in a scene file.
fn plain_expected(x: &str) -> String {
    match x {
        "u8" | "u16" | "u32" | "u64" | "usize" => "an integer >= 0".into(),
        "i8" | "i16" | "i32" | "i64" | "isize" => "an integer".into(),
        "f32" | "f64" => "a number".into(),
        "a sequence" => "an array".into(),
        "a boolean" => "true or false".into(),
        // A word key inside a tagged table (`loads[0].face`), whose words serde does not say.
        "string or map" | "variant identifier" => "a word (a string) of that key".into(),
        "internally tagged enum LoadSpec" => "a table with type = \"traction\" (a load)".into(),
        "internally tagged enum TimeFunctionSpec" => {
            "a table with type = \"triangle\", \"ricker\", \"step\" or \"csv\" (a time function)"
                .into()
        }
        x if x.starts_with("internally tagged enum ") => "a table with a type key".into(),
        x if x.starts_with("struct ") => "a table".into(),
        x => x.to_string(),
    }
}

/// A TOML value as serde describes one in "invalid type: …".
fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::Integer(i) => format!("integer `{i}`"),
        toml::Value::Float(x) => format!("floating point `{}`", spm_core::Num(*x)),
        toml::Value::Boolean(b) => format!("boolean `{b}`"),
        toml::Value::String(s) => format!("string {s:?}"),
        toml::Value::Datetime(d) => format!("date-time `{d}`"),
        toml::Value::Array(_) => "an array".into(),
        toml::Value::Table(_) => "a table".into(),
    }
}

/// The words a word key accepts ("one of `free`, `transmitting`, …"): what deserialising
/// the table with a word no key has at `path` reports.
fn enum_words(table: &toml::Table, path: &str) -> Option<String> {
    let mut probe = table.clone();
    with_value(&mut probe, path, |v| {
        *v = toml::Value::String("\u{1}".into())
    })?;
    let e = serde_path_to_error::deserialize::<_, SceneSpec>(probe).err()?;
    let m = e.into_inner().message().to_string();
    m.strip_prefix("unknown variant `\u{1}`, expected ")
        .map(str::to_string)
}

/// Numbers between backticks that serde printed with every digit (`1e300` as 301 digits),
/// in the shortest form that reads back.
fn shorten_numbers(s: &str) -> String {
    let parts: Vec<&str> = s.split('`').collect();
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| match p.parse::<f64>() {
            Ok(x) if i % 2 == 1 && p.len() > 24 => spm_core::Num(x).to_string(),
            _ => p.to_string(),
        })
        .collect::<Vec<_>>()
        .join("`")
}

/// Repairs `table` after `failure` so that reading it again can report the next problem
/// instead of this one or one that follows from it: a key of the wrong type or missing takes
/// the embedded default's value where that exists (`lattice.n`, `domain.max` for a bad
/// `domain.max[0]`); an entry of a list (`loads[0]`, `cases[1].receivers[2]`) that does not
/// read is removed, and the list's path returned (its entries shift, so what the value
/// checks say of that list is not about the user's entries); an unknown key is removed.
/// `Err(())` when nothing can be repaired.
pub(crate) fn repair(table: &mut toml::Table, failure: &Failure) -> Result<Option<String>, ()> {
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
            Ok(None)
        } else {
            Err(())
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
                Ok(Some(list))
            } else {
                Err(())
            };
        }
        if let Some(v) = default_value(p) {
            return if set_path(table, p, v) {
                Ok(None)
            } else {
                Err(())
            };
        }
        at = parent(p);
    }
    if failure.missing.is_none() && failure.path != "." && remove_path(table, &target) {
        Ok(None)
    } else {
        Err(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_split_into_keys_and_indices() {
        assert_eq!(
            segments("cases[0].loads[12].min"),
            Some(vec![
                Seg::Key("cases".into()),
                Seg::Index(0),
                Seg::Key("loads".into()),
                Seg::Index(12),
                Seg::Key("min".into()),
            ])
        );
        assert_eq!(segments("a..b"), None);
        assert_eq!(segments("a[x]"), None);
        assert_eq!(parent("loads[0].min"), Some("loads[0]"));
        assert_eq!(parent("loads[0]"), Some("loads"));
        assert_eq!(parent("loads"), None);
    }
}
