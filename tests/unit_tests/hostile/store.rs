//! Item 10: the operator store under an unwritable directory, a killed save, a rewritten
//! header key and another version's entry. The store never fails a run: what it cannot read
//! or refuses is re-assembled, what it cannot write is left unstored, each with a line on
//! stderr naming the path.

use spm::assembly::{assemble_run, AssemblyParams, RunOperators};
use spm::scene::SceneSpec;
use spm::store::{format, key_of, FormatError, Key, Store, StoreError};
use spm::store::{obtain_operators, OperatorSource, StorePolicy};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    super::super::common::scratch(name)
}

/// A small scene of the paper's formulation with `extra` overrides.
fn small(extra: &[&str]) -> SceneSpec {
    let mut o = vec![
        "lattice.n=7",
        "domain.max=[3,3,3]",
        "loads=[{type=\"traction\",face=\"z_min\",min=[1,1,0],max=[2,2,0],traction=[0,0,1]}]",
        "receivers=[{name=\"c\",position=[1.5,1.5,0]}]",
        "time.duration=0.5",
        "output.plots=false",
    ];
    o.extend_from_slice(extra);
    super::super::common::parse_paper(&o).unwrap()
}

/// Equal operators (the assembly timings aside).
fn same(a: &RunOperators, b: &RunOperators) -> bool {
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

/// The operators of `spec` through the store in `store`, quietly.
fn obtain(spec: &SceneSpec, store: &Store) -> (RunOperators, OperatorSource) {
    let (_, ops, src) = obtain_operators(
        spec,
        &StorePolicy::Use(store.clone()),
        AssemblyParams::default(),
        true,
    )
    .expect("the store never fails a run");
    (ops, src)
}

/// `spm ARGS` as a process: (success, stderr).
fn spm_cli(args: &[&str]) -> (bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spm"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The byte offset of the key in an entry's header (after the magic, the format version and
/// the length-prefixed spm version).
fn key_offset(bytes: &[u8]) -> usize {
    14 + u16::from_le_bytes([bytes[12], bytes[13]]) as usize
}

/// Item 10, an unwritable store: a store directory under a regular file made `spm run` fail
/// after the whole assembly ("store: …: Not a directory"). Now the run completes with its
/// assembled operators (`operators.source = "assembled_not_stored"`), and stderr says, also
/// with `--quiet`: "warning: operator store: cannot write STORE/KEY: Not a directory (os
/// error 20); the operators are not stored; the run goes on". `spm check` says the same and
/// finds no problem; `spm assemble`, whose whole point is to store, fails: "spm assemble:
/// ORIGIN: the operators of key KEY were assembled but not stored (see the warning above)".
#[test]
fn an_unwritable_store_warns_and_the_run_goes_on() {
    let dir = scratch("hostile-store-unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let store_dir = file.join("store");
    let store = Store::new(&store_dir);
    let spec = small(&[]);
    let entry = store.entry_dir(&key_of(&spec).unwrap());

    // The library: a completed run, the warning in the summary.
    let mut opts = spm::run::RunOptions::new(dir.join("out"));
    opts.quiet = true;
    opts.store = StorePolicy::Use(store.clone());
    let s = spm::run::run(&spec, &opts).expect("the run goes on");
    assert_eq!(s.status, "completed");
    assert_eq!(s.operators.source, "assembled_not_stored");
    assert_eq!(
        s.operators.warnings,
        [format!(
            "warning: operator store: cannot write {}: Not a directory (os error 20); the \
             operators are not stored; the run goes on",
            entry.display()
        )]
    );
    let summary = std::fs::read_to_string(opts.out.join("summary.json")).unwrap();
    assert!(summary.contains("the run goes on"), "{summary}");

    // The command line: `spm run --quiet` and `spm check` warn on stderr and succeed.
    let store_arg = store_dir.to_str().unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, spec.to_toml()).unwrap();
    let scene = scene.to_str().unwrap();
    let out = dir.join("cli-out");
    let (ok, err) = spm_cli(&[
        "run",
        scene,
        "--quiet",
        "--store",
        store_arg,
        "--out",
        out.to_str().unwrap(),
    ]);
    let warning = format!("warning: operator store: cannot write {}", entry.display());
    assert!(ok, "spm run failed:\n{err}");
    assert!(
        err.contains(&warning) && err.contains("the operators are not stored; the run goes on"),
        "{err}"
    );
    assert!(out.join("summary.json").exists());
    let (ok, err) = spm_cli(&[
        "check",
        scene,
        "--store",
        store_arg,
        "--set",
        "time.dt=1e-4",
    ]);
    assert!(
        ok && err.contains(&warning) && err.contains("no problems"),
        "{err}"
    );
    let (ok, err) = spm_cli(&["assemble", scene, "--store", store_arg]);
    assert!(
        !ok && err.contains("were assembled but not stored"),
        "{err}"
    );
}

/// Item 10, a store read that fails for another reason than an absent entry (here
/// `operators.bin` is a directory; as root, permissions would not stop the read): the run
/// failed. Now it re-assembles and goes on, with "warning: operator store: cannot read
/// STORE/KEY/operators.bin: Is a directory (os error 21); re-assembling the operators" and,
/// as the entry cannot be replaced either, "warning: operator store: cannot write
/// STORE/KEY/operators.bin: Is a directory (os error 21); the operators are not stored; the
/// run goes on".
#[test]
fn a_store_entry_that_cannot_be_read_is_re_assembled_with_a_warning() {
    let store = Store::new(scratch("hostile-store-unreadable"));
    let spec = small(&[]);
    let path = store.entry_path(&key_of(&spec).unwrap());
    std::fs::create_dir_all(path.join("in-the-way")).unwrap();
    let (ops, src) = obtain(&spec, &store);
    let (_, assembled) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    assert!(same(&ops, &assembled));
    assert_eq!(src.source, "assembled_not_stored");
    let p = path.display();
    assert_eq!(
        src.warnings,
        [
            format!(
                "warning: operator store: cannot read {p}: Is a directory (os error 21); \
                 re-assembling the operators"
            ),
            format!(
                "warning: operator store: cannot write {p}: Is a directory (os error 21); the \
                 operators are not stored; the run goes on"
            ),
        ]
    );
}

/// Item 10, a kill during save: `operators.tmp-PID-N` files of a killed writer stayed in the
/// store for ever. Now every save first removes the temporary files of the store whose
/// writer's process is gone (`/proc/PID` absent; elsewhere, older than an hour), in every
/// entry directory, and keeps those of live processes and any other file.
#[test]
fn stale_temporaries_of_killed_writers_are_removed_on_save() {
    let store = Store::new(scratch("hostile-store-stale"));
    let spec = small(&[]);
    let key = key_of(&spec).unwrap();
    let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    // Linux's largest pid_max is 2²²: no process has this id.
    let dead = 4_194_305;
    let live = std::process::id();
    let here = store.entry_dir(&key);
    let here = here.as_path();
    let other = store.entry_dir(&Key([7; 32]));
    let other = other.as_path();
    let files = |names: &[(&Path, String)]| -> Vec<PathBuf> {
        names
            .iter()
            .map(|(d, n)| {
                std::fs::create_dir_all(d).unwrap();
                let p = d.join(n);
                std::fs::write(&p, b"half an entry").unwrap();
                p
            })
            .collect()
    };
    let stale = files(&[
        (here, format!("operators.tmp-{dead}-0")),
        (here, format!("meta.tmp-{dead}-1")),
        (other, format!("operators.tmp-{dead}-12")),
    ]);
    let kept = files(&[
        (here, format!("operators.tmp-{live}-999999")),
        (here, "notes.tmp-mine".to_string()),
        (other, format!("operators.tmp-{dead}-x")),
    ]);
    store.save(&key, &spec, &ops, 0.0).unwrap();
    for p in &stale {
        assert!(!p.exists(), "{} was left", p.display());
    }
    for p in &kept {
        assert!(p.exists(), "{} was removed", p.display());
    }
    assert!(store.load(&key, ops.particles, u64::MAX).unwrap().is_some());
    assert!(store.remove_stale_temporaries().is_empty());
}

/// Item 10, the header key not bound to the payload: the entry of another material (same
/// lattice, so the same particle count) with its header key rewritten to this scene's key
/// loaded as a hit, and the run stepped another material's operators. Now the checksum covers
/// the header: "warning: operator store: STORE/KEY/operators.bin: checksum mismatch: the
/// payload is corrupt or the header (key, spm version) was altered; the entry is not used:
/// re-assembling and replacing it", and the run's operators are this scene's.
#[test]
fn an_entry_with_a_rewritten_key_is_refused_and_replaced() {
    let store = Store::new(scratch("hostile-store-rekeyed"));
    let mine = small(&[]);
    let other = small(&["material.lambda=2", "material.mu=2"]);
    let (key, other_key) = (key_of(&mine).unwrap(), key_of(&other).unwrap());
    let (_, other_ops) = assemble_run(&other, AssemblyParams::default()).unwrap();
    let (_, my_ops) = assemble_run(&mine, AssemblyParams::default()).unwrap();
    assert!(!same(&other_ops, &my_ops));
    let mut bytes = format::encode(&other_key, &other_ops);
    let at = key_offset(&bytes);
    bytes[at..at + 32].copy_from_slice(&key.0);
    let path = store.entry_path(&key);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, &bytes).unwrap();

    match store.load(&key, my_ops.particles, u64::MAX) {
        Err(StoreError::Format {
            error: FormatError::Checksum,
            ..
        }) => {}
        Err(e) => panic!("refused for another reason: {e}"),
        Ok(_) => panic!("another material's operators were accepted"),
    }
    let (ops, src) = obtain(&mine, &store);
    assert!(
        same(&ops, &my_ops),
        "the run got another material's operators"
    );
    assert_eq!(src.source, "assembled_and_saved");
    assert_eq!(
        src.warnings,
        [format!(
            "warning: operator store: {}: checksum mismatch: the payload is corrupt or the \
             header (key, spm version) was altered; the entry is not used: re-assembling and \
             replacing it",
            path.display()
        )]
    );
    let (back, _) = store
        .load(&key, my_ops.particles, u64::MAX)
        .unwrap()
        .unwrap();
    assert!(same(&back, &my_ops), "the entry was not replaced");

    // The same attack in the store fuzz target's regressions (replayed by
    // `unit::store::fuzz_regressions_are_refused`): an 8-particle entry (spm 0.1.0) with its
    // key rewritten to the zero key the target decodes with.
    let kept = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fuzz/regressions/store/rekeyed-entry-of-another-scene"),
    )
    .unwrap();
    let expected = if format::SPM_VERSION == "0.1.0" {
        FormatError::Checksum
    } else {
        FormatError::SpmVersion {
            found: "0.1.0".into(),
        }
    };
    assert_eq!(
        format::decode::<RunOperators>(&kept, &Key([0; 32]), 1 << 28).err(),
        Some(expected)
    );
}

