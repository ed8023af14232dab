//! Deterministic results: the same outputs, bit for bit, at 1 and 2 worker threads, for
//! `spm run`, `spm spectrum` and `spm study` (every reduction has a fixed order; rayon only
//! splits independent rows).
//!
//! Each command runs as a user runs it, as a process with `--threads N` and without the
//! operator store (so both runs assemble). Every output file is compared byte for byte,
//! except the fields of the JSON files that measure the machine rather than the method
//! (wall times, memory, the thread count).

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// JSON keys whose values are measurements of the machine.
const VOLATILE: [&str; 8] = [
    "wall_seconds",
    "peak_memory_bytes",
    "peak_bytes_per_particle",
    "scratch_bytes",
    "peak_over_operators_and_state",
    "seconds",
    "threads",
    "operators_source",
];

fn strip(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| !VOLATILE.contains(&k.as_str()));
            if let Some(Value::Object(ops)) = m.get_mut("operators") {
                // Where the operators came from and the store's path (each run has its own).
                ops.remove("source");
                ops.remove("path");
            }
            m.values_mut().for_each(strip);
        }
        Value::Array(a) => a.iter_mut().for_each(strip),
        _ => {}
    }
}

/// Every file under `dir` by relative path: bytes, JSON with [`VOLATILE`] removed, CSV
/// with the timing columns of a study removed.
pub(super) fn outputs(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
                continue;
            }
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            let bytes = std::fs::read(&p).unwrap();
            let bytes = if rel.ends_with(".json") {
                let mut v: Value = serde_json::from_slice(&bytes).unwrap();
                strip(&mut v);
                serde_json::to_vec_pretty(&v).unwrap()
            } else if rel.ends_with("study.csv") {
                without_timing_columns(&bytes)
            } else if rel.ends_with("study.md") || rel.ends_with("pareto.png") {
                // Costs (and so the front drawn and listed) are wall times.
                continue;
            } else {
                bytes
            };
            out.insert(rel, bytes);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A study CSV without the columns that measure the machine (times, memory, and the Pareto
/// flag, which follows from the times).
fn without_timing_columns(csv: &[u8]) -> Vec<u8> {
    let text = String::from_utf8_lossy(csv);
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let keep: Vec<bool> = header
        .iter()
        .map(|h| !(h.ends_with("_s") || ["peak_memory_mb", "pareto"].contains(h)))
        .collect();
    text.lines()
        .map(|l| {
            l.split(',')
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(x, _)| x)
                .collect::<Vec<_>>()
                .join(",")
                + "\n"
        })
        .collect::<String>()
        .into_bytes()
}

pub(super) fn spm(args: &[&str]) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_spm"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "spm {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Runs `args` with `--out DIR` at 1 and 2 threads; asserts identical outputs.
fn same_at_1_and_2_threads(name: &str, args: &[&str]) {
    let dirs: Vec<_> = [1, 2]
        .iter()
        .map(|t| {
            let d = super::common::scratch(&format!("determinism_{name}_{t}"));
            let ts = t.to_string();
            let ds = d.to_string_lossy().into_owned();
            let mut a: Vec<&str> = vec!["--threads", &ts];
            a.extend_from_slice(args);
            a.extend_from_slice(&["--out", &ds]);
            spm(&a);
            d
        })
        .collect();
    let (a, b) = (outputs(&dirs[0]), outputs(&dirs[1]));
    assert!(a.len() >= 3, "{name}: too few outputs {:?}", a.keys());
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{name}: different files"
    );
    for (k, v) in &a {
        assert!(v == &b[k], "{name}: {k} differs between 1 and 2 threads");
    }
}

#[test]
fn a_galerkin_run_is_bit_identical_at_1_and_2_threads() {
    same_at_1_and_2_threads(
        "run_galerkin",
        &[
            "run",
            "--no-store",
            "--quiet",
            "--set",
            "lattice.n=11",
            "--set",
            "output.energy_every=5",
        ],
    );
}

#[test]
fn a_generalized_alpha_run_is_bit_identical_at_1_and_2_threads() {
    same_at_1_and_2_threads(
        "run_generalized_alpha",
        &[
            "run",
            "--no-store",
            "--quiet",
            "--set",
            "lattice.n=11",
            "--set",
            "time.integrator=generalized_alpha",
            "--set",
            "output.energy_every=5",
        ],
    );
}

#[test]
fn a_paper_run_with_filter_and_eq38_is_bit_identical_at_1_and_2_threads() {
    same_at_1_and_2_threads(
        "run_paper",
        &[
            "run",
            "--no-store",
            "--quiet",
            "--set",
            "formulation.variant=paper",
            "--set",
            "lattice.n=11",
            "--set",
            "output.energy_every=5",
        ],
    );
}

#[test]
fn a_spectrum_is_bit_identical_at_1_and_2_threads() {
    for (name, variant) in [
        ("spectrum_paper", "paper"),
        ("spectrum_galerkin", "galerkin"),
    ] {
        let v = format!("formulation.variant={variant}");
        same_at_1_and_2_threads(
            name,
            &[
                "spectrum",
                "--no-store",
                "--set",
                &v,
                "--set",
                "lattice.n=5",
            ],
        );
    }
}

#[test]
fn a_study_is_bit_identical_at_1_and_2_threads_and_jobs() {
    // Two geometries, five points: the paper at h/dx 1 with and without eq. (38) (the others
    // load the first's operators), the first also with L stored `symmetric` and `stencil`
    // (the names contain it), galerkin with f32 operator values; 1 thread and 1 job
    // against 2 threads and 2 jobs. The runs and the store
    // are inside the compared directory (so both thread counts assemble for themselves).
    for t in [1, 2] {
        let d = super::common::scratch(&format!("determinism_study_{t}"));
        let (ts, ds) = (t.to_string(), d.to_string_lossy().into_owned());
        let (runs, store) = (format!("{ds}/runs"), format!("{ds}/store"));
        spm(&[
            "--threads", &ts, "study", "--n", "9", "--only",
            "paper_h1_n9_a0.1_eq38_f64,paper_h1_n9_a0.1_none_f64,galerkin_h0.65_n9_g0.13_a0_interpolate_f32",
            "--out", &format!("{ds}/out"), "--runs", &runs, "--store", &store,
            // At 2 threads also 2 jobs: the two geometries run at once.
            "--jobs", &ts,
        ]);
    }
    let strip_store = |d: &str| {
        let mut m = outputs(&super::common::scratch_path(d));
        m.retain(|k, _| !k.starts_with("store"));
        m
    };
    let (a, b) = (
        strip_store("determinism_study_1"),
        strip_store("determinism_study_2"),
    );
    assert!(a.keys().any(|k| k.ends_with("study.csv")), "{:?}", a.keys());
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, v) in &a {
        assert!(v == &b[k], "study: {k} differs between 1 and 2 threads");
    }
    let csv = String::from_utf8(
        a.iter()
            .find(|(k, _)| k.ends_with("study.csv"))
            .unwrap()
            .1
            .clone(),
    )
    .unwrap();
    assert_eq!(csv.lines().count(), 6, "{csv}");
    assert!(
        csv.lines().skip(1).all(|l| l.contains(",completed,")),
        "{csv}"
    );
}
