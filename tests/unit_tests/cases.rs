//! Several load cases stepped together, and checkpoint/resume.

use spm::run::{run, RunOptions};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spm-cases-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn geometry() -> Vec<String> {
    [
        "lattice.n=9",
        "domain.max=[4,4,4]",
        "boundary.z_max=\"fixed\"",
        "time.duration=3",
        "output.plots=false",
        "output.energy_every=3",
        "reference.kind=\"none\"",
        "loads=[]",
        "receivers=[]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

const CASES: &str = r#"cases=[
  {name="lamb", loads=[{type="traction",face="z_min",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1]}],
   receivers=[{name="c",position=[2,2,0]},{name="s",position=[3,2,0]}]},
  {name="shear", loads=[{type="traction",face="z_min",min=[0.3,1.1,0],max=[2.2,3.7,0],traction=[1,0.5,0],time={type="ricker",frequency=1.5}}],
   body_forces=[{force=[0,0,-0.1],max=[4,4,1]}],
   receivers=[{name="c",position=[2,2,0]},{name="deep",position=[2,2,2]}]},
  {name="pull", displacements=[{face="z_max",displacement=[0,0,0.01]}],
   receivers=[{name="mid",position=[2,2,2]}]}
]"#;

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = vec![];
    for sub in ["receivers", ""] {
        let d = dir.join(sub);
        let mut names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "csv"))
            .collect();
        names.sort();
        for p in names {
            v.push((
                p.strip_prefix(dir).unwrap().display().to_string(),
                std::fs::read(&p).unwrap(),
            ));
        }
    }
    v
}

#[test]
fn load_cases_stepped_together_equal_each_case_alone_bit_for_bit() {
    let mut o = geometry();
    o.push(CASES.into());
    let spec = super::common::parse_paper(&o).unwrap();
    let mut opts = RunOptions::new(tmp("together"));
    opts.quiet = true;
    let s = run(&spec, &opts).unwrap();
    assert_eq!(s.load_cases, 3);
    assert_eq!(s.cases.len(), 3);
    for (name, case) in spec.load_cases() {
        let mut alone = RunOptions::new(tmp(&format!("alone-{name}")));
        alone.quiet = true;
        let sa = run(&case, &alone).unwrap();
        assert_eq!(sa.dt.to_bits(), s.dt.to_bits());
        let a = files(&alone.out);
        let b = files(&opts.out.join(&name));
        assert!(!a.is_empty());
        assert_eq!(a.len(), b.len(), "{name}");
        for ((fa, da), (fb, db)) in a.iter().zip(&b) {
            assert_eq!(fa, fb);
            assert!(
                da == db,
                "case {name}, {fa}: stepping together changed the result"
            );
        }
        assert!(opts.out.join(&name).join("summary.json").exists());
    }
}

fn spm_bin() -> &'static str {
    env!("CARGO_BIN_EXE_spm")
}

