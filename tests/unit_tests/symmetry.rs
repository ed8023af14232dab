//! Symmetry and antisymmetry faces: a part of a symmetric scene reproduces the whole.

use spm::run::{run, RunOptions};
use spm::scene::spec::SceneSpec;

fn scene(overrides: &[String]) -> SceneSpec {
    super::common::parse_paper(overrides).unwrap()
}

fn run_rows(name: &str, spec: &SceneSpec) -> Vec<Vec<Vec<f64>>> {
    let out = std::env::temp_dir().join(format!("spm-sym-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut opts = RunOptions::new(&out);
    opts.quiet = true;
    run(spec, &opts).unwrap();
    let mut all = vec![];
    for r in &spec.receivers {
        for suffix in [".csv", ".smoothed.csv"] {
            let text =
                std::fs::read_to_string(out.join("receivers").join(format!("{}{suffix}", r.name)))
                    .unwrap();
            all.push(
                text.lines()
                    .skip(1)
                    .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
                    .collect(),
            );
        }
    }
    all
}

/// max |a − b| / max |b| over every receiver file, row and column but t.
fn relative_difference(a: &[Vec<Vec<f64>>], b: &[Vec<Vec<f64>>]) -> f64 {
    let (mut diff, mut size) = (0.0f64, 0.0f64);
    for (fa, fb) in a.iter().zip(b) {
        assert_eq!(fa.len(), fb.len());
        for (ra, rb) in fa.iter().zip(fb) {
            assert_eq!(ra[0], rb[0]);
            for c in 1..7 {
                diff = diff.max((ra[c] - rb[c]).abs());
                size = size.max(rb[c].abs());
            }
        }
    }
    assert!(size > 0.0);
    diff / size
}

fn common(h: f64) -> Vec<String> {
    vec![
        format!("kernel.h_over_dx={h}"),
        "time.dt=0.05".into(),
        "time.duration=3".into(),
        "reference.kind=\"none\"".into(),
        "output.plots=false".into(),
    ]
}

const RECEIVERS: &str = "receivers=[{name=\"c\",position=[2,2,0]},{name=\"a\",position=[3,2,0]},{name=\"b\",position=[3.5,3,0]},{name=\"d\",position=[2.5,3.5,1.5]}]";

#[test]
fn quarter_model_reproduces_the_full_model() {
    // Full: [0,4]^3, 9^3 points, the paper's options, load on [1.5,2.5]^2 of x3 = 0.
    // Quarter: x1, x2 >= 2 with symmetry faces there, the quarter of the load.
    for h in [1.0, 1.5] {
        let mut full = common(h);
        full.extend([
            "lattice.n=9".to_string(),
            "domain.max=[4,4,4]".into(),
            "loads=[{type=\"traction\",face=\"z_min\",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1]}]".into(),
            RECEIVERS.into(),
        ]);
        let mut quarter = common(h);
        quarter.extend([
            "lattice.n=[5,5,9]".to_string(),
            "domain.min=[2,2,0]".into(),
            "domain.max=[4,4,4]".into(),
            "boundary.x_min=\"symmetry\"".into(),
            "boundary.y_min=\"symmetry\"".into(),
            "loads=[{type=\"traction\",face=\"z_min\",min=[2,2,0],max=[2.5,2.5,0],traction=[0,0,1]}]".into(),
            RECEIVERS.into(),
        ]);
        let a = run_rows(&format!("quarter-{h}"), &scene(&quarter));
        let b = run_rows(&format!("full-{h}"), &scene(&full));
        let d = relative_difference(&a, &b);
        // Only the order of summation differs (folded columns): rounding, amplified by the
        // run's 60 steps, far below 1e-11 (measured 1e-14).
        assert!(d < 1e-11, "h/dx {h}: relative difference {d:e}");
    }
}

#[test]
fn antisymmetry_face_reproduces_a_tangential_load() {
    // A load T = (1, 0, 0) on a patch symmetric about x1 = 2 makes u1 even and u2, u3 odd
    // across that plane: an antisymmetry face.
    let mut full = common(1.0);
    full.extend([
        "lattice.n=9".to_string(),
        "domain.max=[4,4,4]".into(),
        "loads=[{type=\"traction\",face=\"z_min\",min=[1.5,1.0,0],max=[2.5,2.5,0],traction=[1,0,0]}]".into(),
        RECEIVERS.into(),
    ]);
    let mut half = common(1.0);
    half.extend([
        "lattice.n=[5,9,9]".to_string(),
        "domain.min=[2,0,0]".into(),
        "domain.max=[4,4,4]".into(),
        "boundary.x_min=\"antisymmetry\"".into(),
        "loads=[{type=\"traction\",face=\"z_min\",min=[2,1.0,0],max=[2.5,2.5,0],traction=[1,0,0]}]"
            .into(),
        RECEIVERS.into(),
    ]);
    let a = run_rows("anti-half", &scene(&half));
    let b = run_rows("anti-full", &scene(&full));
    let d = relative_difference(&a, &b);
    assert!(d < 1e-11, "relative difference {d:e}");
}

#[test]
fn a_mirror_plane_closer_than_the_support_is_refused() {
    let e = super::common::parse_paper::<String>(&[
        "lattice.n=[3,15,15]".into(),
        "domain.min=[6,0,0]".into(),
        "boundary.x_min=\"symmetry\"".into(),
        "kernel.h_over_dx=1.5".into(),
        "loads=[]".into(),
        "receivers=[]".into(),
        "reference.kind=\"none\"".into(),
    ])
    .map(|s| spm::assembly::assemble_scene(&s, Default::default()).map(|_| ()));
    let msg = match e {
        Err(e) => e.to_string(),
        Ok(Err(e)) => e.to_string(),
        Ok(Ok(())) => panic!("accepted"),
    };
    assert!(
        msg.contains("boundary.x_min") && msg.contains("kernel support"),
        "{msg}"
    );
}
