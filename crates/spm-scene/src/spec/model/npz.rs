//! A gridded model as a plain `.npz` (`numpy.savez` or `numpy.savez_compressed`): 1-D
//! arrays `x`, `y`, `z` (the grid's coordinates, strictly increasing, at least two nodes
//! each) and 3-D arrays `rho`, `c_p`, `c_s` of shape (len(x), len(y), len(z)), C order
//! (`rho[i, j, k]` at (`x[i]`, `y[j]`, `z[k]`)), float64 or float32 of either byte order.
//!
//! ```python
//! np.savez("model.npz", x=x, y=y, z=z, rho=rho, c_p=c_p, c_s=c_s)
//! ```
//!
//! The `.npy` members are read by their header (the NumPy format of
//! `numpy.lib.format`, versions 1–3): `descr`, `fortran_order`, `shape`.

use super::{check_axis, Block, ModelProblem};
use std::io::Read;

/// The arrays of a model `.npz`, in order.
pub const ARRAYS: [&str; 6] = ["x", "y", "z", "rho", "c_p", "c_s"];

/// An array of an `.npy` member: its shape and values (as f64).
struct Array {
    shape: Vec<usize>,
    values: Vec<f64>,
}

/// The text of `key`'s value in an `.npy` header dict (`'descr': '<f8', …`), up to the next
/// top-level comma (a shape's tuple whole).
fn header_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let start = header.find(&format!("'{key}'"))? + key.len() + 2;
    let rest = header[start..].trim_start().strip_prefix(':')?.trim_start();
    let end = if rest.starts_with('(') {
        rest.find(')')? + 1
    } else {
        rest.find([',', '}']).unwrap_or(rest.len())
    };
    Some(rest[..end].trim())
}

/// Parses one `.npy` member (`name` for the messages).
fn parse_npy(name: &str, bytes: &[u8]) -> Result<Array, ModelProblem> {
    let bad = |found: String| {
        ModelProblem::new(
            format!("member {name}.npy: {found}"),
            "an .npy array (numpy.save's format) of float64 or float32 in C order",
        )
    };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("no .npy magic number".into()));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(bad(format!(".npy format version {v}"))),
    };
    let header = bytes
        .get(start..start + len)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("a truncated or non-text header".into()))?;
    let descr = header_value(header, "descr")
        .map(|d| d.trim_matches(['\'', '"']))
        .ok_or_else(|| bad("no descr in the header".into()))?;
    let (size, big) = match descr {
        "<f8" => (8, false),
        ">f8" => (8, true),
        "<f4" => (4, false),
        ">f4" => (4, true),
        d => return Err(bad(format!("dtype {d}"))),
    };
    if header_value(header, "fortran_order") != Some("False") {
        return Err(bad(
            "fortran_order is not False (write numpy.ascontiguousarray(a))".into(),
        ));
    }
    let shape_text = header_value(header, "shape").ok_or_else(|| bad("no shape".into()))?;
    let shape = shape_text
        .trim_matches(['(', ')'])
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|_| bad(format!("shape {shape_text}")))?;
    let count = shape
        .iter()
        .try_fold(1usize, |a, &n| a.checked_mul(n))
        .ok_or_else(|| bad(format!("shape {shape_text}")))?;
    let data = &bytes[start + len..];
    if Some(data.len()) != count.checked_mul(size) {
        return Err(bad(format!(
            "{} data bytes for shape {shape_text} of {size}-byte floats (expected {})",
            data.len(),
            count.saturating_mul(size)
        )));
    }
    let values = data
        .chunks_exact(size)
        .map(|c| match (size, big) {
            (8, false) => f64::from_le_bytes(c.try_into().expect("8 bytes")),
            (8, true) => f64::from_be_bytes(c.try_into().expect("8 bytes")),
            (_, false) => f32::from_le_bytes(c.try_into().expect("4 bytes")) as f64,
            (_, true) => f32::from_be_bytes(c.try_into().expect("4 bytes")) as f64,
        })
        .collect();
    Ok(Array { shape, values })
}

/// The one block of a model `.npz`'s bytes: every array present with its shape, the axes
/// strictly increasing (the node values are checked by the caller).
pub fn read(bytes: &[u8]) -> Result<Block, ModelProblem> {
    let expected = "an .npz with arrays x, y, z (1-D) and rho, c_p, c_s (3-D)";
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| ModelProblem::new(format!("not a zip archive ({e})"), expected))?;
    let mut present: Vec<String> = zip
        .file_names()
        .map(|n| n.trim_end_matches(".npy").to_string())
        .collect();
    present.sort();
    let mut arrays = Vec::with_capacity(ARRAYS.len());
    for name in ARRAYS {
        let mut member = match zip.by_name(&format!("{name}.npy")) {
            Ok(m) => m,
            Err(zip::result::ZipError::FileNotFound) => {
                return Err(ModelProblem::new(
                    format!("no array {name} (arrays: {})", present.join(", ")),
                    expected,
                ));
            }
            Err(e) => {
                return Err(ModelProblem::new(
                    format!("member {name}.npy: {e}"),
                    expected,
                ))
            }
        };
        let mut data = Vec::with_capacity(member.size() as usize);
        member.read_to_end(&mut data).map_err(|e| {
            ModelProblem::new(format!("member {name}.npy cannot be read: {e}"), expected)
        })?;
        arrays.push(parse_npy(name, &data)?);
    }
    let mut axes: [Vec<f64>; 3] = Default::default();
    for a in 0..3 {
        if arrays[a].shape.len() != 1 {
            return Err(ModelProblem::new(
                format!("{} has shape {:?}", ARRAYS[a], arrays[a].shape),
                format!("a 1-D array {}", ARRAYS[a]),
            ));
        }
        axes[a] = std::mem::take(&mut arrays[a].values);
        check_axis(ARRAYS[a], &axes[a])?;
    }
    let dims = [axes[0].len(), axes[1].len(), axes[2].len()];
    for a in 3..6 {
        if arrays[a].shape != dims {
            return Err(ModelProblem::new(
                format!("{} has shape {:?}", ARRAYS[a], arrays[a].shape),
                format!(
                    "shape (len(x), len(y), len(z)) = ({}, {}, {}), C order",
                    dims[0], dims[1], dims[2]
                ),
            ));
        }
    }
    let mut values = arrays.into_iter().skip(3).map(|a| a.values);
    let (rho, c_p, c_s) = (
        values.next().expect("rho"),
        values.next().expect("c_p"),
        values.next().expect("c_s"),
    );
    Ok(Block {
        axes,
        rho,
        c_p,
        c_s,
    })
}
