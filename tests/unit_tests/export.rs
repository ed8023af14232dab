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
        "--full",
        "--set",
        "formulation.variant=paper",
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
        "--no-store",
        "--set",
        "formulation.variant=paper",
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

/// The members of a stored (uncompressed) zip archive, checked against their CRC-32.
fn unzip(bytes: &[u8]) -> HashMap<String, Vec<u8>> {
    let u16_at = |i: usize| u16::from_le_bytes([bytes[i], bytes[i + 1]]) as usize;
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    let mut out = HashMap::new();
    let mut i = 0;
    while u32_at(i) == 0x0403_4b50 {
        assert_eq!(u16_at(i + 8), 0, "stored members only");
        let crc = u32_at(i + 14) as u32;
        let size = u32_at(i + 18);
        let (nlen, xlen) = (u16_at(i + 26), u16_at(i + 28));
        let name = String::from_utf8(bytes[i + 30..i + 30 + nlen].to_vec()).unwrap();
        let start = i + 30 + nlen + xlen;
        let data = bytes[start..start + size].to_vec();
        assert_eq!(crc32(&data), crc, "{name}: CRC");
        out.insert(name, data);
        i = start + size;
    }
    out
}

fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0xEDB8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// An .npy member: (descr, shape, raw bytes).
fn npy(bytes: &[u8]) -> (String, String, Vec<u8>) {
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + hlen) % 64, 0, "npy header alignment");
    let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
    let field = |k: &str| {
        let s = &header[header.find(k).unwrap() + k.len()..];
        s[..s.find([',', '}']).unwrap_or(s.len())]
            .trim()
            .to_string()
    };
    let descr = field("'descr': ");
    let shape = header[header.find("'shape': ").unwrap() + 9..]
        .split(')')
        .next()
        .unwrap()
        .to_string()
        + ")";
    (descr, shape, bytes[10 + hlen..].to_vec())
}

#[test]
fn export_from_the_store_writes_scipy_npz() {
    let dir = scratch("export_npz");
    let store = scratch("export_npz_store");
    let (o, st) = (dir.to_str().unwrap(), store.to_str().unwrap());
    let args = [
        "spm",
        "export",
        "--store",
        st,
        "--set",
        "formulation.variant=paper",
        "--set",
        "lattice.n=5",
        "--out",
        o,
    ];
    spm::cli::run(args).unwrap(); // a miss: assembled and saved
    spm::cli::run(args).unwrap(); // a hit: read from the store
    assert_eq!(std::fs::read_dir(&store).unwrap().count(), 1);
    let (_, p, ops) = assembled(&["lattice.n=5"], Par::Rayon);
    let z = unzip(&std::fs::read(dir.join("L.npz")).unwrap());
    let mut names: Vec<_> = z.keys().cloned().collect();
    names.sort();
    assert_eq!(
        names,
        [
            "data.npy",
            "format.npy",
            "indices.npy",
            "indptr.npy",
            "shape.npy"
        ]
    );
    let (d, s, f) = npy(&z["format.npy"]);
    assert_eq!(
        (d.as_str(), s.as_str(), f.as_slice()),
        ("'|S3'", "()", &b"csr"[..])
    );
    let (_, _, shape) = npy(&z["shape.npy"]);
    let n3 = 3 * p.len() as i64;
    assert_eq!(shape, [n3.to_le_bytes(), n3.to_le_bytes()].concat());
    let ints = |b: &[u8]| -> Vec<i64> {
        b.chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let (dd, _, data) = npy(&z["data.npy"]);
    assert_eq!(dd, "'<f8'");
    let data: Vec<f64> = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let indices = ints(&npy(&z["indices.npy"]).2);
    let indptr = ints(&npy(&z["indptr.npy"]).2);
    assert_eq!(indptr.len() as i64, n3 + 1);
    let mut from_npz = HashMap::new();
    for r in 0..n3 as usize {
        for q in indptr[r] as usize..indptr[r + 1] as usize {
            from_npz.insert((r, indices[q] as usize), data[q]);
        }
    }
    let mut count = 0;
    for (r, c, v) in ops.system.triplets() {
        assert_eq!(from_npz[&(r, c)].to_bits(), v.to_bits());
        count += 1;
    }
    assert_eq!(count, from_npz.len());
    assert!(dir.join("dashpot.npy").exists() && dir.join("filter.npz").exists());
}
