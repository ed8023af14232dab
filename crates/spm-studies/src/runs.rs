//! What the studies share: one run of a scene text with overrides into a directory of its
//! own, and the numeric CSV files spm writes read back.

use anyhow::{Context, Result};
use spm_run::{run, RunOptions, Summary};
use spm_scene::spec::SceneSpec;
use std::path::Path;

/// The override that selects the paper's formulation in the embedded scene.
pub(crate) const PAPER: &str = "formulation.variant=paper";

/// One run of `text` with the table's overrides `base`, then the run's own `sets`.
pub(crate) fn run_scene(
    base: &[String],
    text: &str,
    sets: &[String],
    dir: &Path,
) -> Result<Summary> {
    let all = [base, sets].concat();
    let spec = SceneSpec::parse_with_overrides(text, &all)?;
    let mut opts = RunOptions::new(dir);
    opts.quiet = true;
    // The page's runs directory is its own: a rerun replaces whatever ran there before.
    opts.overwrite = true;
    let s = run(&spec, &opts).with_context(|| format!("run {} ({sets:?})", dir.display()))?;
    eprintln!(
        "  {}: {} particles, {} steps, assembly {:.2} s, stepping {:.2} s",
        dir.display(),
        s.particles,
        s.steps,
        s.wall_seconds.assembly,
        s.wall_seconds.stepping
    );
    Ok(s)
}

/// The rows of a numeric CSV file spm wrote (after its header line).
pub(crate) fn read_rows(path: &Path) -> Result<Vec<Vec<f64>>> {
    Ok(spm_output::csv::read_rows(path)?)
}

pub(crate) use spm_output::csv::column;
