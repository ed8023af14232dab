//! One module per `spm` subcommand; the shared scene loading here.

pub(crate) mod assemble;
pub(crate) mod bench;
pub(crate) mod check;
pub(crate) mod export;
pub(crate) mod patch;
pub(crate) mod run;
pub(crate) mod spectrum;

use crate::args::SceneArgs;
use anyhow::{Context, Result};
use spm_assembly::AssemblyParams;
use spm_core::Par;
use spm_scene::spec::DEFAULT_SCENE_TOML;
use spm_scene::SceneSpec;

pub(crate) fn load_scene(args: &SceneArgs, extra: &[String]) -> Result<(SceneSpec, String)> {
    let (text, origin) = match &args.scene {
        Some(p) => (spm_scene::read_scene_file(p)?, p.display().to_string()),
        None => (
            DEFAULT_SCENE_TOML.to_string(),
            "the embedded default scene".to_string(),
        ),
    };
    let mut overrides = args.set.clone();
    overrides.extend_from_slice(extra);
    let spec = SceneSpec::parse_with_overrides(&text, &overrides)
        .with_context(|| format!("in {origin}"))?;
    // A material.model is read relative to the scene file's directory.
    let spec = spec
        .with_model(&run::base_dir(args))
        .with_context(|| format!("in {origin}"))?;
    Ok((spec, origin))
}

pub(crate) fn params(args: &SceneArgs) -> AssemblyParams {
    AssemblyParams {
        par: Par::Rayon,
        memory_limit: args.memory_limit_gb.map(|g| (g * 1e9) as u64),
    }
}
