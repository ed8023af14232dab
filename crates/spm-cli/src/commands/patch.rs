//! `spm patch-test`: the patch-test table of a scene at several h/dx.

use super::{load_scene, params};
use crate::args::SceneArgs;
use anyhow::{Context, Result};
use spm_assembly::{assemble_scene, patch};
use spm_studies::patch_page::{patch_markdown, PatchRow};
use std::path::Path;

pub(crate) fn patch(
    args: &SceneArgs,
    h_over_dx: &[f64],
    json: Option<&Path>,
    markdown: Option<&Path>,
) -> Result<()> {
    let mut table = Vec::new();
    let mut variant = None;
    for &hdx in h_over_dx {
        let (spec, _) = load_scene(args, &[format!("kernel.h_over_dx={hdx}")])?;
        let (p, ops) = assemble_scene(&spec, params(args))?;
        let report = patch::patch_tests_of_scene(&spec, &p, &ops, 2.0 * ops.h)?;
        variant = Some(spec.formulation.variant);
        table.push(PatchRow {
            h_over_dx: hdx,
            lattice: p.dims,
            report,
        });
    }
    let md = patch_markdown(
        &table,
        args.scene.as_deref(),
        &args.set,
        variant.unwrap_or_default(),
    );
    println!("{md}");
    if let Some(path) = json {
        std::fs::write(path, serde_json::to_string_pretty(&table)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = markdown {
        std::fs::write(path, md).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
