//! VTK XML PolyData point clouds (ParaView, VisIt and every VTK reader open them): the points
//! as vertex cells, with named point-data arrays. Arrays are inline base64 binary
//! (`format="binary"`, a UInt64 byte count first), the compact form every VTK reader accepts
//! without an appended section.
//!
//! Written here rather than with `vtkio`: its 0.6 release depends on `nom` 3 and
//! `quick-xml` 0.22, which rustc flags for rejection by a future version; the format is a
//! few fixed tags. The tests read every file spm writes with `vtkio` as an independent
//! reader.

use base64::Engine as _;
use std::fmt::Write as _;

/// The values of a point-data array, little-endian in the file.
#[derive(Clone, Copy, Debug)]
pub enum Values<'a> {
    F64(&'a [f64]),
    I32(&'a [i32]),
    I64(&'a [i64]),
    U8(&'a [u8]),
}

impl Values<'_> {
    fn vtk_type(&self) -> &'static str {
        match self {
            Values::F64(_) => "Float64",
            Values::I32(_) => "Int32",
            Values::I64(_) => "Int64",
            Values::U8(_) => "UInt8",
        }
    }

    fn bytes(&self) -> Vec<u8> {
        match self {
            Values::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::I32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::U8(v) => v.to_vec(),
        }
    }
}

/// A named point-data array of `components` values per point.
#[derive(Clone, Copy, Debug)]
pub struct Array<'a> {
    pub name: &'a str,
    pub components: usize,
    pub values: Values<'a>,
}

impl<'a> Array<'a> {
    /// An array of `components` values per point.
    pub fn new(name: &'a str, components: usize, values: Values<'a>) -> Self {
        Self {
            name,
            components,
            values,
        }
    }
}

/// One `<DataArray>`: base64 of the UInt64 byte count and the raw bytes.
fn data_array(out: &mut String, a: &Array<'_>) {
    let _ = write!(
        out,
        "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"binary\">",
        a.values.vtk_type(),
        a.name,
        a.components
    );
    let raw = a.values.bytes();
    let mut data = (raw.len() as u64).to_le_bytes().to_vec();
    data.extend_from_slice(&raw);
    base64::engine::general_purpose::STANDARD.encode_string(&data, out);
    out.push_str("</DataArray>\n");
}

/// The `.vtp` text of a point cloud: `positions` as points and vertex cells, `point_data`
/// in order, `comment` as an XML comment after the declaration. `active` names the
/// point data's active vectors and scalars (ParaView colours by them first).
pub fn point_cloud(
    comment: &str,
    positions: &[[f64; 3]],
    point_data: &[Array<'_>],
    active: Option<(&str, &str)>,
) -> String {
    let n = positions.len();
    let mut s = String::with_capacity(64 * n);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>\n<!-- {comment} -->");
    s.push_str("<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    match active {
        Some((vectors, scalars)) => {
            let _ = writeln!(
                s,
                "      <PointData Vectors=\"{vectors}\" Scalars=\"{scalars}\">"
            );
        }
        None => s.push_str("      <PointData>\n"),
    }
    for a in point_data {
        data_array(&mut s, a);
    }
    s.push_str("      </PointData>\n      <Points>\n");
    let points = Array::new("Points", 3, Values::F64(positions.as_flattened()));
    data_array(&mut s, &points);
    s.push_str("      </Points>\n      <Verts>\n");
    let connectivity: Vec<i64> = (0..n as i64).collect();
    let offsets: Vec<i64> = (1..=n as i64).collect();
    data_array(
        &mut s,
        &Array::new("connectivity", 1, Values::I64(&connectivity)),
    );
    data_array(&mut s, &Array::new("offsets", 1, Values::I64(&offsets)));
    s.push_str("      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    s
}
