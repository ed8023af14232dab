//! A hostile user's list: inputs that once made outputs collide, checks that `spm run` and
//! `spm check` disagreed on, limits checked too late. Each test names the failure it pins and
//! the message a user now sees.

use spm::scene::spec::DEFAULT_SCENE_TOML;
use spm::scene::SceneSpec;

/// `spm check`'s problems for the embedded scene with `overrides`, as printed.
pub(super) fn problems(overrides: &[&str]) -> Vec<String> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let (_, p) = SceneSpec::check_text(DEFAULT_SCENE_TOML, &o);
    p.iter().map(|e| e.to_string()).collect()
}

/// Asserts that `overrides` is refused by `spm check` with a problem naming `key` and saying
/// `what`, and by the run's validation with the same first problem.
pub(super) fn refused(overrides: &[&str], key: &str, what: &str) {
    let found = problems(overrides);
    let text = found.join("\n");
    assert!(
        found.iter().any(|p| p.contains(key) && p.contains(what)),
        "{overrides:?}: expected {key} ({what}), got:\n{text}"
    );
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let err = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap_err();
    assert!(
        err.to_string().contains(key),
        "the run refuses it too: {err}"
    );
}

/// Item 1: receivers `a` and `a.smoothed` wrote both series to `receivers/a.smoothed.csv`
/// (rows interleaved) and two `a.smoothed.npy` members; a receiver `t` shadowed the npz's time
/// axis; names differing in case collide on case-insensitive file systems; a 300-character
/// name exceeded the file-name limit. Now: "receivers[1].name = a.smoothed: expected a name
/// that does not end in .smoothed (NAME.smoothed.csv and NAME.smoothed.npy hold the raw
/// series of receiver NAME)", and so on.
#[test]
fn receiver_names_that_would_collide_in_the_outputs_are_refused() {
    let rx = |names: &[&str]| {
        let list: Vec<String> = names
            .iter()
            .map(|n| format!("{{name=\"{n}\",position=[3.5,3.5,0]}}"))
            .collect();
        format!("receivers=[{}]", list.join(","))
    };
    refused(
        &[&rx(&["a", "a.smoothed"])],
        "receivers[1].name",
        "does not end in .smoothed",
    );
    refused(&[&rx(&["t"])], "receivers[0].name", "time axis");
    refused(&[&rx(&["T"])], "receivers[0].name", "time axis");
    refused(
        &[&rx(&["Centre", "centre"])],
        "receivers[1].name",
        "upper or lower case",
    );
    let long = "r".repeat(300);
    refused(
        &[&rx(&[&long])],
        "receivers[0].name",
        "at most 100 characters",
    );
    assert!(problems(&[&rx(&["a", "b.smooth", "tt"])]).is_empty());
}

/// Item 1 (cases): a case's directory `OUT/NAME/` named like a file of the run
/// (`summary.json`, `scene.toml`, …) was overwritten by it or failed after the whole run.
/// Now: "cases[0].name = Summary.JSON: expected a name other than the run's own outputs
/// (summary.json, scene.toml, …), in upper or lower case".
#[test]
fn case_names_that_are_the_run_s_own_outputs_are_refused() {
    let cases = |names: &[&str]| {
        let list: Vec<String> = names
            .iter()
            .map(|n| {
                format!(
                    "{{name=\"{n}\",loads=[{{type=\"traction\",face=\"z_min\",min=[3,3,0],\
                     max=[4,4,0],traction=[0,0,1]}}],receivers=[{{name=\"c\",position=[3.5,3.5,0]}}]}}"
                )
            })
            .collect();
        format!("cases=[{}]", list.join(","))
    };
    let base = ["loads=[]", "receivers=[]"];
    for name in [
        "summary.json",
        "Summary.JSON",
        "scene.toml",
        "receivers",
        "checkpoint.bin",
    ] {
        let c = cases(&[name]);
        refused(
            &[base[0], base[1], &c],
            "cases[0].name",
            "the run's own outputs",
        );
    }
    let c = cases(&["one", "ONE"]);
    refused(
        &[base[0], base[1], &c],
        "cases[1].name",
        "upper or lower case",
    );
    assert!(problems(&[base[0], base[1], &cases(&["one", "two"])]).is_empty());
}

/// A run of the embedded scene with `overrides`, operators from the store in `store`, with
/// `limit` bytes of memory allowed.
fn run_with_store(
    overrides: &[&str],
    store: &std::path::Path,
    limit: Option<u64>,
    name: &str,
) -> Result<spm::run::Summary, spm::run::RunError> {
    let mut o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    o.push("output.plots=false".into());
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &o).unwrap();
    let mut opts = spm::run::RunOptions::new(super::common::scratch(name));
    opts.quiet = true;
    opts.memory_limit = limit;
    opts.store = spm::run::StorePolicy::Use(spm::store::Store::new(store));
    spm::run::run(&spec, &opts)
}

/// Items 2 and 4: with the store in use, `spm run` built the particles of the lattice
/// before its memory estimate (`lattice.n = 1000`: "memory allocation of 24000000000 bytes
/// failed"), and a store hit skipped the limit altogether. Now the estimate is checked
/// first, whatever the store holds: "the operators of this scene need about … GB (estimate:
/// … particles, about … neighbours each), above the limit of … GB; reduce lattice.n or
/// kernel.h_over_dx". A lattice of 10⁹ particles is refused in well under a second.
#[test]
fn the_memory_limit_is_checked_before_anything_is_allocated_and_on_a_store_hit() {
    let store = super::common::scratch("hostile-store");
    let t = std::time::Instant::now();
    let e = run_with_store(&["lattice.n=1000"], &store, None, "hostile-huge").unwrap_err();
    assert!(
        matches!(
            e,
            spm::run::RunError::Assembly(spm::assembly::AssemblyError::TooLarge { .. })
        ),
        "{e}"
    );
    assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
    // A small scene fills the store; the same scene under a limit it exceeds is refused,
    // although its operators are stored.
    let small = ["lattice.n=7", "time.duration=0.5"];
    let s = run_with_store(&small, &store, None, "hostile-fill").unwrap();
    assert_eq!(s.operators.source, "assembled_and_saved");
    let s = run_with_store(&small, &store, None, "hostile-hit").unwrap();
    assert_eq!(s.operators.source, "store");
    let e = run_with_store(&small, &store, Some(10_000), "hostile-limit").unwrap_err();
    assert!(e.to_string().contains("GB"), "{e}");
}

