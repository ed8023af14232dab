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

#[test]
fn every_case_reports_every_problem_and_shared_settings_once() {
    let found = keys_of(&[
        "loads=[]",
        "receivers=[]",
        "reference.kind=\"none\"",
        "output.record_every=0",
        r#"cases=[
  {name="a", receivers=[{name="r",position=[3,3,9]},{name="s",position=[-1,3,0]}]},
  {name="b", loads=[{type="traction",face="z_min",min=[3,3,1],max=[4,4,1],traction=[0,0,1]}],
   receivers=[{name="r",position=[9,3,0]}]}
]"#,
    ]);
    let text = found.join("\n");
    for key in [
        "cases[0].receivers[0].position[2]",
        "cases[0].receivers[1].position[0]",
        "cases[1].loads[0].min[2]",
        "cases[1].receivers[0].position[0]",
    ] {
        assert!(text.contains(key), "{key} not reported:\n{text}");
    }
    // The scene's own setting, wrong for both cases, once and without a case.
    let record: Vec<&String> = found
        .iter()
        .filter(|p| p.contains("output.record_every"))
        .collect();
    assert_eq!(record.len(), 1, "{text}");
    assert!(!record[0].contains("in case"), "{text}");
}

/// A paper scene (fixed faces) with a clamped base and the given overrides.
fn fixed_scene(extra: &[&str]) -> Vec<String> {
    let mut o: Vec<String> = [
        "formulation.variant=\"paper\"",
        "lattice.n=9",
        "domain.max=[4,4,4]",
        "boundary={z_max=\"fixed\"}",
        "reference.kind=\"none\"",
        "receivers=[]",
        "loads=[{type=\"traction\",face=\"z_min\",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1]}]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    o
}

#[test]
fn fixed_faces_that_disagree_on_their_edge_are_refused() {
    let problems = |extra: &[&str]| {
        let (_, p) = SceneSpec::check_text(DEFAULT_SCENE_TOML, &fixed_scene(extra));
        p.iter().map(|p| p.to_string()).collect::<Vec<_>>()
    };
    // One fixed face driven, the others free: compatible.
    let pull = "displacements=[{face=\"z_max\",displacement=[0,0,0.01]}]";
    assert!(problems(&[pull]).is_empty(), "{:?}", problems(&[pull]));
    // A side face fixed at zero meets the driven base on an edge: refused, both named.
    let both = problems(&["boundary={z_max=\"fixed\",x_min=\"fixed\"}", pull]);
    assert_eq!(both.len(), 1, "{both:?}");
    assert!(
        both[0].contains("displacements[0].face")
            && both[0].contains("boundary.x_min at zero")
            && both[0].contains("boundary.z_max by displacements[0]"),
        "{both:?}"
    );
    // The same displacement on both faces: compatible; a different time function: not.
    let same = "displacements=[{face=\"z_max\",displacement=[0,0,0.01]},{face=\"x_min\",displacement=[0,0,0.01]}]";
    assert!(problems(&["boundary={z_max=\"fixed\",x_min=\"fixed\"}", same]).is_empty());
    let later = "displacements=[{face=\"z_max\",displacement=[0,0,0.01]},{face=\"x_min\",displacement=[0,0,0.01],time={type=\"step\",start=1}}]";
    let p = problems(&["boundary={z_max=\"fixed\",x_min=\"fixed\"}", later]);
    assert!(
        p.len() == 1 && p[0].contains("displacements[1].face"),
        "{p:?}"
    );
    // Opposite fixed faces share no edge: compatible whatever they prescribe.
    let opposite = "displacements=[{face=\"z_max\",displacement=[0,0,0.01]}]";
    assert!(problems(&[
        "boundary={z_max=\"fixed\",z_min=\"fixed\"}",
        opposite,
        "loads=[]"
    ])
    .is_empty());
}

#[test]
fn a_load_reaching_a_fixed_edge_is_noted_with_its_share() {
    let notes = |extra: &[&str]| {
        SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &fixed_scene(extra))
            .unwrap()
            .notes()
    };
    assert!(notes(&[]).is_empty());
    assert!(SceneSpec::parse(DEFAULT_SCENE_TOML)
        .unwrap()
        .notes()
        .is_empty());
    // dx = 0.5: the load on [0, 1] × [1.5, 2.5] of z_min next to a fixed x_min loses the
    // strip x < 0.25 of the edge's particles, a quarter of its area.
    let n = notes(&[
        "boundary={x_min=\"fixed\"}",
        "loads=[{type=\"traction\",face=\"z_min\",min=[0,1.5,0],max=[1,2.5,0],traction=[0,0,1]}]",
    ]);
    assert_eq!(n.len(), 1, "{n:?}");
    // The run reports what the paper's traction operator puts on the prescribed particles:
    // more than the quarter of the patch (B spreads each particle's traction over its
    // support), and nothing without the fixed face.
    let on_prescribed = |boundary: &str| {
        let o = fixed_scene(&[
            boundary,
            "loads=[{type=\"traction\",face=\"z_min\",min=[0,1.5,0],max=[1,2.5,0],traction=[0,0,1]}]",
            "time.duration=0.2",
            "output.plots=false",
        ]);
        let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
        let mut opts = spm::run::RunOptions::new(super::common::scratch("check-fixed-edge"));
        opts.quiet = true;
        let s = spm::run::run(&spec, &opts).unwrap();
        let l = &s.results.loads[0];
        l.resultant_on_prescribed[2] / l.resultant_applied[2]
    };
    let share = on_prescribed("boundary={x_min=\"fixed\"}");
    assert!(share > 0.25 && share < 0.5, "{share}");
    assert_eq!(on_prescribed("boundary={z_max=\"fixed\"}"), 0.0);
    assert!(
        n[0].contains("loads[0]") && n[0].contains("x_min") && n[0].contains("25.0 %"),
        "{n:?}"
    );
}

/// `[reference]`'s comparison settings: each bad value is named with what was expected.
#[test]
fn the_comparison_settings_are_checked() {
    let expect = |set: &[&str], key: &str, what: &str| {
        let text = keys_of(set).join("\n");
        assert!(
            text.contains(key) && text.contains(what),
            "{set:?}:\n{text}"
        );
    };
    expect(
        &["reference.lowpass_ppw=-1"],
        "reference.lowpass_ppw",
        "> 0",
    );
    expect(
        &["reference.sample_interval=0"],
        "reference.sample_interval",
        "> 0",
    );
    expect(
        &["reference.lowpass_ppw=6", "reference.lowpass_hz=1"],
        "reference.lowpass_hz",
        "one sets the other",
    );
    expect(
        &["reference.sample_interval=2"],
        "reference.sample_interval",
        "ten samples",
    );
    // c_s/(ppw dx) = 1/(0.01 · 0.5) = 200 above the grid's Nyquist 100.
    expect(
        &["reference.lowpass_ppw=0.01"],
        "reference.lowpass_ppw",
        "Nyquist",
    );
    expect(
        &["reference.lowpass_hz=150"],
        "reference.lowpass_hz",
        "Nyquist",
    );
    expect(
        &["reference.kind=\"none\"", "reference.lowpass_hz=1"],
        "reference.lowpass_hz",
        "nothing is compared",
    );
    expect(
        &[
            "formulation.variant=paper",
            "receivers=[{name=\"a\",position=[3,3,0],snap=\"exact\"}]",
        ],
        "receivers[0].snap",
        "interpolate",
    );
    assert!(keys_of(&["reference.lowpass_hz=0.5", "reference.sample_interval=0.01"]).is_empty());
}
