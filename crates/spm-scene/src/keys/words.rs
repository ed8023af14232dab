//! Deserialisation and TOML syntax errors in the scene file's words (which key, what it must
//! be) rather than serde's (`u64`, `struct LatticeSection`, `internally tagged enum
//! LoadSpec`).

use super::path::{join, remove_path, segments, value_at, with_value};
use crate::error::SceneError;
use crate::spec::SceneSpec;

/// What an integer must be that TOML cannot hold.
pub(super) const TOML_INTEGER: &str =
    "an integer from -9223372036854775808 to 9223372036854775807 (TOML's integers are 64-bit \
     signed)";

/// What a number must be that f64 cannot hold.
const TOML_FLOAT: &str = "a number of magnitude at most 1.7976931348623157e308 (f64)";

/// toml's message for a number it cannot hold, in the scene's words; `None` for any other.
pub(super) fn toml_range_message(message: &str) -> Option<&'static str> {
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

/// A deserialisation failure of a scene's table: where, and the problem as a user reads it.
pub(crate) struct Failure {
    /// The key path serde_path_to_error reports ("." for the top level).
    pub(super) path: String,
    /// The field of a "missing field" failure.
    pub(super) missing: Option<String>,
    /// The key of an "unknown field" failure (removing it repairs the table).
    pub(super) unknown: Option<String>,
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
