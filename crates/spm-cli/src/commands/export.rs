//! `spm export`: a scene's operators in Matrix Market and CSV.

use super::{load_scene, params};
use crate::args::{SceneArgs, StoreArgs};
use anyhow::{Context, Result};
use spm_assembly::assemble_scene;
use spm_output::export;
use std::path::Path;

pub(crate) fn export(args: &SceneArgs, out: &Path, full: bool, store: &StoreArgs) -> Result<()> {
    let (spec, origin) = load_scene(args, &[])?;
    let files = if full {
        let (p, ops) = assemble_scene(&spec, params(args))?;
        eprintln!(
            "assembled {origin}: {} particles ({} boundary), h = {}, {} blocks in L; {:.3} s (neighbours {:.3}, weights {:.3}, operators {:.3})",
            p.len(),
            p.boundary.len(),
            ops.h,
            ops.system.nnz_blocks(),
            ops.seconds.iter().sum::<f64>(),
            ops.seconds[0],
            ops.seconds[1],
            ops.seconds[2]
        );
        export::export_operators(out, &p, &ops, &spec.to_toml())
    } else {
        let (p, ops, src) = spm_store::obtain_operators(&spec, &store.policy(), params(args), false)?;
        eprintln!(
            "{origin}: run operators ({}, key {}): {} particles, {} blocks in L",
            src.source,
            src.key,
            p.len(),
            ops.system.nnz_blocks()
        );
        export::export_run_operators(out, &p, &ops, &spec.to_toml())
    }
    .with_context(|| format!("writing to {}", out.display()))?;
    for f in files {
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}
