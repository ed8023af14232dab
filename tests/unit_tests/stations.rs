//! `receivers_file`: receivers from a STATIONS file (SPECFEM3D Cartesian's format, `STATION
//! NETWORK Y X ELEVATION BURIAL`), read relative to the scene file, at the top level and in a
//! `[[cases]]` entry; every problem named by the file, its line and its column.

use super::common::scratch;
use spm::run::{run, RunOptions};
use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::SceneSpec;
use std::path::{Path, PathBuf};

/// A scene file `dir/scene.toml` (the embedded scene, small, no reference, no receivers of
/// its own, `extra` TOML lines added at the top; with `[[cases]]` in them, no top-level
/// load) and a STATIONS file `dir/stations/STATIONS`.
fn scene_with_stations(dir: &Path, stations: &str, extra: &str) -> PathBuf {
    std::fs::create_dir_all(dir.join("stations")).unwrap();
    std::fs::write(dir.join("stations/STATIONS"), stations).unwrap();
    let mut sets: Vec<String> = [
        "lattice.n=9",
        "time.duration=2",
        "output.plots=false",
        "reference.kind=\"none\"",
        "receivers=[]",
    ]
    .map(String::from)
    .to_vec();
    if extra.starts_with("cases") {
        sets.push("loads=[]".into());
    }
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &sets).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, format!("{extra}\n{}", spec.to_toml())).unwrap();
    path
}

fn spm_run(scene: &Path, out: &Path, sets: &[&str]) -> anyhow::Result<()> {
    let mut args = vec![
        "spm",
        "run",
        scene.to_str().unwrap(),
        "--no-store",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    spm::cli::run(args)
}

const STATIONS: &str = "# STATION NETWORK Y X ELEVATION BURIAL\n\
                        S001 XX 3.5 3.5 0.0 0.0\n\
                        EASTDEEP_9 YY 3.5 5.0 0.0 1.75\n";

#[test]
fn stations_become_the_scene_s_receivers_at_x_y_and_z_min_plus_burial() {
    let dir = scratch("stations-run");
    let scene = scene_with_stations(&dir, STATIONS, "receivers_file = \"stations/STATIONS\"");
    let out = dir.join("out");
    // Run from another working directory's point of view: the path is the scene file's.
    spm_run(&scene, &out, &["output.sac=true"]).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let r = &json["receivers"];
    assert_eq!(r.as_object().unwrap().len(), 2, "{r}");
    // galerkin records the field at the requested point itself.
    assert_eq!(r["S001"]["requested"], serde_json::json!([3.5, 3.5, 0.0]));
    assert_eq!(
        r["EASTDEEP_9"]["requested"],
        serde_json::json!([5.0, 3.5, 1.75])
    );
    assert!(out.join("receivers/EASTDEEP_9.csv").exists());
    // The scene as run lists the stations as receivers (with their networks), no file.
    let ran = SceneSpec::parse(&std::fs::read_to_string(out.join("scene.toml")).unwrap()).unwrap();
    assert_eq!(ran.receivers_file, None);
    let names: Vec<(&str, Option<&str>)> = ran
        .receivers
        .iter()
        .map(|r| (r.name.as_str(), r.network.as_deref()))
        .collect();
    assert_eq!(names, [("S001", Some("XX")), ("EASTDEEP_9", Some("YY"))]);
    // KSTNM is the name's first 8 characters, KNETWK the network, STDP the burial.
    let b = std::fs::read(out.join("sac/EASTDEEP_9.vz.sac")).unwrap();
    use spm::output::sac::{byte, word};
    assert_eq!(&b[byte::KSTNM..byte::KSTNM + 8], b"EASTDEEP");
    assert_eq!(&b[byte::KNETWK..byte::KNETWK + 8], b"YY      ");
    let stdp = f32::from_le_bytes(b[4 * word::STDP..4 * word::STDP + 4].try_into().unwrap());
    assert_eq!(stdp, 1.75);
    // The same stations from the scene's [[receivers]] give the same traces, bit for bit.
    let listed = dir.join("listed");
    let rx = "receivers=[{name=\"S001\",position=[3.5,3.5,0],network=\"XX\"},\
              {name=\"EASTDEEP_9\",position=[5,3.5,1.75],network=\"YY\"}]";
    let plain = scene_with_stations(&dir.join("plain"), STATIONS, "");
    spm_run(&plain, &listed, &["output.sac=true", rx]).unwrap();
    for f in [
        "receivers/S001.csv",
        "receivers/EASTDEEP_9.csv",
        "sac/EASTDEEP_9.vx.sac",
    ] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(listed.join(f)).unwrap(),
            "{f}"
        );
    }
    // A resume or a rerun of the scene as run needs no STATIONS file.
    std::fs::remove_file(dir.join("stations/STATIONS")).unwrap();
    let again = dir.join("again");
    spm_run(&out.join("scene.toml"), &again, &[]).unwrap();
    assert_eq!(
        std::fs::read(out.join("receivers/S001.csv")).unwrap(),
        std::fs::read(again.join("receivers/S001.csv")).unwrap()
    );
}

