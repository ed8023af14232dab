//! Item 12: messages a user reads — one problem once, in the scene's words, with the key.

use super::{problems, refused};
use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::SceneSpec;

/// Asserts that `spm check` reports exactly `expected` for `overrides` (in this order) and
/// that the run's validation refuses the scene with the first of them.
fn reports(overrides: &[&str], expected: &[&str]) {
    assert_eq!(problems(overrides), expected, "{overrides:?}");
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let err = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap_err();
    assert_eq!(err.to_string(), expected[0], "the run's first problem");
}

/// Words of serde or of spm's types that a message must not show.
const INTERNALS: [&str; 11] = [
    "untagged enum",
    "internally tagged",
    "PointsPerSide",
    "DtSpec",
    "struct ",
    "expected u64",
    "expected usize",
    "expected f64",
    "string only",
    "string or map",
    "variant identifier",
];

/// Item 12 (material twice): a material problem was listed twice by `spm check`, by the
/// material's own check and again by the reference's, which reads the material. Now once:
/// "material.mu = -1: expected a number > 0 (the shear modulus)" and "material = lambda, mu
/// and poisson given: expected exactly one pair of (lambda, mu), (young, poisson) or (c_p,
/// c_s), both members given".
#[test]
fn a_material_problem_is_listed_once() {
    reports(
        &["material.mu=-1"],
        &["material.mu = -1: expected a number > 0 (the shear modulus)"],
    );
    reports(
        &["material.poisson=0.7"],
        &[
            "material = lambda, mu and poisson given: expected exactly one pair of (lambda, \
           mu), (young, poisson) or (c_p, c_s), both members given",
        ],
    );
}

/// Item 12 (serde internals): `lattice.n = "abc"` and `time.dt = "x"` were "data did not
/// match any variant of untagged enum PointsPerSide" (and `DtSpec`), other wrong types
/// "expected u64", "expected struct LatticeSection", "expected internally tagged enum
/// LoadSpec", a number for a face type "invalid type: unit variant, expected string only".
/// Now: "scene file: lattice.n: invalid type: string \"abc\", expected an integer >= 2
/// (points per side, boundary included) or [nx, ny, nz]", "scene file: time.dt: invalid
/// value: string \"x\", expected \"auto\" or a time step > 0 in the scene's time unit",
/// "scene file: boundary.x_min: invalid type: integer `7`, expected one of `free`,
/// `transmitting`, `fixed`, `symmetry`, `antisymmetry`, `absorbing` (a string)", and so on.
#[test]
fn wrong_types_are_told_what_the_key_takes_not_serde_s_names() {
    const N: &str = "expected an integer >= 2 (points per side, boundary included) or [nx, ny, nz]";
    const DT: &str = "expected \"auto\" or a time step > 0 in the scene's time unit";
    for (o, message) in [
        (
            "lattice.n=abc",
            format!("scene file: lattice.n: invalid type: string \"abc\", {N}"),
        ),
        (
            "lattice.n=[1]",
            format!("scene file: lattice.n: invalid length 1, {N}"),
        ),
        (
            "lattice.n=[2,2,2,2]",
            format!("scene file: lattice.n: invalid length 4, {N}"),
        ),
        (
            "lattice.n=-3",
            format!("scene file: lattice.n: invalid value: integer `-3`, {N}"),
        ),
        (
            "lattice.n=[2,2,\"x\"]",
            "scene file: lattice.n[2]: invalid type: string \"x\", expected an integer >= 2 \
             (points on that side, boundary included)"
                .into(),
        ),
        (
            "time.dt=\"x\"",
            format!("scene file: time.dt: invalid value: string \"x\", {DT}"),
        ),
        (
            "time.dt=[1]",
            format!("scene file: time.dt: invalid type: sequence, {DT}"),
        ),
        (
            "lattice.seed=-1",
            "scene file: lattice.seed: invalid value: integer `-1`, expected an integer >= 0"
                .into(),
        ),
        (
            "lattice=1",
            "scene file: lattice: invalid type: integer `1`, expected a table".into(),
        ),
        (
            "loads=[1]",
            "scene file: loads[0]: invalid type: integer `1`, expected a table with type = \
             \"traction\" (a load)"
                .into(),
        ),
        (
            "boundary.x_min=7",
            "scene file: boundary.x_min: invalid type: integer `7`, expected one of `free`, \
             `transmitting`, `fixed`, `symmetry`, `antisymmetry`, `absorbing` (a string)"
                .into(),
        ),
        (
            "loads[0].face=7",
            "scene file: loads[0].face: invalid type: integer `7`, expected one of `x_min`, \
             `x_max`, `y_min`, `y_max`, `z_min`, `z_max` (a string)"
                .into(),
        ),
        (
            "domain.max=[\"a\",1,2]",
            "scene file: domain.max[0]: invalid type: string \"a\", expected a number".into(),
        ),
    ] {
        reports(&[o], &[&message]);
        assert!(!INTERNALS.iter().any(|w| message.contains(w)), "{message}");
    }
    // A valid per-axis lattice still reads.
    assert!(problems(&["lattice.n=[7,8,9]"]).is_empty());
}

