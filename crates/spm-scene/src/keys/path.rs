//! The steps of a dotted key path (`cases[0].loads[1].min`), and the value at a path of a
//! scene's TOML table: read, set, removed.

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Seg {
    Key(String),
    Index(usize),
}

/// The steps of a path as serde_path_to_error prints it (`cases[0].loads[1].min`); `None`
/// for an empty step or an index that is not a number.
pub(super) fn segments(path: &str) -> Option<Vec<Seg>> {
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
pub(super) fn value_at<'a>(v: &'a toml::Value, segs: &[Seg]) -> Option<&'a toml::Value> {
    segs.iter().try_fold(v, |cur, s| match (s, cur) {
        (Seg::Key(k), toml::Value::Table(t)) => t.get(k),
        (Seg::Index(i), toml::Value::Array(a)) => a.get(*i),
        _ => None,
    })
}

/// The path of a failure: its key path, "." for the top level.
pub(super) fn join(path: &str, field: &str) -> String {
    if path == "." {
        field.to_string()
    } else {
        format!("{path}.{field}")
    }
}

/// The path one step up (`loads[0].min` → `loads[0]` → `loads`), `None` at the top.
pub(super) fn parent(path: &str) -> Option<&str> {
    let cut = path.rfind(['.', '['])?;
    (cut > 0).then(|| &path[..cut])
}

/// Applies `f` to the value at `path` of `table` (tables on the way must exist).
pub(super) fn with_value<R>(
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
pub(super) fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> bool {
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
pub(super) fn remove_path(table: &mut toml::Table, path: &str) -> bool {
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
