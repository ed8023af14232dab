//! `spm export` in-process: every file, Matrix Market values identical to the operators.

use super::common::{assembled, scratch};
use spm::core::Par;
use std::collections::HashMap;

fn read_mtx(path: &std::path::Path) -> ((usize, usize), HashMap<(usize, usize), f64>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("%%MatrixMarket matrix coordinate real general")
    );
    let mut lines = lines.skip_while(|l| l.starts_with('%'));
    let dims: Vec<usize> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    let mut m = HashMap::new();
    for l in lines {
        let f: Vec<&str> = l.split_whitespace().collect();
        let key = (
            f[0].parse::<usize>().unwrap() - 1,
            f[1].parse::<usize>().unwrap() - 1,
        );
        assert!(
            m.insert(key, f[2].parse::<f64>().unwrap()).is_none(),
            "duplicate entry {key:?}"
        );
    }
    assert_eq!(m.len(), dims[2]);
    ((dims[0], dims[1]), m)
}

#[test]
fn export_writes_every_operator_readably() {
    let dir = scratch("export");
    let out = dir.to_str().unwrap();
    spm::cli::run([
        "spm",
        "export",
        "--set",
        "lattice.n=5",
        "--set",
        "kernel.h_over_dx=1.2",
        "--out",
        out,
    ])
    .unwrap();
    let (_, p, ops) = assembled(&["lattice.n=5", "kernel.h_over_dx=1.2"], Par::Rayon);
    let n = p.len();
    let nb = p.boundary.len();
    for (name, m) in [
        ("K.mtx", &ops.stiffness),
        ("Gamma.mtx", &ops.boundary),
        ("L.mtx", &ops.system),
    ] {
        let (dims, entries) = read_mtx(&dir.join(name));
        assert_eq!(dims, (3 * n, 3 * n), "{name}");
        for (r, c, v) in m.triplets() {
            assert_eq!(
                entries[&(r, c)].to_bits(),
                v.to_bits(),
                "{name} ({r}, {c}) round-trips bit for bit"
            );
        }
    }
    for (name, m, cols) in [
        ("B.mtx", ops.traction.as_scalar().unwrap(), nb),
        (
            "filter.mtx",
            ops.filter.as_ref().unwrap().as_scalar().unwrap(),
            n,
        ),
        (
            "deconvolution.mtx",
            ops.deconvolution.as_ref().unwrap().as_scalar().unwrap(),
            n,
        ),
    ] {
        let (dims, entries) = read_mtx(&dir.join(name));
        assert_eq!(dims, (n, cols), "{name}");
        for (r, c, v) in m.triplets() {
            assert_eq!(entries[&(r, c)].to_bits(), v.to_bits());
        }
    }
    let csv = std::fs::read_to_string(dir.join("points.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..8],
        &["index", "x", "y", "z", "V", "A", "alpha", "FV"]
    );
    assert_eq!(lines.count(), n);
}

#[test]
fn export_skips_operators_the_scene_does_not_use() {
    let dir = scratch("export_minimal");
    let out = dir.to_str().unwrap();
    spm::cli::run([
        "spm",
        "export",
        "--set",
        "lattice.n=4",
        "--set",
        "filter.alpha=0",
        "--set",
        "deconvolution.method=none",
        "--out",
        out,
    ])
    .unwrap();
    assert!(dir.join("L.mtx").exists());
    assert!(!dir.join("filter.mtx").exists() && !dir.join("deconvolution.mtx").exists());
}