#[test]
fn a_killed_run_resumes_bit_identically() {
    let dir = tmp("ckpt");
    std::fs::create_dir_all(&dir).unwrap();
    let mut o = geometry();
    o.push(CASES.into());
    o.push("output.checkpoint_every=7".into());
    let spec = super::common::parse_paper(&o).unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, spec.to_toml()).unwrap();
    let (whole, cut) = (dir.join("whole"), dir.join("cut"));
    let status = |args: &[&str]| {
        std::process::Command::new(spm_bin())
            .args(args)
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap()
    };
    let sc = scene.to_str().unwrap();
    assert!(status(&[
        "run",
        "--quiet",
        "--no-store",
        sc,
        "--out",
        whole.to_str().unwrap()
    ])
    .success());
    // Killed after step 17: the checkpoint of step 14 survives, and rows after it exist.
    let killed = status(&[
        "run",
        "--quiet",
        "--no-store",
        sc,
        "--out",
        cut.to_str().unwrap(),
        "--abort-after-step",
        "17",
    ]);
    assert!(!killed.success(), "the run was not killed");
    assert!(cut.join("checkpoint.bin").exists());
    // A changed scene is refused, with the reason.
    let original = std::fs::read_to_string(cut.join("scene.toml")).unwrap();
    let changed = original.replace("duration = 3.0", "duration = 4.0");
    assert_ne!(changed, original);
    std::fs::write(cut.join("scene.toml"), &changed).unwrap();
    let out = std::process::Command::new(spm_bin())
        .args([
            "run",
            "--quiet",
            "--no-store",
            "--resume",
            cut.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(
        msg.contains("another scene") && msg.contains("refusing"),
        "{msg}"
    );
    std::fs::write(cut.join("scene.toml"), &original).unwrap();
    // The original scene resumes, bit-identically to the uninterrupted run.
    assert!(status(&[
        "run",
        "--quiet",
        "--no-store",
        "--resume",
        cut.to_str().unwrap()
    ])
    .success());
    for case in ["lamb", "shear", "pull"] {
        let a = files(&whole.join(case));
        let b = files(&cut.join(case));
        assert_eq!(a.len(), b.len());
        for ((fa, da), (_, db)) in a.iter().zip(&b) {
            assert!(da == db, "{case}/{fa}: the resumed run differs");
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cut.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["resumed_from_step"], 14);
    assert!(
        !cut.join("checkpoint.bin").exists(),
        "a completed run keeps no checkpoint"
    );
    // No checkpoint: a clear error.
    let out = std::process::Command::new(spm_bin())
        .args([
            "run",
            "--quiet",
            "--no-store",
            "--resume",
            whole.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("checkpoint.bin"));
}

/// Load cases with different dominant frequencies are compared on one grid, the scene's
/// (1/400 of the shortest dominant period among them): each case's errors equal those of
/// that case run alone on the same grid.
#[test]
fn load_cases_share_the_scene_s_comparison_grid() {
    let patch = "face=\"z_min\",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1]";
    let cases = format!(
        "cases=[{{name=\"slow\",loads=[{{type=\"traction\",{patch},time={{type=\"triangle\",peak_time=1.0}}}}],receivers=[{{name=\"c\",position=[2,2,0]}}]}},\
         {{name=\"fast\",loads=[{{type=\"traction\",{patch},time={{type=\"triangle\",peak_time=0.5}}}}],receivers=[{{name=\"c\",position=[2,2,0]}}]}}]"
    );
    let base = [
        "formulation.variant=galerkin",
        "lattice.n=9",
        "domain.max=[4,4,4]",
        "time.duration=3",
        "output.plots=false",
        "loads=[]",
        "receivers=[]",
    ];
    let mut o: Vec<String> = base.iter().map(|s| s.to_string()).collect();
    o.push(cases);
    let spec =
        spm::scene::SceneSpec::parse_with_overrides(spm::scene::spec::DEFAULT_SCENE_TOML, &o)
            .unwrap();
    let mut opts = RunOptions::new(tmp("grid"));
    opts.quiet = true;
    let s = run(&spec, &opts).unwrap();
    let ds = s.comparison.unwrap().sample_interval;
    assert_eq!(ds, 0.0025, "1/400 of the fast case's period 1");
    for (name, case) in spec.load_cases() {
        let mut alone = case.clone();
        alone.reference.sample_interval = Some(ds);
        let mut ao = RunOptions::new(tmp(&format!("grid-alone-{name}")));
        ao.quiet = true;
        let sa = run(&alone, &ao).unwrap();
        let together = s.cases[&name].receivers["c"].metrics.clone().unwrap();
        assert_eq!(
            sa.results.receivers["c"].metrics.clone().unwrap(),
            together,
            "{name}"
        );
    }
}

const SOURCE_CASES: &str = r#"cases=[
  {name="force", sources=[{type="force",position=[2.1,1.9,2.2],force=[0,0,1],time={type="gaussian",frequency=4.0}}],
   receivers=[{name="c",position=[2,2,0]},{name="deep",position=[2,3,3]}]},
  {name="quake", sources=[{type="moment_tensor",position=[1.7,2.3,2.6],double_couple={strike=30,dip=60,rake=90,m0=1},time={type="brune",frequency=6.0}}],
   receivers=[{name="c",position=[2,2,0]}]},
  {name="both", loads=[{type="traction",face="z_min",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1]}],
   sources=[{type="force",position=[2,2,3],force=[1,0,0],time={type="derivative",of={type="gaussian",frequency=3.0}}}],
   receivers=[{name="s",position=[3,2,0]}]}
]"#;

#[test]
fn point_sources_in_load_cases_equal_each_case_alone_bit_for_bit() {
    let mut o: Vec<String> = geometry()
        .into_iter()
        .filter(|s| !s.starts_with("boundary.z_max"))
        .collect();
    o.push("formulation.variant=\"galerkin\"".into());
    o.push(SOURCE_CASES.into());
    let spec =
        spm::scene::spec::SceneSpec::parse_with_overrides(spm::scene::spec::DEFAULT_SCENE_TOML, &o)
            .unwrap();
    let mut opts = RunOptions::new(tmp("sources-together"));
    opts.quiet = true;
    let s = run(&spec, &opts).unwrap();
    assert_eq!(s.load_cases, 3);
    for (name, case) in spec.load_cases() {
        let mut alone = RunOptions::new(tmp(&format!("sources-alone-{name}")));
        alone.quiet = true;
        run(&case, &alone).unwrap();
        let (a, b) = (files(&alone.out), files(&opts.out.join(&name)));
        assert!(!a.is_empty());
        assert_eq!(a, b, "{name}");
        // The source moved the receivers.
        let rows = String::from_utf8(a[0].1.clone()).unwrap();
        let peak = rows
            .lines()
            .skip(1)
            .flat_map(|l| {
                l.split(',')
                    .skip(1)
                    .map(|x| x.parse::<f64>().unwrap().abs())
            })
            .fold(0.0, f64::max);
        assert!(peak > 1e-6, "{name}: peak {peak:e}");
    }
    // A bad source inside a case is named with the case's key path.
    let bad = SOURCE_CASES.replace("position=[2.1,1.9,2.2]", "position=[2.1,1.9,9]");
    let mut o2 = o.clone();
    *o2.last_mut().unwrap() = bad;
    let e = spm::scene::spec::SceneSpec::parse_with_overrides(
        spm::scene::spec::DEFAULT_SCENE_TOML,
        &o2,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("cases[0].sources[0].position[2]"), "{e}");
}