/// Item 10, the format version: the checksum's meaning changed with format version 2 (and
/// the arrays' encoding with 3), so an entry of version 1 is refused before its checksum is
/// read, as a miss: "note: operator store: STORE/KEY/operators.bin: written by store format
/// v1, this spm reads v3; re-assembling", and replaced.
#[test]
fn an_entry_of_an_older_store_format_is_refused_as_a_miss() {
    assert_eq!(format::FORMAT_VERSION, 3);
    let store = Store::new(scratch("hostile-store-format-v1"));
    let spec = small(&[]);
    let key = key_of(&spec).unwrap();
    let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    let mut bytes = format::encode(&key, &ops);
    bytes[8..12].copy_from_slice(&1u32.to_le_bytes());
    let path = store.entry_path(&key);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, &bytes).unwrap();
    let e = store.load(&key, ops.particles, u64::MAX).err().unwrap();
    assert!(matches!(
        e,
        StoreError::Format {
            error: FormatError::Version { found: 1 },
            ..
        }
    ));
    let (back, src) = obtain(&spec, &store);
    assert!(same(&back, &ops));
    assert_eq!(
        src.warnings,
        [format!(
            "note: operator store: {}: written by store format v1, this spm reads v3; \
             re-assembling",
            path.display()
        )]
    );
    assert_eq!(src.source, "assembled_and_saved");
    assert!(store.load(&key, ops.particles, u64::MAX).unwrap().is_some());
}