#[test]
fn a_case_takes_its_receivers_from_a_stations_file() {
    let dir = scratch("stations-cases");
    let cases = "cases = [\n\
        {name = \"filed\", receivers_file = \"stations/STATIONS\", loads = [{type = \"traction\", \
         face = \"z_min\", min = [3, 3, 0], max = [4, 4, 0], traction = [0, 0, 1]}]},\n\
        {name = \"listed\", receivers = [{name = \"c\", position = [3.5, 3.5, 0]}]},\n]";
    let scene = scene_with_stations(&dir, STATIONS, cases);
    let out = dir.join("out");
    spm_run(&scene, &out, &[]).unwrap();
    assert!(out.join("filed/receivers/S001.csv").exists());
    assert!(out.join("filed/receivers/EASTDEEP_9.csv").exists());
    assert!(out.join("listed/receivers/c.csv").exists());
    let ran = SceneSpec::parse(&std::fs::read_to_string(out.join("scene.toml")).unwrap()).unwrap();
    assert_eq!(ran.cases[0].receivers.len(), 2);
    assert_eq!(ran.cases[0].receivers_file, None);
}

/// The run's error (all of its chain) for the scene of `stations` and `extra`.
fn run_error(name: &str, stations: &str, extra: &str) -> String {
    let dir = scratch(name);
    let scene = scene_with_stations(&dir, stations, extra);
    let spec = SceneSpec::parse(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    let mut opts = RunOptions::new(dir.join("out"));
    opts.base_dir = dir.clone();
    opts.quiet = true;
    let e = run(&spec, &opts).unwrap_err().to_string();
    // Nothing was written: the file is read before the output directory is touched.
    assert!(!dir.join("out").exists(), "{e}");
    // `spm check` finds the same problem.
    let c = spm::cli::run(["spm", "check", "--no-store", scene.to_str().unwrap()]).unwrap_err();
    assert!(c.to_string().contains("1 problem"), "{c}");
    let (_, found) = spm::run::stations::check(&spec, &dir);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].to_string(), e);
    e.replace(&dir.display().to_string(), "DIR")
}

