//! The exports read by the tools users open them with: scipy loads `L.npz`, numpy's
//! eigenvalues match `spm spectrum`'s, the stepping example runs, and a run's misfits are
//! scipy's and ObsPy's on its own traces. The tests install numpy, scipy and ObsPy
//! (tests/python/requirements.txt) into `target/pydeps` with pip, once.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `target/pydeps` with numpy, scipy and ObsPy, installed by pip when missing — once per
/// test process: the tests that call Python run in parallel, and two pip installs into one
/// directory at once would corrupt it.
fn pydeps() -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(install_pydeps).clone()
}

fn install_pydeps() -> PathBuf {
    let dir = root().join("target/pydeps");
    let ok = |d: &Path| {
        Command::new("python3")
            .args(["-c", "import numpy, scipy.sparse, obspy.signal.tf_misfit"])
            .env("PYTHONPATH", d)
            .status()
            .is_ok_and(|s| s.success())
    };
    if !ok(&dir) {
        let status = Command::new("python3")
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "--target",
            ])
            .arg(&dir)
            .arg("-r")
            .arg(root().join("tests/python/requirements.txt"))
            .status()
            .expect("python3 runs");
        assert!(
            status.success(),
            "pip could not install tests/python/requirements.txt"
        );
    }
    assert!(
        ok(&dir),
        "numpy, scipy and obspy do not import from {}",
        dir.display()
    );
    dir
}

