//! The formats read back: the zip container member by member, CSV rows and their errors,
//! a VTK point cloud's structure.

use spm_output::{csv, npz, vtk};

#[test]
fn an_npz_archive_holds_its_members_stored_and_byte_identical() {
    let a = npz::npy_bytes("<f8", &[2], &[1.5f64, -2.0].map(f64::to_le_bytes).concat());
    let b = npz::npy_bytes("|S3", &[], b"csr");
    let bytes = npz::zip_bytes(&[("a.npy", a.clone()), ("b.npy", b.clone())]).unwrap();
    // The same input gives the same archive (no clock in it).
    assert_eq!(
        bytes,
        npz::zip_bytes(&[("a.npy", a.clone()), ("b.npy", b.clone())]).unwrap()
    );
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    assert_eq!(zip.len(), 2);
    for (name, want) in [("a.npy", &a), ("b.npy", &b)] {
        let mut f = zip.by_name(name).unwrap();
        assert_eq!(f.compression(), zip::CompressionMethod::Stored);
        let mut got = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut got).unwrap();
        assert_eq!(&got, want, "{name}");
    }
    // numpy's header: magic, version 1.0, a header padded to a multiple of 64 bytes.
    assert_eq!(&a[..8], b"\x93NUMPY\x01\x00");
    let header = u16::from_le_bytes([a[8], a[9]]) as usize;
    assert_eq!((10 + header) % 64, 0);
    assert_eq!(a.len(), 10 + header + 16);
}

#[test]
fn csv_rows_parse_and_bad_fields_name_their_line() {
    let dir = std::env::temp_dir().join(format!("spm-output-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.csv");
    std::fs::write(&good, "t,u\n0,1.5\n0.1,NaN\n").unwrap();
    let rows = csv::read_rows(&good).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0], vec![0.0, 1.5]);
    assert!(rows[1][1].is_nan());
    assert_eq!(csv::read_rows_of::<2>(&good).unwrap()[0], [0.0, 1.5]);
    let e = csv::read_rows_of::<3>(&good).unwrap_err().to_string();
    assert!(e.ends_with("line 2: 2 fields, expected 3"), "{e}");
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,u\n0,1\n0.1,x\n").unwrap();
    let e = csv::read_rows(&bad).unwrap_err().to_string();
    assert!(
        e.ends_with("line 3: field 2 (\"x\") is not a number"),
        "{e}"
    );
    assert!(csv::read_rows(&dir.join("missing.csv")).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_point_cloud_has_one_vertex_per_point_and_every_array() {
    let points = [[0.0, 0.0, 0.0], [1.0, 0.5, 0.25]];
    let text = vtk::point_cloud(
        "test",
        &points,
        &[
            vtk::Array::new("u", 3, vtk::Values::F64(&[0.0; 6])),
            vtk::Array::new("tag", 1, vtk::Values::U8(&[1, 2])),
        ],
        Some(("u", "tag")),
    );
    assert!(text.starts_with("<?xml version=\"1.0\"?>\n<!-- test -->\n<VTKFile type=\"PolyData\""));
    assert!(text.contains("NumberOfPoints=\"2\" NumberOfVerts=\"2\""));
    assert!(text.contains("<PointData Vectors=\"u\" Scalars=\"tag\">"));
    for name in ["u", "tag", "Points", "connectivity", "offsets"] {
        assert!(text.contains(&format!("Name=\"{name}\"")), "{name}");
    }
    // The UInt8 tags: a UInt64 byte count (2) and the bytes 1, 2, base64.
    use base64::Engine as _;
    let tags = base64::engine::general_purpose::STANDARD
        .encode([2u64.to_le_bytes().as_slice(), &[1, 2]].concat());
    assert!(text.contains(&format!("format=\"binary\">{tags}</DataArray>")));
}
