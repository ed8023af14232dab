//! The Lamb errors the README states, pinned: the default scene (galerkin, 15³), the paper's
//! formulation at 15³ and galerkin at 29³, every receiver at its requested position against
//! Pekeris' solution there (spm-analytic), on the fixed comparison grid; and how the
//! band-limited error moves under refinement at a fixed band.
//!
//! The pinned values are read from README.md's table between `<!-- pinned-accuracy -->`
//! markers, so a change that moves an error must update that table (and the docs it comes
//! from) in the same commit.

use spm::run::{run, RunOptions, Summary};
use spm::scene::spec::{Comparison, SceneSpec, DEFAULT_SCENE_TOML};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Relative tolerance of a pinned value: the table's 3 significant digits are within 0.5 %
/// of the run's; 3 % leaves room for another platform's libm in the reference's quadrature
/// and the wavelet transform, and no more (a regression of the method is larger).
const PINNED_TOLERANCE: f64 = 0.03;

/// The runs of the table by its first column, and the lattices of the convergence check.
const RUNS: [(&str, &[&str]); 4] = [
    ("galerkin 15³ (default)", &[]),
    ("galerkin 22³", &["lattice.n=22"]),
    ("galerkin 29³", &["lattice.n=29"]),
    ("paper 15³", &["formulation.variant=paper"]),
];

/// Each run of [`RUNS`] once (the tests of this file and of `transmitting` share them): its
/// summary and output directory.
pub(super) fn runs() -> &'static BTreeMap<&'static str, (Summary, PathBuf)> {
    static RUNS_DONE: OnceLock<BTreeMap<&'static str, (Summary, PathBuf)>> = OnceLock::new();
    RUNS_DONE.get_or_init(|| {
        RUNS.iter()
            .map(|&(name, sets)| {
                let mut o: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
                o.push("output.plots=false".into());
                let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
                let out = super::common::scratch(&format!("accuracy-{}", sets.join("-")));
                let mut opts = RunOptions::new(&out);
                opts.quiet = true;
                (name, (run(&spec, &opts).unwrap(), out))
            })
            .collect()
    })
}

/// README.md's pinned table: (run, receiver, [raw, low-passed, EM, PM]).
fn pinned_table() -> Vec<(String, String, [f64; 4])> {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let body = readme
        .split("<!-- pinned-accuracy -->")
        .nth(1)
        .expect("README.md has a <!-- pinned-accuracy --> table");
    body.lines()
        .skip_while(|l| !l.starts_with("|---"))
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c: Vec<&str> = l.split('|').map(str::trim).collect();
            let v = |i: usize| c[i].parse::<f64>().unwrap_or_else(|_| panic!("{l}"));
            (c[1].to_string(), c[2].to_string(), [v(3), v(4), v(5), v(6)])
        })
        .collect()
}

#[test]
fn the_readme_s_lamb_errors_hold_at_every_receiver() {
    let table = pinned_table();
    assert_eq!(table.len(), 9, "three runs × three receivers");
    let mut off = Vec::new();
    for (name, receiver, want) in &table {
        let (s, _) = &runs()[name.as_str()];
        let r = &s.results.receivers[receiver.as_str()];
        assert_eq!(
            r.distance, 0.0,
            "{name} {receiver}: the receivers sit on particles here"
        );
        let m = r.metrics.as_ref().unwrap();
        let got = [m.rel_l2, m.rel_l2_lowpass, m.tf_em, m.tf_pm];
        for (k, (g, w)) in got.iter().zip(want).enumerate() {
            if !((g / w - 1.0).abs() <= PINNED_TOLERANCE) {
                let what = ["raw", "low-passed", "EM", "PM"][k];
                off.push(format!("{name} {receiver} {what}: run {g:.4}, README {w}"));
            }
        }
    }
    assert!(
        off.is_empty(),
        "errors moved from README.md's table:\n{}",
        off.join("\n")
    );
}

/// The low-passed error of `receiver` in run `name`, recomputed from its outputs with the
/// low-pass at `hz` (the same band on every lattice).
fn lowpassed_at(name: &str, receiver: &str, hz: f64) -> f64 {
    let (s, out) = &runs()[name];
    let cmp = Comparison {
        lowpass_hz: hz,
        lowpass_ppw: None,
        ..s.comparison.unwrap()
    };
    let m = spm::run::metrics::from_outputs(out, receiver, false, 2, &cmp).unwrap();
    m.unwrap().rel_l2_lowpass
}

/// Under refinement at a fixed band (f < 1/3, the 15³ lattice's 6 points per S wavelength),
/// measured 15³ / 22³ / 29³: x5 0.0323 / 0.0238 / 0.0206 falls at every step; the centre,
/// a particle at 15³ and 29³ but between four particles at 22³ (where galerkin's field is
/// the average of their coefficients), 0.0415 / 0.0525 / 0.0133 falls from 15³ to 29³ only;
/// x6, 1 from the transmitting face x = 7 whose Lysmer–Kuhlemeyer reflection arrives
/// inside [0, 6], 0.0503 / 0.0444 / 0.0474 stays at that reflection's level (in a box twice
/// as wide, 0.039 at 15³'s spacing and 0.017 at 29³'s: README, Accuracy).
#[test]
fn the_band_limited_error_falls_under_refinement_where_the_lattice_holds_the_receiver() {
    let hz = 1.0 / 3.0;
    let at = |name: &str, receiver: &str| lowpassed_at(name, receiver, hz);
    let x5 = [
        at("galerkin 15³ (default)", "x5"),
        at("galerkin 22³", "x5"),
        at("galerkin 29³", "x5"),
    ];
    assert!(x5[0] > x5[1] && x5[1] > x5[2], "x5: {x5:?}");
    let centre = [
        at("galerkin 15³ (default)", "centre"),
        at("galerkin 29³", "centre"),
    ];
    assert!(centre[1] < 0.5 * centre[0], "centre: {centre:?}");
    // The table's values at the default band are the runs' own (the recomputation is the
    // run's metric).
    let (s, _) = &runs()["galerkin 29³"];
    let m = s.results.receivers["x6"].metrics.as_ref().unwrap();
    assert_eq!(
        lowpassed_at("galerkin 29³", "x6", m.lowpass_hz),
        m.rel_l2_lowpass
    );
}