/// Items 4 and 11: `--memory-limit-gb nan` was taken as 0 and `--threads 100000` behaved
/// like a hang. Now: "invalid value 'nan' for '--memory-limit-gb <GB>': expected a finite
/// number of GB above 0, e.g. 8 or 0.5" and "invalid value '100000' for '--threads
/// <THREADS>': expected a thread count from 1 to 8 (4 per logical core …)"; the process is
/// not exited from inside the library, so callers get the error.
#[test]
fn bad_memory_limits_and_thread_counts_are_refused_by_the_command_line() {
    for (args, what) in [
        (
            vec!["spm", "check", "--memory-limit-gb", "nan"],
            "finite number of GB",
        ),
        (
            vec!["spm", "check", "--memory-limit-gb=-1"],
            "finite number of GB",
        ),
        (
            vec!["spm", "--threads", "100000", "check"],
            "thread count from 1 to",
        ),
        (
            vec!["spm", "--threads", "0", "check"],
            "thread count from 1 to",
        ),
    ] {
        let e = spm::cli::run(args.clone()).unwrap_err().to_string();
        assert!(e.contains(what), "{args:?}: {e}");
    }
}

/// `spm run` through the command line, quietly, on a small default scene with `extra`
/// arguments.
fn cli_run(extra: &[&str]) -> anyhow::Result<()> {
    let mut a = vec![
        "spm",
        "run",
        "--quiet",
        "--no-store",
        "--set",
        "lattice.n=7",
        "--set",
        "time.duration=0.5",
        "--set",
        "output.plots=false",
    ];
    a.extend_from_slice(extra);
    spm::cli::run(a)
}

/// Item 3: a scene file named `scene.toml` run with `--out` its own directory was replaced
/// by the normalised scene, comments lost. Now: "--out: DIR: the scene file DIR/scene.toml
/// is the run's own scene.toml there, which the run writes; choose another output
/// directory", and the file is untouched.
#[test]
fn the_input_scene_is_never_written_over() {
    let dir = super::common::scratch("hostile-input");
    let scene = dir.join("scene.toml");
    let text = format!("# my comments\n{DEFAULT_SCENE_TOML}");
    std::fs::write(&scene, &text).unwrap();
    let e = cli_run(&[scene.to_str().unwrap(), "--out", dir.to_str().unwrap()]).unwrap_err();
    assert!(format!("{e:#}").contains("the run writes"), "{e:#}");
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), text);
}

/// Item 9: a reused `--out` mixed runs (old snapshots, energy log and figures stayed beside
/// the new summary) and an existing checkpoint was deleted without a word. Now another
/// scene's directory is refused ("holds the outputs of another scene (its scene.toml differs
/// from this one); choose another output directory (or pass --overwrite …)"), so is one with
/// a checkpoint ("holds the checkpoint of an unfinished run; continue it with spm run
/// --resume DIR, …") and a non-empty directory that is no run's; a rerun of the same scene
/// and `--overwrite` replace the run's outputs and nothing else.
#[test]
fn a_reused_output_directory_is_refused_or_cleaned_never_mixed() {
    let dir = super::common::scratch("hostile-out");
    let out = dir.to_str().unwrap();
    let snap = [
        "--set",
        "output.snapshot_every=2",
        "--set",
        "output.energy_every=1",
    ];
    cli_run(&[&["--out", out][..], &snap[..]].concat()).unwrap();
    assert!(dir.join("snapshots").is_dir() && dir.join("energy.csv").exists());
    // Another scene: refused, the outputs kept.
    let e = cli_run(&["--out", out]).unwrap_err();
    assert!(format!("{e:#}").contains("another scene"), "{e:#}");
    assert!(dir.join("snapshots").is_dir());
    // The same scene again: its outputs replaced; a file of the user's stays.
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    cli_run(&[&["--out", out][..], &snap[..]].concat()).unwrap();
    assert!(dir.join("snapshots").is_dir() && dir.join("notes.txt").exists());
    // Another scene with --overwrite: nothing of the first run stays.
    cli_run(&["--out", out, "--overwrite"]).unwrap();
    assert!(!dir.join("snapshots").exists() && !dir.join("energy.csv").exists());
    assert!(dir.join("summary.json").exists() && dir.join("notes.txt").exists());
    // A checkpoint is an unfinished run: refused, and kept.
    std::fs::write(dir.join("checkpoint.bin"), b"unfinished").unwrap();
    let e = cli_run(&["--out", out]).unwrap_err();
    assert!(format!("{e:#}").contains("--resume"), "{e:#}");
    assert!(dir.join("checkpoint.bin").exists());
    // A directory of other files.
    let other = super::common::scratch("hostile-out-other");
    std::fs::write(other.join("data.csv"), "1,2").unwrap();
    let e = cli_run(&["--out", other.to_str().unwrap()]).unwrap_err();
    assert!(format!("{e:#}").contains("holds no spm run"), "{e:#}");
}

mod messages;
mod store;
