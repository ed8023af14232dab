//! Bad input gets a clear error naming the parameter.

use super::common::scene;
use spm::assembly::{assemble_scene, AssemblyError, AssemblyParams};

fn err(o: &str) -> String {
    super::common::parse_paper(&[o.to_string()])
        .unwrap_err()
        .to_string()
}

#[test]
fn each_bad_parameter_is_named() {
    for (o, key) in [
        ("kernel.h_over_dx=0", "kernel.h_over_dx"),
        ("kernel.h_over_dx=-0.5", "kernel.h_over_dx"),
        ("kernel.h_over_dx=inf", "kernel.h_over_dx"),
        ("lattice.n=1", "lattice.n"),
        ("lattice.n=[15,0,15]", "lattice.n[1]"),
        ("domain.max=[0,7,7]", "domain.max[0]"),
        ("domain.min=[0,8,0]", "domain.max[1]"),
        ("domain.min=[0,nan,0]", "domain.min/max[1]"),
        ("material.lambda=-0.6667", "material.lambda"),
        ("material.mu=0", "material.mu"),
        ("material.mu=-1", "material.mu"),
        ("material.rho=0", "material.rho"),
        ("material.rho=nan", "material.rho"),
        ("lattice.jitter=0.5", "lattice.jitter"),
        ("lattice.spacing=0.5", "lattice"),
        ("deconvolution.iterations=0", "deconvolution.iterations"),
        ("deconvolution.iterations=17", "deconvolution.iterations"),
        ("operators.precision=\"f16\"", "operators.precision"),
    ] {
        let e = err(o);
        assert!(e.contains(key), "{o}: `{e}` does not name {key}");
    }
}

#[test]
fn too_large_lattices_are_refused_with_the_estimate_before_allocating() {
    // 10^9 particles: refused from the estimate alone (nothing of that size is allocated).
    let spec = scene(&["lattice.n=1000"]);
    let e = assemble_scene(
        &spec,
        AssemblyParams {
            memory_limit: Some(16 << 30),
            ..Default::default()
        },
    )
    .unwrap_err();
    match &e {
        AssemblyError::TooLarge {
            estimate,
            limit,
            particles,
            ..
        } => {
            assert_eq!(*particles, 1_000_000_000);
            assert!(*estimate > *limit);
        }
        other => panic!("expected TooLarge, got {other}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("GB") && msg.contains("lattice.n"), "{msg}");
    // And a small scene against a tiny limit.
    let e = assemble_scene(
        &scene(&[]),
        AssemblyParams {
            memory_limit: Some(1 << 20),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, AssemblyError::TooLarge { .. }), "{e}");
}

#[test]
fn de_convolution_options_that_would_do_nothing_are_refused() {
    let e = |o: &[&str]| {
        super::common::parse_paper(o)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    // Iterations of a method that does not iterate.
    let m = e(&["deconvolution.method=none", "deconvolution.iterations=2"]);
    assert!(
        m.contains("deconvolution.iterations") && m.contains("none"),
        "{m}"
    );
    // Van Cittert de-convolves the paper's smoothed field, not galerkin's coefficients.
    let m = e(&[
        "formulation.variant=galerkin",
        "deconvolution.method=van_cittert",
    ]);
    assert!(
        m.contains("deconvolution.method") && m.contains("van_cittert"),
        "{m}"
    );
    // Both iterations parse where they apply.
    for method in ["eq38", "van_cittert"] {
        let spec = super::common::parse_paper(&[
            format!("deconvolution.method={method}"),
            "deconvolution.iterations=4".to_string(),
        ])
        .unwrap();
        assert_eq!(spec.deconvolution.iterations, 4);
    }
}

#[test]
fn a_study_pattern_that_selects_nothing_is_refused_with_the_pattern() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spm"))
        .args(["study", "--n", "9", "--only", "galerkin_h0.7_n9", "--out"])
        .arg(super::common::scratch("study_only_nothing"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(
        msg.contains("--only galerkin_h0.7_n9") && msg.contains("no point"),
        "{msg}"
    );
}