#[test]
fn a_bad_station_is_named_by_its_file_line_and_column() {
    let file = "receivers_file = \"stations/STATIONS\"";
    let e = run_error(
        "stations-elevation",
        "A XX 1 1 0 0\nB XX 1 1 12.5 0\n",
        file,
    );
    assert!(
        e.starts_with(
            "receivers_file: DIR/stations/STATIONS line 2, ELEVATION: 12.5: expected 0 (the \
             box's top face, the free surface z = z_min, is flat"
        ),
        "{e}"
    );
    let e = run_error("stations-columns", "A XX 1 1 0\n", file);
    assert_eq!(
        e,
        "receivers_file: DIR/stations/STATIONS line 1, columns: 5 columns, expected 6: STATION \
         NETWORK Y X ELEVATION BURIAL"
    );
    let e = run_error("stations-number", "A XX 1 one 0 0\n", file);
    assert_eq!(
        e,
        "receivers_file: DIR/stations/STATIONS line 1, X: `one` is not a number"
    );
    // What the scene's validation finds in a station's receiver: named the same way.
    let e = run_error("stations-deep", "A XX 1 1 0 0\n\nB XX 1 2 0 9\n", file);
    assert_eq!(
        e,
        "receivers_file: DIR/stations/STATIONS line 3, BURIAL (z = z_min + BURIAL): \
         receivers[1].position[2] = 9: expected a coordinate inside the box, [0, 7]"
    );
    let e = run_error(
        "stations-twice",
        "A XX 1 1 0 0\nB XX 2 1 0 0\nb YY 3 1 0 0\n",
        file,
    );
    assert_eq!(
        e,
        "receivers_file: DIR/stations/STATIONS line 3, STATION: receivers[2].name = b: expected \
         a name no other receiver has, in upper or lower case"
    );
    let e = run_error("stations-network", "A NETWORK_9 1 1 0 0\n", file);
    assert!(
        e.starts_with(
            "receivers_file: DIR/stations/STATIONS line 1, NETWORK: receivers[0].network = \
             \"NETWORK_9\": expected a network code of 1 to 8 characters"
        ),
        "{e}"
    );
    let e = run_error("stations-missing", "", "receivers_file = \"stations/none\"");
    assert!(
        e.starts_with("receivers_file: cannot read DIR/stations/none: "),
        "{e}"
    );
    let e = run_error("stations-empty", "# nothing\n", file);
    assert_eq!(
        e,
        "receivers_file: DIR/stations/STATIONS: no station (one per line: STATION NETWORK Y X \
         ELEVATION BURIAL)"
    );
    // In a case, the key is the case's.
    let case = "cases = [{name = \"one\", receivers_file = \"stations/STATIONS\"}]";
    let e = run_error("stations-case", "A XX 1 1 0 0\nB XX 1 9 0 0\n", case);
    assert_eq!(
        e,
        "cases[0].receivers_file: DIR/stations/STATIONS line 2, X: receivers[1].position[0] = 9: \
         expected a coordinate inside the box, [0, 7]"
    );
}

#[test]
fn a_stations_file_beside_receivers_is_refused_by_the_scene() {
    let p = |o: &[&str]| {
        let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
        let (_, p) = SceneSpec::check_text(DEFAULT_SCENE_TOML, &o);
        p.iter().map(|e| e.to_string()).collect::<Vec<_>>()
    };
    assert_eq!(
        p(&["receivers_file=\"STATIONS\""]),
        ["receivers_file = STATIONS: expected either receivers_file or [[receivers]] entries in \
          one case, not both (the file lists the case's receivers; 3 entries given)"]
    );
    assert_eq!(
        p(&["receivers=[]", "receivers_file=\"\""]),
        [
            "receivers_file = \"\": expected a path to a STATIONS file (STATION NETWORK Y X \
          ELEVATION BURIAL per line), relative to the scene file's directory"
        ]
    );
    let both =
        "cases=[{name=\"a\",receivers_file=\"S\",receivers=[{name=\"c\",position=[1,1,0]}]}]";
    let found = p(&["receivers=[]", "loads=[]", "reference.kind=\"none\"", both]);
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(
        found[0].starts_with("cases[0].receivers_file = S: expected either receivers_file"),
        "{found:?}"
    );
    // A top-level file with [[cases]] is the layout problem of any top-level list.
    let found = p(&[
        "receivers=[]",
        "loads=[]",
        "reference.kind=\"none\"",
        "receivers_file=\"S\"",
        "cases=[{name=\"a\"}]",
    ]);
    assert!(
        found[0].starts_with("cases = 1 cases: expected loads"),
        "{found:?}"
    );
}
