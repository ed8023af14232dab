//! NumPy `.npy` arrays and scipy's sparse `.npz` files (`scipy.sparse.load_npz` reads them,
//! `numpy.load` too): a zip archive of uncompressed (stored) `.npy` members `data`,
//! `indices`, `indptr`, `shape`, `format`, exactly as `scipy.sparse.save_npz` writes them.

use spm_core::{BlockCsr, ComponentOperator};
use std::io::{self, Write};
use std::path::Path;

/// An `.npy` (format 1.0) file in memory: `descr` such as `<f8`, a C-order `shape`, raw
/// little-endian `bytes`.
pub fn npy_bytes(descr: &str, shape: &[usize], bytes: &[u8]) -> Vec<u8> {
    let shape = match shape {
        [] => "()".to_string(),
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // Magic (6) + version (2) + length (2) + header + '\n', padded to a multiple of 64.
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + bytes.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(bytes);
    out
}

fn le_f64(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn le_i64(v: &[i64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Writes an `.npy` of f64 values with the given shape.
pub fn write_npy_f64(path: &Path, shape: &[usize], data: &[f64]) -> io::Result<()> {
    std::fs::write(path, npy_bytes("<f8", shape, &le_f64(data)))
}

/// A zip archive of stored (uncompressed) members, as `numpy.savez` writes them; zip64 for
/// members of 4 GiB and more. Deterministic: every member is dated 1980-01-01.
pub fn zip_bytes(members: &[(&str, Vec<u8>)]) -> io::Result<Vec<u8>> {
    use zip::write::SimpleFileOptions;
    let mut zip = zip::ZipWriter::new(io::Cursor::new(Vec::new()));
    for (name, data) in members {
        let options = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .large_file(data.len() as u64 >= u64::from(u32::MAX));
        zip.start_file(*name, options).map_err(io::Error::other)?;
        zip.write_all(data)?;
    }
    Ok(zip.finish().map_err(io::Error::other)?.into_inner())
}

/// A scalar CSR matrix as scipy's `.npz`.
pub fn write_csr_npz(
    path: &Path,
    shape: (usize, usize),
    indptr: &[i64],
    indices: &[i64],
    data: &[f64],
) -> io::Result<()> {
    let shape = [shape.0 as i64, shape.1 as i64];
    let members = [
        (
            "indices.npy",
            npy_bytes("<i8", &[indices.len()], &le_i64(indices)),
        ),
        (
            "indptr.npy",
            npy_bytes("<i8", &[indptr.len()], &le_i64(indptr)),
        ),
        ("format.npy", npy_bytes("|S3", &[], b"csr")),
        ("shape.npy", npy_bytes("<i8", &[2], &le_i64(&shape))),
        ("data.npy", npy_bytes("<f8", &[data.len()], &le_f64(data))),
    ];
    let bytes = zip_bytes(&members)?;
    let mut f = std::fs::File::create(path)?;
    f.write_all(&bytes)
}

/// The scalar 3N × 3M CSR arrays of a block matrix (each block's nine entries, zeros
/// included, so the pattern is the block pattern).
pub fn block_csr_arrays(m: &BlockCsr) -> (Vec<i64>, Vec<i64>, Vec<f64>) {
    let mut indptr = vec![0i64];
    let (mut indices, mut data) = (Vec::new(), Vec::new());
    for a in 0..m.nrows() {
        let row: Vec<_> = m.row(a).collect();
        for i in 0..3 {
            for (b, blk) in &row {
                for k in 0..3 {
                    indices.push((3 * b + k) as i64);
                    data.push(blk[(i, k)]);
                }
            }
            indptr.push(indices.len() as i64);
        }
    }
    (indptr, indices, data)
}

/// The scalar CSR arrays of a component operator: N × M for a scalar one, 3N × 3M (its
/// diagonal blocks) for a per-component one.
pub fn component_csr_arrays(
    m: &ComponentOperator,
) -> ((usize, usize), Vec<i64>, Vec<i64>, Vec<f64>) {
    let mut indptr = vec![0i64];
    let (mut indices, mut data) = (Vec::new(), Vec::new());
    match m {
        ComponentOperator::Scalar(s) => {
            for a in 0..s.nrows() {
                for (c, v) in s.row(a) {
                    indices.push(c as i64);
                    data.push(v);
                }
                indptr.push(indices.len() as i64);
            }
            ((s.nrows(), s.ncols()), indptr, indices, data)
        }
        ComponentOperator::Diagonal(d) => {
            for a in 0..d.nrows() {
                let row: Vec<_> = d.row(a).collect();
                for i in 0..3 {
                    for (c, v) in &row {
                        indices.push((3 * c + i) as i64);
                        data.push(v[i]);
                    }
                    indptr.push(indices.len() as i64);
                }
            }
            ((3 * d.nrows(), 3 * d.ncols()), indptr, indices, data)
        }
    }
}
