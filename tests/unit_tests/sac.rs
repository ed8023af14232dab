//! `output.sac`: the receivers' traces as SAC files, written only when asked, each holding
//! its component of the recorded rows as 32-bit floats with the header the format defines
//! (ObsPy reads them back: `unit::python::obspy_reads_the_sac_files`).

use super::common::scratch;
use spm::output::sac::{byte, word, HEADER_BYTES};
use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::SceneSpec;
use std::path::Path;

/// A small run of the embedded scene (galerkin) into `out` with `sets`.
fn run_small(out: &Path, sets: &[&str]) {
    let mut args = vec![
        "spm",
        "run",
        "--no-store",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "lattice.n=9",
        "--set",
        "time.duration=2",
        "--set",
        "output.plots=false",
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    spm::cli::run(args).unwrap();
}

fn f32_at(b: &[u8], w: usize) -> f32 {
    f32::from_le_bytes(b[4 * w..4 * w + 4].try_into().unwrap())
}
fn i32_at(b: &[u8], w: usize) -> i32 {
    i32::from_le_bytes(b[4 * w..4 * w + 4].try_into().unwrap())
}
fn text_at(b: &[u8], at: usize) -> String {
    String::from_utf8(b[at..at + 8].to_vec()).unwrap()
}

#[test]
fn sac_files_hold_every_component_of_every_receiver_and_only_when_asked() {
    let root = scratch("sac-files");
    // Not asked: no SAC directory (and the scene as run does not mention the option).
    let plain = root.join("plain");
    run_small(&plain, &[]);
    assert!(!plain.join("sac").exists());
    let toml = std::fs::read_to_string(plain.join("scene.toml")).unwrap();
    assert!(!toml.contains("sac"), "{toml}");

    let out = root.join("sac");
    run_small(&out, &["output.sac=true", "output.record_every=3"]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let dt = json["dt"].as_f64().unwrap();
    let mut files: Vec<String> = std::fs::read_dir(out.join("sac"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    let mut expected = Vec::new();
    for name in ["centre", "x5", "x6"] {
        for c in ["ux", "uy", "uz", "vx", "vy", "vz"] {
            expected.push(format!("{name}.{c}.sac"));
        }
    }
    expected.sort();
    assert_eq!(files, expected);
    for name in ["centre", "x5", "x6"] {
        let rows = spm::output::csv::read_rows(&out.join(format!("receivers/{name}.csv"))).unwrap();
        // The receiver's recorded position, from summary.json.
        let pos: Vec<f64> = json["receivers"][name]["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (c, comp) in ["ux", "uy", "uz", "vx", "vy", "vz"].iter().enumerate() {
            let b = std::fs::read(out.join(format!("sac/{name}.{comp}.sac"))).unwrap();
            assert_eq!(b.len(), HEADER_BYTES + 4 * rows.len(), "{name}.{comp}");
            assert_eq!(i32_at(&b, word::NVHDR), 6);
            assert_eq!(i32_at(&b, word::NPTS) as usize, rows.len());
            assert_eq!(i32_at(&b, word::IFTYPE), 1);
            assert_eq!(i32_at(&b, word::IDEP), if c < 3 { 6 } else { 7 });
            assert_eq!(i32_at(&b, word::LEVEN), 1);
            assert_eq!(f32_at(&b, word::DELTA), (3.0 * dt) as f32);
            assert_eq!(f32_at(&b, word::B), rows[0][0] as f32);
            assert_eq!(f32_at(&b, word::E), rows[rows.len() - 1][0] as f32);
            assert_eq!(text_at(&b, byte::KSTNM), format!("{name:<8}"));
            assert_eq!(text_at(&b, byte::KCMPNM), format!("{comp:<8}"));
            assert_eq!(text_at(&b, byte::KNETWK), "-12345  ");
            for k in 0..3 {
                assert_eq!(f32_at(&b, word::USER0 + k), pos[k] as f32);
            }
            // The embedded scene's free surface is z_min = 0: the receivers lie on it.
            assert_eq!((f32_at(&b, word::STEL), f32_at(&b, word::STDP)), (0.0, 0.0));
            // The samples: the CSV's column (shortest round trip, so the f64 itself) as f32.
            for (k, row) in rows.iter().enumerate() {
                assert_eq!(f32_at(&b, 158 + k), row[1 + c] as f32, "{name}.{comp}[{k}]");
            }
        }
    }
    // Rows every 3 steps from t = 0.
    let rows = spm::output::csv::read_rows(&out.join("receivers/centre.csv")).unwrap();
    assert!((rows[1][0] - 3.0 * dt).abs() < 1e-12);
}

fn problems(overrides: &[&str]) -> Vec<String> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let (_, p) = SceneSpec::check_text(DEFAULT_SCENE_TOML, &o);
    p.iter().map(|e| e.to_string()).collect()
}

#[test]
fn sac_station_names_must_differ_in_their_first_8_characters() {
    let rx = "receivers=[{name=\"station_a1\",position=[3.5,3.5,0]},\
              {name=\"x5\",position=[5,3.5,0]},{name=\"STATION_A2\",position=[6,3.5,0]}]";
    // Without SAC files the names are distinct outputs.
    assert!(problems(&[rx]).is_empty());
    assert_eq!(
        problems(&[rx, "output.sac=true"]),
        vec![
            "receivers[2].name = STATION_A2: expected a name whose first 8 characters differ \
             from those of receivers[0] = station_a1, in upper or lower case (output.sac = true \
             writes them as the SAC station name KSTNM, 8 characters long)"
        ]
    );
    // Networks fit KNETWK's 8 characters.
    let net = |n: &str| format!("receivers=[{{name=\"a\",position=[3.5,3.5,0],network=\"{n}\"}}]");
    assert!(problems(&[&net("XX")]).is_empty());
    for bad in ["", "NINECHARS", "X Y"] {
        let p = problems(&[&net(bad)]);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(
            p[0].starts_with(&format!(
                "receivers[0].network = {bad:?}: expected a network code"
            )),
            "{p:?}"
        );
    }
    // The option is written to the scene as run only when set, and reads back.
    let spec =
        SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &["output.sac=true".into()]).unwrap();
    assert!(spec.output.sac);
    assert!(spec.to_toml().contains("sac = true"));
    assert_eq!(SceneSpec::parse(&spec.to_toml()).unwrap(), spec);
    assert!(!SceneSpec::paper_default().to_toml().contains("sac"));
}

#[test]
fn a_case_named_sac_is_refused_and_a_rerun_removes_the_old_sac_files() {
    let p = problems(&[
        "receivers=[]",
        "loads=[]",
        "reference.kind=\"none\"",
        "cases=[{name=\"SAC\"}]",
    ]);
    assert!(
        p.iter().any(|e| e
            .starts_with("cases[0].name = SAC: expected a name other than the run's own outputs")),
        "{p:?}"
    );
    // A rerun of the scene without SAC files takes the old ones away with its other outputs.
    let out = scratch("sac-rerun").join("out");
    run_small(&out, &["output.sac=true"]);
    assert!(out.join("sac/centre.vz.sac").exists());
    spm::cli::run([
        "spm",
        "run",
        "--no-store",
        "--quiet",
        "--overwrite",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "lattice.n=9",
        "--set",
        "time.duration=2",
        "--set",
        "output.plots=false",
    ])
    .unwrap();
    assert!(!out.join("sac").exists());
}

#[test]
fn a_diverged_run_writes_no_sac_files() {
    // Three times the critical step (about 0.33 on this lattice): the run blows up within
    // its steps, its last rows near the blow-up bound, far beyond SAC's 32-bit floats.
    let out = scratch("sac-diverged").join("out");
    let e = spm::cli::run([
        "spm",
        "run",
        "--no-store",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "lattice.n=9",
        "--set",
        "time.duration=400",
        "--set",
        "time.dt=1.0",
        "--set",
        "time.allow_unstable=true",
        "--set",
        "output.plots=false",
        "--set",
        "output.sac=true",
        "--set",
        "reference.kind=\"none\"",
    ])
    .unwrap_err();
    assert!(format!("{e:#}").contains("diverged"), "{e:#}");
    assert!(out.join("receivers.npz").exists() && out.join("summary.json").exists());
    assert!(!out.join("sac").exists());
}
