//! How to run ([`RunOptions`]) and the output-directory policy ([`prepare_output_dir`]).

use crate::checkpoint::CHECKPOINT_FILE;
use crate::RunError;
use spm_core::Par;
use spm_scene::spec::SceneSpec;
use spm_store::StorePolicy;
use std::path::{Path, PathBuf};

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory (created).
    pub out: PathBuf,
    /// Directory that relative paths in the scene (CSV tables) are resolved against.
    pub base_dir: PathBuf,
    pub par: Par,
    /// Assembly memory limit in bytes (`None`: the machine's available memory).
    pub memory_limit: Option<u64>,
    /// No pre-run report and no progress bar.
    pub quiet: bool,
    /// The operator store (off by default; the CLI uses the project's store).
    pub store: StorePolicy,
    /// Continue the run in `out` from its checkpoint.
    pub resume: bool,
    /// Abort the process right after this step (tests of checkpoint and resume).
    pub abort_after_step: Option<u64>,
    /// Replace the outputs of another scene (or discard a checkpoint) found in `out`
    /// ([`prepare_output_dir`]); default false.
    pub overwrite: bool,
    /// The scene file the spec was read from, which the run must never write over.
    pub scene_file: Option<PathBuf>,
    /// Set (by a signal handler, `spm run`'s for SIGINT and SIGTERM) to stop the run after the
    /// current step: its outputs and a checkpoint are written, `summary.json` says
    /// `interrupted`, and the run returns [`RunError::Interrupted`].
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl RunOptions {
    /// Defaults: rayon, relative paths from the current directory, reports on.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            base_dir: PathBuf::from("."),
            par: Par::Rayon,
            memory_limit: None,
            quiet: false,
            store: StorePolicy::Off,
            resume: false,
            abort_after_step: None,
            overwrite: false,
            scene_file: None,
            interrupt: None,
        }
    }
}

/// The outputs a run writes at the top of its directory, and its per-case directories.
fn run_outputs(spec: &SceneSpec) -> impl Iterator<Item = String> + '_ {
    spm_scene::spec::RESERVED_CASE_NAMES
        .iter()
        .map(|s| s.to_string())
        .chain(spec.cases.iter().map(|c| c.name.clone()))
}

/// The output-directory policy of a run that does not resume: the scene file is never
/// written over (`OUT/scene.toml` is the run's); a directory that holds another scene's run,
/// a checkpoint of an unfinished run, or files that are no run's is refused unless
/// `opts.overwrite`; and what an earlier run of this scene (or, with `overwrite`, any run)
/// wrote there is removed first, so that no stale snapshot, energy log or figure stays beside
/// the new outputs. Other files are left alone.
pub fn prepare_output_dir(spec: &SceneSpec, opts: &RunOptions) -> Result<(), RunError> {
    let out = &opts.out;
    let refuse = |message: String| RunError::Input {
        key: "--out".into(),
        message: format!("{}: {message}", out.display()),
    };
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if let Some(input) = &opts.scene_file {
        if same(input, &out.join("scene.toml")) {
            return Err(refuse(format!(
                "the scene file {} is the run's own scene.toml there, which the run writes; \
                 choose another output directory",
                input.display()
            )));
        }
    }
    let Ok(mut entries) = std::fs::read_dir(out) else {
        return std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e));
    };
    if entries.next().is_none() {
        return Ok(());
    }
    let old = std::fs::read_to_string(out.join("scene.toml")).ok();
    let a_run = old.is_some() || out.join("summary.json").exists();
    let overwrite = " (or pass --overwrite to replace the run's outputs there)";
    if !opts.overwrite {
        if out.join(CHECKPOINT_FILE).exists() {
            return Err(refuse(format!(
                "holds the checkpoint of an unfinished run; continue it with spm run --resume \
                 {}, or choose another output directory{overwrite}",
                out.display()
            )));
        }
        if !a_run {
            return Err(refuse(format!(
                "is not empty and holds no spm run; choose an empty or new directory{overwrite}"
            )));
        }
        if old.as_deref() != Some(spec.to_toml().as_str()) {
            return Err(refuse(format!(
                "holds the outputs of another scene (its scene.toml differs from this one); \
                 choose another output directory{overwrite}"
            )));
        }
    }
    let old_spec = old.as_deref().and_then(|t| SceneSpec::parse(t).ok());
    let names: std::collections::BTreeSet<String> = run_outputs(spec)
        .chain(
            old_spec
                .iter()
                .flat_map(|o| run_outputs(o).collect::<Vec<_>>()),
        )
        .collect();
    for name in names {
        let p = out.join(&name);
        let r = if p.is_dir() {
            std::fs::remove_dir_all(&p)
        } else if p.exists() {
            std::fs::remove_file(&p)
        } else {
            Ok(())
        };
        r.map_err(|e| RunError::io(&p, e))?;
    }
    Ok(())
}