/// Item 12 (doubled prefix): a load corner off its face read "loads[0].min[2] = 1: 0: the
/// face z_min is the plane x3 = 0", and `--set loads[0].min[2]=1` was refused as an unknown
/// top-level key `loads[0]`. Now `--set` indexes an existing entry and the message is
/// "loads[0].min[2] = 1: expected 0: the corners of a load lie on the face z_min, the plane
/// x3 = 0"; an index past the list is "--set loads[3].min = 1: expected an index of an
/// existing entry: `loads` has 1 entry (indices from 0)".
#[test]
fn a_load_off_its_face_is_said_once_and_set_can_index_entries() {
    reports(
        &["loads[0].min[2]=1"],
        &[
            "loads[0].min[2] = 1: expected 0: the corners of a load lie on the face z_min, the \
             plane x3 = 0",
        ],
    );
    refused(&["loads[0].min[2]=1"], "loads[0].min[2]", "the face z_min");
    reports(
        &["loads[3].min=1"],
        &[
            "--set loads[3].min = 1: expected an index of an existing entry: `loads` has 1 \
           entry (indices from 0)",
        ],
    );
    let s =
        SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &["receivers[2].position[0]=4".into()])
            .unwrap();
    assert_eq!(s.receivers[2].position, [4.0, 3.5, 0.0]);
}

/// Item 12 (u64 max): `--set lattice.n=18446744073709551615`, which TOML cannot hold, was
/// taken as text and reported as "invalid type: string", and `1e400` likewise. Now: "--set
/// lattice.n = 18446744073709551615: expected an integer from -9223372036854775808 to
/// 9223372036854775807 (TOML's integers are 64-bit signed)" and "--set time.dt = 1e400:
/// expected a number of magnitude at most 1.7976931348623157e308 (f64)"; in a scene file,
/// the TOML error at the line says the same instead of "u64 value was too large".
#[test]
fn numbers_toml_cannot_hold_are_refused_as_such() {
    const INT: &str = "expected an integer from -9223372036854775808 to 9223372036854775807 \
                       (TOML's integers are 64-bit signed)";
    for o in [
        "lattice.n=18446744073709551615",
        "lattice.seed=18446744073709551616",
        "lattice.n=-99999999999999999999",
    ] {
        let (key, raw) = o.split_once('=').unwrap();
        reports(&[o], &[&format!("--set {key} = {raw}: {INT}")]);
    }
    reports(
        &["time.dt=1e400"],
        &[
            "--set time.dt = 1e400: expected a number of magnitude at most \
           1.7976931348623157e308 (f64)",
        ],
    );
    // A bare word is still text.
    assert!(problems(&["formulation.variant=paper"]).is_empty());
    let text = DEFAULT_SCENE_TOML.replace("n = 15", "n = 15\nseed = 18446744073709551615");
    let (_, p) = SceneSpec::check_text(&text, &[]);
    let p = p[0].to_string();
    assert!(
        p.contains("seed = 18446744073709551615") && p.contains(INT),
        "{p}"
    );
}