pub(super) fn python(script: &str, args: &[&Path]) -> String {
    let out = Command::new("python3")
        .arg(root().join(script))
        .args(args)
        .env("PYTHONPATH", pydeps())
        .output()
        .expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{script} failed:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

#[test]
fn numpy_and_scipy_read_the_exports_and_agree_with_spm() {
    for variant in ["galerkin", "paper"] {
        exports_agree(variant);
    }
}

/// The export of one formulation read by numpy/scipy: spectrum and a few steps.
fn exports_agree(variant: &str) {
    let tmp = std::env::temp_dir().join(format!("spm-python-{}-{variant}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let (ex, sp) = (tmp.join("export"), tmp.join("spectrum"));
    let variant = format!("formulation.variant={variant}");
    let sets = [
        "--set",
        &variant,
        "--set",
        "lattice.n=5",
        "--set",
        "domain.max=[2,2,2]",
        "--set",
        "loads=[]",
        "--set",
        "receivers=[]",
        "--set",
        "reference.kind=\"none\"",
    ];
    let mut a = vec!["spm", "export", "--no-store", "--out", ex.to_str().unwrap()];
    a.extend_from_slice(&sets);
    spm::cli::run(a).unwrap();
    let mut b = vec![
        "spm",
        "spectrum",
        "--no-store",
        "--out",
        sp.to_str().unwrap(),
    ];
    b.extend_from_slice(&sets);
    spm::cli::run(b).unwrap();
    let text = python("docs/examples/spectrum_exported.py", &[&ex, &sp]);
    // "...: largest distance to spm's spectrum: 7.97e-15 of max |lambda|"
    let d: f64 = text
        .split("spectrum: ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("unexpected output:\n{text}"));
    // Two dense eigensolvers on a 375 × 375 matrix: rounding of order 1e-14 max|λ|.
    assert!(
        d < 1e-12,
        "numpy and spm spectra differ by {d:e} of max|λ|:\n{text}"
    );
    let counts: Vec<&str> = text.lines().filter(|l| l.starts_with("complex")).collect();
    let nums: Vec<usize> = counts[0]
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|s| s.parse().ok())
        .collect();
    assert_eq!(nums[nums.len() - 2], nums[nums.len() - 1], "{text}");
    let step = python("docs/examples/step_exported.py", &[&ex]);
    assert!(step.contains("finite: True"), "{step}");
}

/// `OUT/receivers.npz` opens with `numpy.load` and holds the CSV's values (the CSV prints
/// them with Rust's shortest round-trip format, so they agree exactly); the receivers'
/// metadata comes from summary.json.
#[test]
fn numpy_reads_the_receivers() {
    let out = std::env::temp_dir().join(format!("spm-python-npz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    spm::cli::run([
        "spm",
        "run",
        "--no-store",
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
    let text = python("docs/examples/read_receivers.py", &[&out]);
    for name in ["centre", "x5", "x6"] {
        assert!(text.contains(&format!("{name}: particle")), "{text}");
    }
    assert!(
        text.contains("largest npz - csv difference: 0.000e+00"),
        "{text}"
    );
}

/// The misfits of summary.json (raw and low-passed relative L2, Kristeková's EM and PM) of
/// both formulations are scipy's and ObsPy's on the run's own traces
/// (tests/python/run_misfits.py: scipy's natural cubic spline onto the comparison grid,
/// ObsPy's zero-phase low-pass and tf_misfit.em/pm; 1e-9 relative).
#[test]
fn obspy_computes_the_run_s_misfits() {
    let root = std::env::temp_dir().join(format!("spm-python-misfits-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let mut outs = Vec::new();
    for variant in ["galerkin", "paper"] {
        let out = root.join(variant);
        spm::cli::run([
            "spm",
            "run",
            "--no-store",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
            "--set",
            &format!("formulation.variant={variant}"),
            "--set",
            "lattice.n=11",
            "--set",
            "output.plots=false",
        ])
        .unwrap();
        outs.push(out);
    }
    let args: Vec<&Path> = outs.iter().map(PathBuf::as_path).collect();
    let text = python("tests/python/run_misfits.py", &args);
    assert!(
        text.contains("all misfits agree with scipy and ObsPy"),
        "{text}"
    );
    assert_eq!(
        text.matches("largest relative difference").count(),
        12,
        "{text}"
    );
}

/// `output.sac`'s files open with `obspy.read(..., format="SAC")` and hold receivers.npz's
/// traces as float32 with their sampling, start, station, network and component
/// (tests/python/sac_check.py): a galerkin run whose receivers come from a STATIONS file
/// (names longer than 8 characters, networks, a buried station) recorded every 3 steps, and
/// a paper run with two load cases (de-convolved receivers, snapped to particles).
#[test]
fn obspy_reads_the_sac_files() {
    let root = std::env::temp_dir().join(format!("spm-python-sac-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    std::fs::write(
        root.join("STATIONS"),
        "northwest_1 XX 2.0 1.5 0.0 0.0\nsouth_2 YZ 5.5 4.0 0.0 0.0\ndeep DD 3.5 3.5 0 2.25\n",
    )
    .unwrap();
    let scene = root.join("scene.toml");
    std::fs::write(&scene, spm::scene::spec::DEFAULT_SCENE_TOML).unwrap();
    let common = [
        "--no-store",
        "--quiet",
        "--set",
        "lattice.n=9",
        "--set",
        "time.duration=3",
        "--set",
        "output.plots=false",
        "--set",
        "output.sac=true",
        "--set",
        "receivers=[]",
        "--set",
        "reference.kind=\"none\"",
    ];
    let single = root.join("stations");
    let mut a = vec!["spm", "run", scene.to_str().unwrap()];
    a.extend(common);
    a.extend(["--out", single.to_str().unwrap()]);
    a.extend([
        "--set",
        "output.record_every=3",
        "--set",
        "receivers_file=STATIONS",
    ]);
    spm::cli::run(a).unwrap();
    let cases = root.join("cases");
    let mut b = vec!["spm", "run", scene.to_str().unwrap()];
    b.extend(common);
    b.extend([
        "--out",
        cases.to_str().unwrap(),
        "--set",
        "formulation.variant=paper",
        "--set",
        "loads=[]",
        "--set",
        r#"cases=[
          {name="filed", receivers_file="STATIONS", loads=[{type="traction",face="z_min",min=[3,3,0],max=[4,4,0],traction=[0,0,1]}]},
          {name="listed", loads=[{type="traction",face="z_min",min=[1,1,0],max=[3,2,0],traction=[1,0,0]}],
           receivers=[{name="c",position=[3.4,3.6,0]},{name="far",position=[6,6,0],network="N1"}]}]"#,
    ]);
    spm::cli::run(b).unwrap();
    let text = python("tests/python/sac_check.py", &[&single, &cases]);
    assert!(
        text.contains("every SAC file agrees with receivers.npz"),
        "{text}"
    );
    assert_eq!(text.matches(": ok").count(), 3, "{text}");
}

/// LOH.1 (`crates/spm-scene/scenes/loh1.toml`) against pyfk's frequency–wavenumber synthetic
/// of the same layered half-space (tests/python/loh1_fk.py, docs/loh1.md), low-passed below
/// 1 Hz: the relative L2 misfit of every velocity component at stations 1 and 10 below the
/// bounds of docs/loh1.md. Opt-in: the scene takes minutes and several GB, and pyfk is built
/// from source (tests/python/install_fk.sh):
/// `cargo test --release --test unit -- --ignored loh1`.
#[test]
#[ignore = "runs LOH.1 (minutes, GB) and builds pyfk: cargo test --release --test unit -- --ignored loh1"]
fn loh1_matches_the_frequency_wavenumber_synthetic() {
    let scene = root().join("crates/spm-scene/scenes/loh1.toml");
    let text = std::fs::read_to_string(&scene).expect("the LOH.1 scene");
    let spec = spm::scene::spec::SceneSpec::parse(&text).expect("the LOH.1 scene parses");
    let (_, dir) = super::common::run_quiet(&spec, "loh1");
    let install = Command::new("bash")
        .arg(root().join("tests/python/install_fk.sh"))
        .status()
        .expect("bash runs");
    assert!(install.success(), "tests/python/install_fk.sh failed");
    let fk = dir.join("loh1_fk.npz");
    let run_fk = |args: &[&std::ffi::OsStr]| {
        let out = Command::new("python3")
            .arg(root().join("tests/python/loh1_fk.py"))
            .args(args)
            .env("PYTHONPATH", root().join("target/pydeps-fk"))
            .output()
            .expect("python3 runs");
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(
            out.status.success(),
            "loh1_fk.py {args:?}:\n{text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        println!("{text}");
    };
    run_fk(&[
        "--out".as_ref(),
        fk.as_os_str(),
        "--stf".as_ref(),
        "brune".as_ref(),
    ]);
    run_fk(&[
        "compare".as_ref(),
        "--spm".as_ref(),
        dir.as_os_str(),
        "--fk".as_ref(),
        fk.as_os_str(),
        "--fmax".as_ref(),
        "1.0".as_ref(),
        "--max-l2".as_ref(),
        LOH1_MAX_L2.as_ref(),
    ]);
}

/// The misfit bounds of the LOH.1 test, per station (docs/loh1.md measures them).
const LOH1_MAX_L2: &str = "sta01=0.12,sta10=0.12";
