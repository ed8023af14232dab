//! The operator store: keys, round trips, robustness, atomic writes, reuse.

use spm::assembly::{assemble_run, AssemblyParams};
use spm::run::{run, RunOptions};
use spm::scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use spm::store::{format, key_of, FormatError, Store, StoreError};
use spm::store::{obtain_operators, StorePolicy};
use std::path::PathBuf;

fn scene(o: &[&str]) -> SceneSpec {
    let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
    super::common::parse_paper(&o).unwrap()
}

/// Equal operators (the assembly timings aside).
fn same(a: &spm::assembly::RunOperators, b: &spm::assembly::RunOperators) -> bool {
    let (mut a, mut b) = (a.clone(), b.clone());
    a.seconds = [0.0; 3];
    b.seconds = [0.0; 3];
    // The extreme eigenvalue: its seconds, and not compared when one side has none (the
    // store computes it, assemble_run does not).
    for o in [&mut a, &mut b] {
        if let Some(e) = o.extreme.as_mut() {
            e.seconds = 0.0;
        }
    }
    if a.extreme.is_none() || b.extreme.is_none() {
        (a.extreme, b.extreme) = (None, None);
    }
    a == b
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spm-store-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

const SMALL: [&str; 2] = ["lattice.n=7", "domain.max=[3,3,3]"];

fn small(extra: &[&str]) -> SceneSpec {
    let mut o = SMALL.to_vec();
    o.extend_from_slice(&[
        "loads=[{type=\"traction\",face=\"z_min\",min=[1,1,0],max=[2,2,0],traction=[0,0,1]}]",
        "receivers=[{name=\"c\",position=[1.5,1.5,0]}]",
        "time.duration=2",
        "output.plots=false",
    ]);
    o.extend_from_slice(extra);
    scene(&o)
}

#[test]
fn the_key_ignores_load_case_inputs() {
    let base = key_of(&scene(&[])).unwrap();
    for o in [
        "loads=[]",
        "receivers=[{name=\"a\",position=[1,1,0]}]",
        "time.duration=3",
        "time.dt=0.01",
        "time.safety=0.3",
        "output.plots=false",
        "output.energy_every=5",
        "reference.kind=\"none\"",
        "filter.levels=\"both\"",
        "deconvolution.method=\"none\"",
        "formulation.traction=\"consistent\"",
        "formulation.deconvolution_kernel=\"literal\"",
        "lattice.seed=7",
        "body_forces=[{force=[0,0,1]}]",
        "material={young=2.5,poisson=0.25,rho=1}",
    ] {
        assert_eq!(
            key_of(&scene(&[o, "reference.kind=\"none\""])).unwrap(),
            base,
            "{o}"
        );
    }
    // How receivers are compared changes no operator.
    let compared = ["reference.lowpass_hz=0.5", "reference.sample_interval=0.01"];
    assert_eq!(key_of(&scene(&compared)).unwrap(), base);
    // A lattice by spacing is the same lattice.
    let by_spacing = SceneSpec::parse_with_overrides(
        &DEFAULT_SCENE_TOML.replace("n = 15", "spacing = 0.5"),
        &["formulation.variant=paper".to_string()],
    )
    .unwrap();
    assert_eq!(key_of(&by_spacing).unwrap(), base);
}

#[test]
fn the_key_changes_with_every_operator_input() {
    let mut keys = vec![("base", key_of(&scene(&[])).unwrap())];
    for o in [
        "domain.max=[7,7,7.5]",
        "domain.min=[0,0,-0.5]",
        "lattice.n=16",
        "lattice.jitter=0.1",
        "kernel.h_over_dx=1.2",
        "material.lambda=1.5",
        "material.mu=1.1",
        "material.rho=2",
        "formulation.volume_factor=\"all\"",
        "formulation.shepard=\"all\"",
        "boundary.x_min=\"free\"",
        "boundary.x_max=\"fixed\"",
        "boundary.y_min=\"symmetry\"",
        "boundary.y_max=\"antisymmetry\"",
        "boundary.z_max=\"free\"",
        "filter.alpha=0.2",
        "filter.alpha=0",
    ] {
        let s = scene(&[o, "reference.kind=\"none\"", "loads=[]", "receivers=[]"]);
        keys.push((o, key_of(&s).unwrap()));
    }
    // galerkin and each of its options.
    for (name, o) in [
        ("galerkin", vec!["formulation.variant=galerkin"]),
        (
            "galerkin quadratic",
            vec![
                "formulation.variant=galerkin",
                "formulation.basis=quadratic",
            ],
        ),
        (
            "galerkin 3 sub-cells",
            vec!["formulation.variant=galerkin", "formulation.subcells=3"],
        ),
        (
            "galerkin lumped mass",
            vec![
                "formulation.variant=galerkin",
                "formulation.reciprocal_mass=0",
            ],
        ),
    ] {
        let mut o = o;
        o.extend(["reference.kind=\"none\"", "loads=[]", "receivers=[]"]);
        keys.push((name, key_of(&scene(&o)).unwrap()));
    }
    // With jitter, the seed changes the particles, hence the key.
    let j = |seed: &str| key_of(&scene(&["lattice.jitter=0.1", seed])).unwrap();
    assert_ne!(j("lattice.seed=1"), j("lattice.seed=2"));
    for i in 0..keys.len() {
        for k in i + 1..keys.len() {
            assert_ne!(
                keys[i].1, keys[k].1,
                "{} and {} share a key",
                keys[i].0, keys[k].0
            );
        }
    }
}

#[test]
fn an_entry_round_trips_and_a_reused_run_is_bit_identical() {
    let spec = small(&[]);
    let store = Store::new(tmp("roundtrip"));
    let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    let key = key_of(&spec).unwrap();
    store.save(&key, &spec, &ops, 0.0).unwrap();
    let (back, info) = store.load(&key, p.len(), u64::MAX).unwrap().unwrap();
    assert!(back == ops, "the loaded entry differs from the saved one");
    assert!(info.bytes > 0);
    let meta = std::fs::read_to_string(store.entry_dir(&key).join("meta.toml")).unwrap();
    let meta: toml::Table = meta.parse().expect("meta.toml is TOML");
    assert_eq!(meta["key"].as_str().unwrap(), key.hex());
    assert!(meta["built"].as_table().unwrap().contains_key("dashpot"));

    // Fresh (no store), miss (assembled and saved), hit (loaded): identical receivers.
    let out = |name: &str, policy: StorePolicy| {
        let mut o = RunOptions::new(tmp(name));
        o.quiet = true;
        o.store = policy;
        let s = run(&spec, &o).unwrap();
        (
            std::fs::read(o.out.join("receivers/c.csv")).unwrap(),
            s.operators.source,
        )
    };
    let store2 = Store::new(tmp("reuse"));
    let (a, sa) = out("fresh", StorePolicy::Off);
    let (b, sb) = out("miss", StorePolicy::Use(store2.clone()));
    let (c, sc) = out("hit", StorePolicy::Use(store2.clone()));
    let (d, sd) = out("rebuild", StorePolicy::Rebuild(store2));
    assert_eq!(
        (sa.as_str(), sb.as_str(), sc.as_str(), sd.as_str()),
        (
            "assembled",
            "assembled_and_saved",
            "store",
            "assembled_and_saved"
        )
    );
    assert!(
        a == b && b == c && c == d,
        "reused operators changed the results"
    );
}

fn expect_format(
    r: Result<Option<impl Sized>, StoreError>,
    what: fn(&FormatError) -> bool,
    case: &str,
) {
    match r {
        Err(StoreError::Format { error, path }) => {
            assert!(what(&error), "{case}: {error}");
            assert!(!format!("{error}").is_empty() && path.ends_with("operators.bin"));
        }
        Err(e) => panic!("{case}: unexpected error {e}"),
        Ok(Some(_)) => panic!("{case}: a damaged entry was accepted"),
        Ok(None) => panic!("{case}: the entry vanished"),
    }
}

#[test]
fn damaged_entries_are_refused_with_the_reason_and_a_run_rebuilds_them() {
    let spec = small(&[]);
    let key = key_of(&spec).unwrap();
    let store = Store::new(tmp("damage"));
    let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    store.save(&key, &spec, &ops, 0.0).unwrap();
    let path = store.entry_path(&key);
    let good = std::fs::read(&path).unwrap();
    let n = p.len();
    let header = good.len() - format::split(&good, u64::MAX).unwrap().1.len();
    type Case = (&'static str, Vec<u8>, fn(&FormatError) -> bool);
    let mut flipped = good.clone();
    flipped[header + 1000] ^= 0x10;
    let mut magic = good.clone();
    magic[0] = b'X';
    let mut old = good.clone();
    old[8..12].copy_from_slice(&0u32.to_le_bytes());
    let cases: Vec<Case> = vec![
        ("empty", vec![], |e| matches!(e, FormatError::Empty)),
        ("header cut", good[..20].to_vec(), |e| {
            matches!(e, FormatError::TruncatedHeader { .. })
        }),
        ("payload cut", good[..good.len() - 7].to_vec(), |e| {
            matches!(e, FormatError::Truncated { .. })
        }),
        ("appended", [good.clone(), vec![0; 3]].concat(), |e| {
            matches!(e, FormatError::Truncated { .. })
        }),
        ("flipped byte", flipped, |e| {
            matches!(e, FormatError::Checksum)
        }),
        ("wrong magic", magic, |e| {
            matches!(e, FormatError::BadMagic { .. })
        }),
        ("older version", old, |e| {
            matches!(e, FormatError::Version { found: 0 })
        }),
    ];
    for (case, bytes, what) in cases {
        std::fs::write(&path, &bytes).unwrap();
        expect_format(store.load(&key, n, u64::MAX), what, case);
        // A run rebuilds the entry, says why, and leaves a valid one.
        let (_, rebuilt, src) = obtain_operators(
            &spec,
            &StorePolicy::Use(store.clone()),
            AssemblyParams::default(),
            true,
        )
        .unwrap();
        assert!(same(&rebuilt, &ops), "{case}: the rebuilt operators differ");
        assert!(src.rebuilt_because.is_some(), "{case}");
        assert!(
            store.load(&key, n, u64::MAX).unwrap().is_some(),
            "{case}: not repaired"
        );
    }
    // A key mismatch (another scene's entry under this key), a size limit, a particle
    // count that does not fit.
    let other = small(&["kernel.h_over_dx=1.2"]);
    let (_, ops2) = assemble_run(&other, AssemblyParams::default()).unwrap();
    std::fs::write(&path, format::encode(&key_of(&other).unwrap(), &ops2)).unwrap();
    expect_format(
        store.load(&key, n, u64::MAX),
        |e| matches!(e, FormatError::KeyMismatch { .. }),
        "key mismatch",
    );
    std::fs::write(&path, &good).unwrap();
    expect_format(
        store.load(&key, n, 1000),
        |e| matches!(e, FormatError::TooLarge { .. }),
        "too large",
    );
    match store.load(&key, n + 1, u64::MAX) {
        Err(StoreError::Mismatch { why, .. }) => {
            assert!(why.to_string().contains("particles"), "{why}")
        }
        _ => panic!("a wrong particle count was accepted"),
    }
}

#[test]
fn concurrent_writers_of_one_key_leave_one_valid_file() {
    let spec = small(&[]);
    let key = key_of(&spec).unwrap();
    let store = Store::new(tmp("concurrent"));
    let (p, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                for _ in 0..5 {
                    store.save(&key, &spec, &ops, 0.0).unwrap();
                }
            });
            s.spawn(|| {
                for _ in 0..20 {
                    // A reader sees the old file, the new one, or none — never a partial one.
                    match store.load(&key, p.len(), u64::MAX) {
                        Ok(Some((o, _))) => assert!(o == ops, "a reader saw other operators"),
                        Ok(None) => {}
                        Err(e) => panic!("a reader saw a partial entry: {e}"),
                    }
                }
            });
        }
    });
    assert!(store.load(&key, p.len(), u64::MAX).unwrap().unwrap().0 == ops);
    let leftovers: Vec<_> = std::fs::read_dir(store.entry_dir(&key))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn an_entry_holds_only_what_the_scene_uses_and_says_why() {
    let store = Store::new(tmp("minimal"));
    // No transmitting face, no filter, no fixed face: L and the weights only.
    let spec = small(&["boundary={}", "filter.alpha=0"]);
    let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    assert!(ops.dashpot.is_none() && ops.filter.is_none() && ops.prescribed.is_none());
    let key = key_of(&spec).unwrap();
    store.save(&key, &spec, &ops, 0.0).unwrap();
    let meta: toml::Table = std::fs::read_to_string(store.entry_dir(&key).join("meta.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let built = meta["built"].as_table().unwrap();
    for part in ["filter", "dashpot", "prescribed"] {
        assert!(
            built[part].as_str().unwrap().starts_with("not built"),
            "{part}"
        );
    }
    // The paper's scene with a fixed face: all three.
    let spec = small(&["boundary.z_max=\"fixed\""]);
    let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    assert!(ops.dashpot.is_some() && ops.filter.is_some() && ops.prescribed.is_some());
}

/// What the `store` fuzz target found, kept (tests/fuzz/regressions/store/): each input goes
/// through the target's own calls and must be refused, not panic.
#[test]
fn fuzz_regressions_are_refused() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/regressions/store");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let key = spm::store::Key([0; 32]);
        assert!(format::decode::<spm::assembly::RunOperators>(&data, &key, 1 << 28).is_err());
        let payload = format::decode_payload::<spm::assembly::RunOperators>(&data);
        assert!(
            payload.map_or(true, |ops| ops.verify(ops.particles).is_err()),
            "{}: accepted",
            path.display()
        );
        n += 1;
    }
    assert!(n >= 1, "no regression inputs in {}", dir.display());
}