/// Item 12 (1e100 box): `domain.max = [1e100, 1e100, 1e100]` passed `spm check` and the run
/// failed after the assembly with "the operator is zero" (the kernel's derivatives, which
/// divide by h⁵, underflow); 1e-300 likewise, `kernel.h_over_dx = 1e300` and moduli of 1e300
/// too. Now the check refuses them first: "domain.max[0] = 1e100: expected a box whose side
/// along x1 (here 1e100) over lattice.n[0] - 1 = 14 cells gives a lattice spacing (here
/// 7.142857142857143e98) in [1e-30, 1e30] (the operators are computed in the scene's units,
/// and beyond this range f64 cannot hold the kernel's derivatives, which divide by h^5;
/// change the length unit)", "kernel.h_over_dx = 1e300: expected a number that makes the
/// smoothing length h = kernel.h_over_dx dx (here 5e299) lie in [1e-30, 1e30] …",
/// "material.rho = 1e300: expected a value that makes the density rho (here 1e300) lie in
/// [1e-60, 1e60] …".
#[test]
fn boxes_and_materials_beyond_f64_s_reach_are_refused_before_the_assembly() {
    reports(
        &["domain.max=[1e100,1e100,1e100]"],
        &[
            "domain.max[0] = 1e100: expected a box whose side along x1 (here 1e100) over \
           lattice.n[0] - 1 = 14 cells gives a lattice spacing (here 7.142857142857143e98) in \
           [1e-30, 1e30] (the operators are computed in the scene's units, and beyond this \
           range f64 cannot hold the kernel's derivatives, which divide by h^5; change the \
           length unit)",
        ],
    );
    refused(
        &["domain.max=[7,7,1e-300]"],
        "domain.max[2]",
        "lattice spacing (here 7.142857142857143e-302) in [1e-30, 1e30]",
    );
    refused(
        &["domain.max=[1e-29,1e-29,1e-29]", "lattice={spacing=1e-31}"],
        "lattice.spacing",
        "expected a spacing in [1e-30, 1e30]",
    );
    refused(
        &["kernel.h_over_dx=1e300"],
        "kernel.h_over_dx",
        "h = kernel.h_over_dx dx (here 5e299) lie in [1e-30, 1e30]",
    );
    refused(
        &["material.rho=1e300"],
        "material.rho",
        "density rho (here 1e300) lie in [1e-60, 1e60]",
    );
    refused(
        &["material={young=1e70,poisson=0.25,rho=1}"],
        "material.young",
        "shear modulus mu (here 4e69) lie in [1e-60, 1e60]",
    );
    refused(
        &["material={c_p=4e30,c_s=2e30,rho=1}"],
        "material.c_s",
        "expected a value that makes the shear modulus mu (here 4.0000000000000005e60)",
    );
}

/// The justification of the ranges: at the corners of [1e-30, 1e30] (lattice spacing) ×
/// [1e-60, 1e60] (moduli and density) the assembled operators of a 7³ lattice are finite and
/// their critical step is that of the unit scene scaled by dx/c_p, to rounding.
#[test]
fn at_the_edges_of_the_ranges_the_operators_scale_exactly() {
    let crit = |o: &[&str]| {
        let mut all = vec![
            "formulation.variant=paper",
            "lattice.n=7",
            "loads=[]",
            "receivers=[]",
            "reference.kind=\"none\"",
        ];
        all.extend_from_slice(o);
        let o: Vec<String> = all.iter().map(|s| s.to_string()).collect();
        let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
        let params = spm::assembly::AssemblyParams {
            par: spm::core::Par::Rayon,
            memory_limit: None,
        };
        let (_, ops, _) =
            spm::store::obtain_operators(&spec, &spm::store::StorePolicy::Off, params, true)
                .unwrap();
        let rho = spec.material().unwrap().rho;
        spm::spectra::critical::critical_step(&ops.system, rho, 1e-4, 400, spm::core::Par::Rayon)
            .dt_critical
    };
    let unit = crit(&["domain.max=[6,6,6]"]);
    // Sides of 6 spacings just inside [1e-30, 1e30] (6e-30 / 6 rounds below 1e-30).
    for (side, modulus, rho) in [
        ("6.000001e-30", "3e59", "1e-60"),
        ("6.000001e-30", "1e-60", "1e60"),
        ("6e30", "3e59", "1e-60"),
        ("6e30", "1e-60", "1e60"),
    ] {
        let box_ = format!("domain.max=[{side},{side},{side}]");
        let m = format!("material={{lambda={modulus},mu={modulus},rho={rho}}}");
        let got = crit(&[&box_, &m]);
        let dx: f64 = side.parse::<f64>().unwrap() / 6.0;
        let c: f64 = (modulus.parse::<f64>().unwrap() / rho.parse::<f64>().unwrap()).sqrt();
        let want = unit * dx / c;
        assert!(
            got.is_finite() && ((got - want) / want).abs() < 1e-6,
            "{box_} {m}: critical step {got:e}, scaled {want:e}"
        );
    }
}

/// Item 12 (300 digits): numbers were printed with Rust's `{}`, every digit: a receiver at
/// 1e300 read "receivers[0].position[0] = 1000…000" (301 digits), serde's
/// "floating point `1000…0.0`" likewise. Now the shortest form that reads back, scientific
/// beyond 1e16 and below 1e-5: "receivers[0].position[0] = 1e300: expected a coordinate
/// inside the box, [0, 7]" and "scene file: output.record_every: invalid type: floating point
/// `1e300`, expected an integer >= 0".
#[test]
fn numbers_are_printed_in_their_shortest_form() {
    reports(
        &[
            "receivers=[{name=\"far\",position=[1e300,3,0]}]",
            "reference.kind=\"none\"",
        ],
        &["receivers[0].position[0] = 1e300: expected a coordinate inside the box, [0, 7]"],
    );
    reports(
        &["output.record_every=1e300"],
        &[
            "scene file: output.record_every: invalid type: floating point `1e300`, expected an \
           integer >= 0",
        ],
    );
    reports(
        &[
            "loads[0].min[2]=2.5e-7",
            "receivers[0].position[2]=-2.5e-7",
            "reference.kind=\"none\"",
        ],
        &[
            "loads[0].min[2] = 2.5e-7: expected 0: the corners of a load lie on the face z_min, \
             the plane x3 = 0",
            "receivers[0].position[2] = -2.5e-7: expected a coordinate inside the box, [0, 7]",
        ],
    );
}

