//! What users see does not move when the code does: a digest of the default scene's and the
//! paper scene's receiver CSVs, references and `summary.json` numbers, of a small study's
//! table, and of every operator `spm export --full` writes (their (row, column, value)
//! triplets, read independently of spm's writer), against `tests/reference/digests.json`,
//! taken before the architecture's move. `SPM_WRITE_DIGESTS=1` rewrites that file (only for
//! a change meant to alter results, said in its commit).

use super::determinism::{outputs, spm};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

const DIGESTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/digests.json");

fn hex(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// Every number of a JSON value as `path = bits` lines (names and words aside: a message
/// may be reworded, a number may not move).
fn numbers(v: &Value, path: &str, out: &mut String) {
    match v {
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| numbers(x, &format!("{path}.{k}"), out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| numbers(x, &format!("{path}[{i}]"), out)),
        Value::Number(n) => {
            let bits = n.as_f64().map_or(0, f64::to_bits);
            out.push_str(&format!("{path} = {bits:016x}\n"));
        }
        _ => {}
    }
}

/// The digests of a run's directory: each CSV, and the numbers of each summary.json.
fn run_digests(name: &str, dir: &Path, d: &mut BTreeMap<String, String>) {
    for (file, bytes) in outputs(dir) {
        let key = format!("{name}/{file}");
        if file.ends_with(".csv") {
            d.insert(key, hex(&bytes));
        } else if file.ends_with("summary.json") {
            let v: Value = serde_json::from_slice(&bytes).unwrap();
            let mut s = String::new();
            numbers(&v, "", &mut s);
            d.insert(key, hex(s.as_bytes()));
        }
    }
}

/// The (row, column, value bits) triplets of a Matrix Market file, sorted.
fn triplets(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('%'));
    let size = lines.next().unwrap().to_string();
    let mut t: Vec<(u64, u64, u64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let v: f64 = f[2].parse().unwrap();
            (f[0].parse().unwrap(), f[1].parse().unwrap(), v.to_bits())
        })
        .collect();
    t.sort_unstable();
    let mut s = size + "\n";
    for (i, j, v) in t {
        s.push_str(&format!("{i} {j} {v:016x}\n"));
    }
    s
}

fn operator_digests(name: &str, dir: &Path, d: &mut BTreeMap<String, String>) {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "mtx"))
        .collect();
    files.sort();
    assert!(files.len() >= 4, "{name}: {files:?}");
    for f in files {
        let key = format!("{name}/{}", f.file_name().unwrap().to_string_lossy());
        d.insert(key, hex(triplets(&f).as_bytes()));
    }
}

#[test]
fn results_match_the_checked_in_digests() {
    let root = super::common::scratch("digest");
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let mut d = BTreeMap::new();
    let scenes: [(&str, &[&str]); 2] = [
        ("default", &[]),
        ("paper", &["--set", "formulation.variant=\"paper\""]),
    ];
    for (name, set) in scenes {
        let (run, export, store) = (
            root.join(format!("{name}_run")),
            root.join(format!("{name}_export")),
            root.join(format!("{name}_store")),
        );
        let mut a = vec!["run", "--quiet", "--no-store", "--out"];
        let r = s(&run);
        a.push(&r);
        a.extend_from_slice(set);
        spm(&a);
        run_digests(name, &run, &mut d);
        let (e, st) = (s(&export), s(&store));
        let mut a = vec!["export", "--full", "--store", &st, "--out", &e];
        a.extend_from_slice(set);
        spm(&a);
        operator_digests(&format!("{name}_operators"), &export, &mut d);
    }
    let study = root.join("study");
    let (out, runs, store) = (
        s(&study.join("out")),
        s(&study.join("runs")),
        s(&study.join("store")),
    );
    spm(&[
        "study",
        "--n",
        "9",
        "--only",
        "paper_h1_n9_a0.1_eq38_f64,galerkin_h0.65_n9_g0.13_a0_interpolate_f32",
        "--out",
        &out,
        "--runs",
        &runs,
        "--store",
        &store,
    ]);
    for (file, bytes) in outputs(&study.join("out")) {
        if file.ends_with(".csv") {
            d.insert(format!("study/{file}"), hex(&bytes));
        }
    }
    assert!(d.len() > 20, "{d:?}");
    let text = serde_json::to_string_pretty(&d).unwrap() + "\n";
    if std::env::var_os("SPM_WRITE_DIGESTS").is_some() {
        std::fs::write(DIGESTS, &text).unwrap();
        return;
    }
    let want: BTreeMap<String, String> =
        serde_json::from_str(&std::fs::read_to_string(DIGESTS).unwrap()).unwrap();
    let changed: Vec<&String> = want
        .keys()
        .chain(d.keys())
        .filter(|k| want.get(*k) != d.get(*k))
        .collect();
    assert!(
        changed.is_empty(),
        "outputs changed against tests/reference/digests.json: {changed:?}"
    );
}