/// Item 10, `spm_version` never checked (the README said every field is): an entry written
/// by another spm release, intact and of this format, loaded as a hit. Now it is a miss:
/// "note: operator store: STORE/KEY/operators.bin: written by spm 0.0.1-other, this is spm
/// 0.1.0 (operators of another spm version are not reused); re-assembling", and replaced.
#[test]
fn an_entry_of_another_spm_version_is_refused_as_a_miss() {
    let store = Store::new(scratch("hostile-store-spm-version"));
    let spec = small(&[]);
    let key = key_of(&spec).unwrap();
    let (_, ops) = assemble_run(&spec, AssemblyParams::default()).unwrap();
    let bytes = format::encode_written_by(&format::MAGIC, "0.0.1-other", &key, &ops);
    let path = store.entry_path(&key);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, &bytes).unwrap();
    let e = store.load(&key, ops.particles, u64::MAX).err().unwrap();
    assert!(
        matches!(&e, StoreError::Format { error: FormatError::SpmVersion { found }, .. }
            if found == "0.0.1-other"),
        "{e}"
    );
    let (back, src) = obtain(&spec, &store);
    assert!(same(&back, &ops));
    assert_eq!(
        src.warnings,
        [format!(
            "note: operator store: {}: written by spm 0.0.1-other, this is spm {} (operators \
             of another spm version are not reused); re-assembling",
            path.display(),
            format::SPM_VERSION
        )]
    );
    let (_, loaded) = store.load(&key, ops.particles, u64::MAX).unwrap().unwrap();
    assert_eq!(loaded.spm_version, format::SPM_VERSION);
}