/// Item 12 (`/dev/zero`): `spm check /dev/zero` read 2 GB before failing. Now a scene file is
/// read to 16 MiB at most, by `spm check`, `spm run` and the others alike: "/dev/zero: larger
/// than 16 MiB; a scene file is TOML text", at once; a file that is not UTF-8: "FILE: not
/// UTF-8 text (byte 5 is not); a scene file is TOML text".
#[test]
fn a_scene_file_is_read_to_16_mib_at_most_and_must_be_utf8() {
    let dir = super::super::common::scratch("hostile-read");
    let big = dir.join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(17 << 20)
        .unwrap();
    let bad = dir.join("latin1.toml");
    std::fs::write(&bad, b"x = \"\xe9\"\n").unwrap();
    let mut files = vec![big.clone()];
    if cfg!(unix) {
        files.push("/dev/zero".into());
    }
    for f in &files {
        let f = f.to_str().unwrap();
        for cmd in [
            vec!["spm", "check", f],
            vec!["spm", "run", "--quiet", "--no-store", f],
        ] {
            let t = std::time::Instant::now();
            let e = format!("{:#}", spm::cli::run(cmd.clone()).unwrap_err());
            assert_eq!(
                e,
                format!("{f}: larger than 16 MiB; a scene file is TOML text")
            );
            assert!(
                t.elapsed().as_secs_f64() < 5.0,
                "{cmd:?}: {:?}",
                t.elapsed()
            );
        }
    }
    let e = format!(
        "{:#}",
        spm::cli::run(["spm", "check", bad.to_str().unwrap()]).unwrap_err()
    );
    assert_eq!(
        e,
        format!(
            "{}: not UTF-8 text (byte 5 is not); a scene file is TOML text",
            bad.display()
        )
    );
}

/// The hostile scenes kept as the scene fuzz target's seed corpus
/// (`tests/fuzz/seeds/scene/`, one per message above): each is refused, every problem once,
/// in the scene's words (no serde or type names, no number of 25 digits), the run's
/// validation with the same first problem.
#[test]
fn the_hostile_seed_scenes_are_refused_in_the_scene_s_words() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/seeds/scene");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let (_, p) = SceneSpec::check_text(&text, &[]);
        let p: Vec<String> = p.iter().map(|e| e.to_string()).collect();
        let name = path.display();
        assert!(!p.is_empty(), "{name}: accepted");
        for (i, m) in p.iter().enumerate() {
            assert!(!p[..i].contains(m), "{name}: twice: {m}");
            assert!(!INTERNALS.iter().any(|w| m.contains(w)), "{name}: {m}");
            let longest = m
                .split(|c: char| !c.is_ascii_digit())
                .map(str::len)
                .max()
                .unwrap_or(0);
            assert!(longest < 25, "{name}: {m}");
        }
        assert_eq!(
            SceneSpec::parse(&text).unwrap_err().to_string(),
            p[0],
            "{name}"
        );
        n += 1;
    }
    assert!(n >= 10, "{n} seed scenes in {}", dir.display());
}

/// Item 12 (keys inside tagged entries): serde reads a `type = "…"` table (a load, a time
/// function) whole, so its errors stopped at the entry: "loads[0]: invalid type: integer
/// `7`, expected a word (a string) of that key". Now the key inside is named, with its words.
#[test]
fn a_bad_key_inside_a_load_or_a_time_function_is_named() {
    reports(
        &["loads[0].face=7"],
        &[
            "scene file: loads[0].face: invalid type: integer `7`, expected one of `x_min`, \
           `x_max`, `y_min`, `y_max`, `z_min`, `z_max` (a string)",
        ],
    );
    reports(
        &["loads[0].time.peak_time=\"x\""],
        &["scene file: loads[0].time.peak_time: invalid type: string \"x\", expected a number"],
    );
    reports(
        &["loads[0].time.type=7"],
        &[
            "scene file: loads[0].time.type: invalid type: integer `7`, expected one of \
           `triangle`, `ricker`, `step`, `csv`, `gaussian`, `brune`, `derivative` (a string)",
        ],
    );
    reports(
        &["loads[0].traction=[1,2]"],
        &["scene file: loads[0].traction: invalid length 2, expected an array of length 3"],
    );
}
