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
    opts.store = spm::store::StorePolicy::Use(spm::store::Store::new(store));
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

/// The release binary's `spm run --quiet --no-store` on a 9³ default scene lasting
/// `duration`, with `extra` arguments.
fn spm_run_process(duration: &str, extra: &[&str]) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_spm"));
    c.args(["run", "--quiet", "--no-store"]);
    for s in [
        "lattice.n=9",
        &format!("time.duration={duration}"),
        "output.plots=false",
    ] {
        c.args(["--set", s]);
    }
    c.args(extra).stderr(std::process::Stdio::piped());
    c
}

/// The release binary's `spm run --quiet --no-store --resume OUT`, run to its end.
fn resume(out: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_spm"))
        .args(["run", "--quiet", "--no-store", "--resume"])
        .arg(out)
        .output()
        .unwrap()
}

/// Lines of a file (0 when it is not there yet).
fn lines(path: &std::path::Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

/// Every file under `dir` (relative path → bytes), for bitwise comparisons of two runs.
fn tree(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut m = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                m.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    m
}

/// Item 6: SIGINT and SIGTERM killed the process: no `summary.json` saying `interrupted`,
/// no `receivers.npz`, no final checkpoint. Now the run finishes its step, writes the
/// receivers' rows, `receivers.npz`, a checkpoint and a summary with status `interrupted`,
/// says "interrupted at step N of M (t = …); the receivers' rows so far, summary.json (status
/// "interrupted") and a checkpoint are in OUT; continue with spm run --resume OUT" and exits
/// with status 130; the resumed run is bit for bit the uninterrupted one.
#[test]
fn a_signal_ends_the_step_writes_the_outputs_and_a_checkpoint_and_the_run_resumes() {
    let dir = super::common::scratch("hostile-signal");
    let (whole, cut) = (dir.join("whole"), dir.join("cut"));
    let duration = "300";
    let done = spm_run_process(duration, &["--out", whole.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    for signal in ["-TERM", "-INT"] {
        let _ = std::fs::remove_dir_all(&cut);
        let child = spm_run_process(duration, &["--out", cut.to_str().unwrap()])
            .spawn()
            .unwrap();
        let csv = cut.join("receivers").join("x5.csv");
        let start = std::time::Instant::now();
        while lines(&csv) < 20 && start.elapsed().as_secs() < 60 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let kill = std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let out = child.wait_with_output().unwrap();
        let msg = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "{signal}: {msg}");
        assert!(
            msg.contains("interrupted at step") && msg.contains("--resume"),
            "{msg}"
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(cut.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["status"], "interrupted", "{signal}");
        let step = summary["steps"].as_u64().unwrap();
        assert!(step >= 19, "{signal}: interrupted at step {step}");
        assert!(cut.join("checkpoint.bin").exists() && cut.join("receivers.npz").exists());
        // The rows of every level up to the step reached, and none after it.
        assert_eq!(
            lines(&csv) as u64,
            step,
            "{signal}: a header and levels 0..step-2"
        );
    }
    let resumed = resume(&cut);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let (a, b) = (tree(&whole), tree(&cut));
    for (f, bytes) in &a {
        if f == "summary.json" {
            continue;
        }
        assert!(b.get(f) == Some(bytes), "{f}: the resumed run differs");
    }
    assert!(!cut.join("checkpoint.bin").exists());
}

/// Item 7: when one receiver CSV was shorter than the checkpoint recorded, `--resume`
/// refused, but only after cutting the other CSVs back to the checkpoint. Now every file is
/// checked first and nothing changes: "--resume: OUT/receivers/x5.csv has 10 bytes, fewer
/// than the … the checkpoint recorded; the run's files no longer match its checkpoint, so
/// nothing was changed (start again without --resume, or restore the files)".
#[test]
fn a_refused_resume_changes_no_file() {
    let dir = super::common::scratch("hostile-resume");
    let out = dir.join("run");
    let killed = spm_run_process(
        "20",
        &[
            "--out",
            out.to_str().unwrap(),
            "--set",
            "output.checkpoint_every=10",
            "--abort-after-step",
            "25",
        ],
    )
    .output()
    .unwrap();
    assert!(!killed.status.success() && out.join("checkpoint.bin").exists());
    let short = out.join("receivers").join("x5.csv");
    let text = std::fs::read(&short).unwrap();
    std::fs::write(&short, &text[..10]).unwrap();
    let before = tree(&out);
    let refused = resume(&out);
    let msg = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success());
    assert!(
        msg.contains("x5.csv has 10 bytes") && msg.contains("nothing was changed"),
        "{msg}"
    );
    assert!(
        tree(&out) == before,
        "a refused resume changed the run's files"
    );
}

/// `spm check` through the command line on `scene` (the embedded one when None) with
/// `--set` overrides; its error when it finds a problem.
fn cli_check(scene: Option<&std::path::Path>, set: &[&str]) -> anyhow::Result<()> {
    let mut a: Vec<String> = vec!["spm".into(), "check".into(), "--no-store".into()];
    if let Some(s) = scene {
        a.push(s.display().to_string());
    }
    for s in set {
        a.push("--set".into());
        a.push(s.to_string());
    }
    spm::cli::run(a)
}

/// Item 5: `spm check` did not open time-function CSV files (missing, empty, NaN,
/// non-monotone, duplicated t, three columns, a directory: all "no problems") and the run
/// refused them only after assembly. Now both read them with the run's own reader, the run
/// before it assembles: e.g. "loads[0].time.file: DIR/nan.csv: line 2: non-finite value",
/// "…: line 3: t = 1 does not increase (previous 1)", "… is not a file (expected a CSV table
/// t,f)".
#[test]
fn check_and_run_read_the_time_function_tables_before_assembling() {
    let dir = super::common::scratch("hostile-tables");
    std::fs::create_dir_all(dir.join("a_directory.csv")).unwrap();
    let tables = [
        ("missing.csv", None, "cannot read"),
        ("empty.csv", Some(""), "no samples"),
        ("nan.csv", Some("t,f\n0,0\n1,nan\n"), "non-finite"),
        ("down.csv", Some("0,0\n2,1\n1,0\n"), "does not increase"),
        ("twice.csv", Some("0,0\n1,1\n1,0\n"), "does not increase"),
        ("three.csv", Some("0,0,0\n1,1,1\n"), "columns"),
        ("a_directory.csv", None, "not a file"),
    ];
    for (name, text, what) in tables {
        if let Some(t) = text {
            std::fs::write(dir.join(name), t).unwrap();
        }
        let scene = dir.join("scene.toml");
        // The embedded scene's single load, with the table as its time function.
        let triangle = "time = { type = \"triangle\", peak_time = 1.0 }";
        assert!(DEFAULT_SCENE_TOML.contains(triangle));
        let text = DEFAULT_SCENE_TOML.replace(
            triangle,
            &format!("time = {{ type = \"csv\", file = \"{name}\" }}"),
        );
        let spec =
            SceneSpec::parse_with_overrides(&text, &["reference.kind=\"none\"".into()]).unwrap();
        std::fs::write(&scene, spec.to_toml()).unwrap();
        let found = spm::run::time_function::problems(&spec, &dir);
        assert!(
            found.len() == 1 && found[0].to_string().contains("loads[0].time.file"),
            "{name}: {found:?}"
        );
        assert!(found[0].to_string().contains(what), "{name}: {}", found[0]);
        assert!(
            cli_check(Some(&scene), &["lattice.n=9"]).is_err(),
            "{name}: spm check passes it"
        );
        let start = std::time::Instant::now();
        let e = cli_run(&[
            scene.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .unwrap_err();
        assert!(format!("{e:#}").contains(what), "{name}: {e:#}");
        assert!(start.elapsed().as_secs_f64() < 5.0);
        assert!(
            !dir.join("out").exists(),
            "{name}: the refused run wrote outputs"
        );
    }
}

/// Item 5: `spm check` passed what the run refuses after its critical step or assembly:
/// `time.safety = 2` ("time.safety = 2: a number in (0, 1]: time.dt = "auto" is safety · Δt_c,
/// above the critical step it diverges …"), the paper's `kernel.h_over_dx = 1e-9` (which
/// panicked the neighbour search: "a number > 0.5000 on this lattice: the operator needs a
/// neighbour in the support 2h …"), galerkin's 0.3 (a singular moment matrix, now found by
/// the assembly `spm check` runs).
#[test]
fn check_refuses_what_the_run_refuses_before_stepping() {
    refused(&["time.safety=2"], "time.safety", "(0, 1]");
    assert!(problems(&["time.safety=2", "time.allow_unstable=true"]).is_empty());
    refused(
        &["formulation.variant=\"paper\"", "kernel.h_over_dx=1e-9"],
        "kernel.h_over_dx",
        "neighbour in the support",
    );
    refused(
        &["formulation.variant=\"paper\"", "kernel.h_over_dx=0.5"],
        "kernel.h_over_dx",
        "> 0.5000",
    );
    assert!(problems(&["formulation.variant=\"paper\"", "kernel.h_over_dx=0.51"]).is_empty());
    for h in ["kernel.h_over_dx=0.3", "kernel.h_over_dx=1e-9"] {
        let e = cli_check(None, &["lattice.n=9", h]).unwrap_err();
        assert!(format!("{e:#}").contains("1 problem"), "{h}: {e:#}");
        let out = super::common::scratch("hostile-support");
        let e = cli_run(&["--set", h, "--out", out.to_str().unwrap()]).unwrap_err();
        assert!(format!("{e:#}").contains("moment matrix"), "{h}: {e:#}");
    }
}

/// Item 8: `time.duration = 1e12` passed `spm check` (4.6e12 steps planned), `snapshot_every
/// = 1` for a long run (terabytes) passed with no warning, `record_every = 10⁶` silently
/// left one row. Now check and run refuse them, before the first step: "time.duration:
/// 1000000000000 over dt = … is … steps, more than time.max_steps = 100000000 (a duration in the
/// wrong unit?) …", "output: the outputs need about … TB (receivers …, snapshots … (…
/// files)), more than the … GB free at DIR; …", "output.record_every: 1000000 is more than
/// the run's 82 steps: every receiver would record only t = 0 …".
#[test]
fn runs_too_long_or_too_large_for_the_disk_are_refused_before_the_first_step() {
    let cases: [(&[&str], &str); 3] = [
        (&["time.duration=1e12"], "time.max_steps"),
        (
            &[
                "time.duration=1e7",
                "time.max_steps=1000000000000",
                "output.snapshot_every=1",
            ],
            "free at",
        ),
        (&["output.record_every=1000000"], "would record only t = 0"),
    ];
    for (set, what) in cases {
        assert!(
            cli_check(None, set).is_err(),
            "{set:?}: spm check passes it"
        );
        let out = super::common::scratch("hostile-long");
        let mut a = vec!["--out", out.to_str().unwrap()];
        for s in set {
            a.extend(["--set", s]);
        }
        let e = cli_run(&a).unwrap_err();
        assert!(format!("{e:#}").contains(what), "{set:?}: {e:#}");
    }
    // The plan's sizes bound what a run writes (the snapshots' within 5 %).
    let dir = super::common::scratch("hostile-plan");
    let set = [
        "output.snapshot_every=10",
        "output.energy_every=1",
        "lattice.n=9",
        "output.plots=false",
    ];
    let spec = SceneSpec::parse_with_overrides(
        DEFAULT_SCENE_TOML,
        &set.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
    )
    .unwrap();
    let mut opts = spm::run::RunOptions::new(&dir);
    opts.quiet = true;
    let summary = spm::run::run(&spec, &opts).unwrap();
    let plan = spm::run::plan::Plan::new(&spec, summary.particles, summary.dt);
    assert_eq!(plan.steps, summary.steps);
    let size = |p: &std::path::Path| -> u64 { tree(p).values().map(|b| b.len() as u64).sum() };
    let receivers =
        size(&dir.join("receivers")) + std::fs::metadata(dir.join("receivers.npz")).unwrap().len();
    assert!(receivers <= plan.receiver_bytes, "{receivers} > {plan:?}");
    assert!(
        receivers as f64 >= 0.7 * plan.receiver_bytes as f64,
        "{receivers}: {plan:?}"
    );
    let snaps = size(&dir.join("snapshots"));
    assert!(
        (snaps as f64 / plan.snapshot_bytes as f64 - 1.0).abs() < 0.05,
        "{snaps}: {plan:?}"
    );
    let energy = std::fs::metadata(dir.join("energy.csv")).unwrap().len();
    assert!(energy <= plan.energy_bytes, "{energy}: {plan:?}");
}

/// Item 10 (a run's own temporaries): a run killed while writing its checkpoint left
/// `checkpoint.tmp-PID-N` in its output directory for good. Now the next run there removes
/// it when process PID is gone (a live writer's stays), as the store does with its own.
#[test]
fn a_killed_checkpoint_write_leaves_no_temporary_behind() {
    let dir = super::common::scratch("hostile-tmp");
    let out = dir.to_str().unwrap();
    cli_run(&["--out", out]).unwrap();
    // 4194305 is above Linux's largest PID (2^22): no such process.
    let dead = dir.join("checkpoint.tmp-4194305-0");
    let live = dir.join(format!("checkpoint.tmp-{}-7", std::process::id()));
    std::fs::write(&dead, b"half a checkpoint").unwrap();
    std::fs::write(&live, b"being written").unwrap();
    cli_run(&["--out", out]).unwrap();
    assert!(!dead.exists(), "a dead writer's temporary stays");
    assert!(live.exists(), "a live writer's temporary was removed");
}

/// Item 5 (scenes too large to assemble in `spm check`): a galerkin support too small for a
/// lattice of 10⁶ particles passed `spm check`, which assembles only up to a 2 GB estimate.
/// Now it assembles a 9³ lattice of the same spacings: "kernel.h_over_dx = 0.3: expected a
/// support that covers every point by at least four non-coplanar particles … (found on a
/// 9×9×9 lattice of the same spacings)", in a fraction of a second.
#[test]
fn check_finds_a_singular_moment_matrix_of_a_lattice_too_large_to_assemble() {
    let check = |h: &str| {
        let a = [
            "spm",
            "check",
            "--no-store",
            "--memory-limit-gb",
            "1000",
            "--set",
            "lattice.n=101",
            "--set",
            h,
        ];
        spm::cli::run(a)
    };
    let start = std::time::Instant::now();
    assert!(check("kernel.h_over_dx=0.65").is_ok());
    let e = check("kernel.h_over_dx=0.3").unwrap_err();
    assert!(format!("{e:#}").contains("1 problem"), "{e:#}");
    assert!(start.elapsed().as_secs_f64() < 10.0);
}
