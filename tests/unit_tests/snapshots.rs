//! Wavefield snapshots: every `.vtp` parses with an independent VTK XML reader (the vtkio
//! crate), holds the particles, the fields asked for and the tags; `snapshots.pvd` lists every
//! file with its time; the fields equal the receivers' values at the same level.

use spm::run::{run, RunOptions};
use spm::scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use vtkio::model::{Attribute, DataSet, Piece, Vtk};

fn arrays(path: &std::path::Path) -> (usize, Vec<(String, usize, Vec<f64>)>) {
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("{}: not PolyData", path.display())
    };
    assert_eq!(pieces.len(), 1);
    let Piece::Inline(piece) = pieces.into_iter().next().unwrap() else {
        panic!("an inline piece")
    };
    let points = piece.points.cast_into::<f64>().unwrap();
    let verts = piece.verts.expect("vertex cells");
    assert_eq!(verts.num_cells(), points.len() / 3, "one vertex per point");
    let out = piece
        .data
        .point
        .into_iter()
        .map(|a| match a {
            Attribute::DataArray(d) => {
                let comps = d.elem.num_comp() as usize;
                (d.name, comps, d.data.cast_into::<f64>().unwrap())
            }
            other => panic!("unexpected attribute {other:?}"),
        })
        .collect();
    (points.len() / 3, out)
}

#[test]
fn snapshots_parse_list_their_times_and_hold_the_fields() {
    let o: Vec<String> = [
        "lattice.n=9",
        "time.duration=3",
        "output.plots=false",
        "output.snapshot_every=4",
        "output.snapshot_times=[1.5]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
    let out = super::common::scratch("snapshots");
    let mut opts = RunOptions::new(&out);
    opts.quiet = true;
    let s = run(&spec, &opts).unwrap();
    let dt = s.dt;
    let rep = s.snapshots.clone().expect("snapshots reported");
    // Levels 0, 4, 8, ... up to the last recorded level, and the one nearest t = 1.5.
    let last = s.steps - 1;
    let mut levels: Vec<u64> = (0..=last).step_by(4).collect();
    levels.push((1.5 / dt).round() as u64);
    levels.sort_unstable();
    levels.dedup();
    assert_eq!(rep.files, levels.len());
    let pvd = std::fs::read_to_string(out.join("snapshots.pvd")).unwrap();
    let listed: Vec<(f64, String)> = pvd
        .lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let attr = |k: &str| {
                l.split(&format!("{k}=\""))
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap()
                    .to_string()
            };
            (attr("timestep").parse().unwrap(), attr("file"))
        })
        .collect();
    assert_eq!(listed.len(), levels.len(), "{pvd}");
    let npz_t: Vec<f64> = {
        let csv = std::fs::read_to_string(out.join("receivers").join("centre.csv")).unwrap();
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect()
    };
    let centre: Vec<Vec<f64>> =
        std::fs::read_to_string(out.join("receivers").join("centre.smoothed.csv"))
            .or_else(|_| std::fs::read_to_string(out.join("receivers").join("centre.csv")))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
    let particle = s.results.receivers["centre"].particle;
    for ((t, file), &level) in listed.iter().zip(&levels) {
        assert_eq!(*file, format!("snapshots/step_{level:06}.vtp"));
        assert!(
            (t - level as f64 * dt).abs() <= 1e-12 * t.max(1.0),
            "{t} vs level {level}"
        );
        let (n, arrays) = arrays(&out.join(file));
        assert_eq!(n, s.particles);
        let names: Vec<&str> = arrays.iter().map(|a| a.0.as_str()).collect();
        for want in [
            "u",
            "v",
            "speed",
            "face_x_min",
            "face_z_max",
            "load",
            "receiver",
        ] {
            assert!(names.contains(&want), "{file}: no {want} in {names:?}");
        }
        let get = |name: &str| &arrays.iter().find(|a| a.0 == name).unwrap().2;
        // The particle values at the centre receiver equal its recorded raw row.
        let row = &centre[level as usize];
        assert!((row[0] - npz_t[level as usize]).abs() == 0.0);
        for i in 0..3 {
            assert_eq!(get("u")[3 * particle + i], row[1 + i], "{file}: u_{i}");
            assert!(
                (get("v")[3 * particle + i] - row[4 + i]).abs()
                    <= 1e-12 * row[4 + i].abs().max(1e-300)
            );
        }
        assert_eq!(get("receiver")[particle], 1.0);
        assert_eq!(
            get("load")[particle],
            1.0,
            "the centre lies in the load patch"
        );
        // z_min is free (code 1), the other faces transmitting (code 2).
        assert_eq!(get("face_z_min")[particle], 1.0);
        assert!(get("face_z_max").iter().all(|&c| c == 0.0 || c == 2.0));
        assert_eq!(get("face_z_max").iter().filter(|&&c| c == 2.0).count(), 81);
    }
}

