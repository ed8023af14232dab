//! `spm check`: every problem of a scene at once, each with its key path.

use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::SceneSpec;

fn keys_of(overrides: &[&str]) -> Vec<String> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let (_, problems) = SceneSpec::check_text(DEFAULT_SCENE_TOML, &o);
    problems.iter().map(|p| p.to_string()).collect()
}

#[test]
fn every_problem_is_reported_with_its_key() {
    let found = keys_of(&[
        "lattice.colour=3",                          // unknown key
        "kernel.h_over_dx=\"wide\"",                 // wrong type
        "material.rho=-1",                           // out of range
        "filter.alpha=2",                            // out of range, another group
        "output.snapshot_fields=[\"p\"]",            // unknown field name
        "receivers=[{name=\"a\",position=[3,3,9]}]", // outside the box
    ]);
    let text = found.join("\n");
    for key in [
        "lattice.colour",
        "kernel.h_over_dx",
        "rho",
        "filter.alpha",
        "receivers[0].position[2]",
    ] {
        assert!(text.contains(key), "{key} not reported:\n{text}");
    }
    assert!(found.len() >= 5, "{text}");
    // Two bad receivers and a bad load: each is reported.
    let found = keys_of(&[
        "receivers=[{name=\"a\",position=[3,3,9]},{name=\"b\",position=[-1,3,0]}]",
        "reference.kind=\"none\"",
    ]);
    let text = found.join("\n");
    assert!(
        text.contains("receivers[0].position[2]") && text.contains("receivers[1].position[0]"),
        "{text}"
    );
    // A valid scene has none; check_text's first problem is what parsing reports.
    assert!(keys_of(&[]).is_empty());
    let one = ["filter.alpha=2".to_string()];
    let first = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &one).unwrap_err();
    assert_eq!(keys_of(&["filter.alpha=2"]), vec![first.to_string()]);
    // A TOML syntax error stops everything else.
    let (spec, p) = SceneSpec::check_text("[lattice\nn = 3", &[]);
    assert!(spec.is_none() && p.len() == 1, "{p:?}");
}

#[test]
fn the_command_fails_with_the_count_and_checks_the_time_step() {
    let e = spm::cli::run([
        "spm",
        "check",
        "--set",
        "filter.alpha=2",
        "--set",
        "lattice.bogus=1",
    ])
    .unwrap_err();
    assert!(e.to_string().contains("2 problems"), "{e}");
    // A fixed time step above the critical one (7³: Δt_c ≈ 0.25 at dx = 7/6).
    let e = spm::cli::run([
        "spm",
        "check",
        "--no-store",
        "--set",
        "lattice.n=7",
        "--set",
        "time.dt=5.0",
    ])
    .unwrap_err();
    assert!(e.to_string().contains("1 problem"), "{e}");
    spm::cli::run([
        "spm",
        "check",
        "--no-store",
        "--set",
        "lattice.n=7",
        "--set",
        "time.dt=0.01",
    ])
    .unwrap();
    // The memory estimate against a limit.
    let e = spm::cli::run([
        "spm",
        "check",
        "--set",
        "lattice.n=200",
        "--memory-limit-gb",
        "0.1",
    ])
    .unwrap_err();
    assert!(e.to_string().contains("1 problem"), "{e}");
}