#[test]
fn only_the_fields_asked_for_are_written() {
    let o: Vec<String> = [
        "lattice.n=7",
        "time.duration=0.5",
        "output.plots=false",
        "output.snapshot_every=1",
        "output.snapshot_fields=[\"speed\"]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
    let out = super::common::scratch("snapshots-speed");
    let mut opts = RunOptions::new(&out);
    opts.quiet = true;
    run(&spec, &opts).unwrap();
    let (_, arrays) = arrays(&out.join("snapshots").join("step_000001.vtp"));
    let names: Vec<&str> = arrays.iter().map(|a| a.0.as_str()).collect();
    assert!(
        names.contains(&"speed") && !names.contains(&"u") && !names.contains(&"v"),
        "{names:?}"
    );
    // A bad field name is refused with its key.
    let bad = SceneSpec::parse_with_overrides(
        DEFAULT_SCENE_TOML,
        &["output.snapshot_fields=[\"stress\"]".to_string()],
    )
    .and_then(|s| s.validate().map(|_| s));
    let msg = bad.unwrap_err().to_string();
    assert!(msg.contains("output.snapshot_fields[0]"), "{msg}");
}

#[test]
fn each_case_tags_its_own_loads_and_receivers() {
    let o: Vec<String> = [
        "lattice.n=7",
        "domain.max=[3,3,3]",
        "boundary={}",
        "time.duration=0.3",
        "output.plots=false",
        "output.snapshot_every=1000",
        "output.snapshot_fields=[\"u\"]",
        "reference.kind=\"none\"",
        "loads=[]",
        "receivers=[]",
        r#"cases=[
  {name="a", loads=[{type="traction",face="z_min",min=[1,1,0],max=[2,2,0],traction=[0,0,1]}],
   receivers=[{name="c",position=[1.5,1.5,0]}]},
  {name="b", loads=[{type="traction",face="z_min",min=[0,0,0],max=[0.7,0.7,0],traction=[0,0,1]},
                    {type="traction",face="x_max",min=[3,1,1],max=[3,2,2],traction=[1,0,0]}],
   receivers=[{name="p",position=[3,3,3]},{name="q",position=[0,0,0]}]}
]"#,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
    let out = super::common::scratch("snapshots-cases");
    let mut opts = RunOptions::new(&out);
    opts.quiet = true;
    let s = run(&spec, &opts).unwrap();
    let p = spec.particles().unwrap();
    // dx = 0.5: the lattice index of a position.
    let at = |x: [f64; 3]| {
        (0..p.len())
            .find(|&a| (0..3).all(|i| (p.positions[a][i] - x[i]).abs() < 1e-9))
            .unwrap()
    };
    for (case, loads, receivers) in [
        (
            "a",
            vec![(at([1.5, 1.5, 0.0]), 1.0), (at([0.0, 0.0, 0.0]), 0.0)],
            vec![(at([1.5, 1.5, 0.0]), 1.0)],
        ),
        (
            "b",
            vec![
                (at([1.5, 1.5, 0.0]), 0.0),
                (at([0.5, 0.5, 0.0]), 1.0),
                (at([3.0, 1.5, 1.5]), 2.0),
            ],
            vec![
                (at([3.0, 3.0, 3.0]), 1.0),
                (at([0.0, 0.0, 0.0]), 2.0),
                (at([1.5, 1.5, 0.0]), 0.0),
            ],
        ),
    ] {
        let (_, arrays) = arrays(&out.join(case).join("snapshots").join("step_000000.vtp"));
        let get = |name: &str| &arrays.iter().find(|a| a.0 == name).unwrap().2;
        for (a, want) in loads {
            assert_eq!(
                get("load")[a],
                want,
                "case {case}: load tag of particle {a}"
            );
        }
        for (a, want) in receivers {
            assert_eq!(
                get("receiver")[a],
                want,
                "case {case}: receiver tag of particle {a}"
            );
        }
        // Per case, as many receiver-tagged particles as the case has receivers.
        let tagged = get("receiver").iter().filter(|&&r| r > 0.0).count();
        assert_eq!(tagged, s.cases[case].receivers.len(), "case {case}");
    }
}

/// With absorbing faces, a snapshot tags the damped particles (`layer` 1, the others 0) and
/// the layer's outer face with the absorbing code (6).
#[test]
fn snapshots_tag_the_absorbing_layers() {
    let o: Vec<String> = [
        "lattice.n=7",
        "boundary.x_max=\"absorbing\"",
        "absorbing.width=3",
        "output.snapshot_every=50",
        "output.plots=false",
        "time.duration=1",
        "reference.kind=\"none\"",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
    let out = super::common::scratch("snapshots-layer");
    let mut opts = RunOptions::new(&out);
    opts.quiet = true;
    run(&spec, &opts).unwrap();
    let file = std::fs::read_dir(out.join("snapshots"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "vtp"))
        .expect("a snapshot");
    let (n, arrays) = arrays(&file);
    let get = |name: &str| &arrays.iter().find(|a| a.0 == name).unwrap().2;
    let p = spec.particles().unwrap();
    let d = spec.layer_damping(&p).unwrap().unwrap();
    assert_eq!(n, p.len());
    let layer = get("layer");
    for a in 0..n {
        assert_eq!(layer[a], f64::from(u8::from(d[a] > 0.0)), "particle {a}");
    }
    // 3 of the 10 lattice planes in x are damped: 3 · 7 · 7 particles.
    assert_eq!(layer.iter().filter(|&&v| v == 1.0).count(), 3 * 7 * 7);
    let outer = get("face_x_max");
    assert!(outer.iter().all(|&v| v == 0.0 || v == 6.0));
    assert_eq!(outer.iter().filter(|&&v| v == 6.0).count(), 7 * 7);
}
