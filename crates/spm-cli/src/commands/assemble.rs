//! `spm assemble`: fill the operator store with a scene's operators.

use super::load_scene;
use crate::args::{SceneArgs, StoreArgs};
use anyhow::Result;
use spm_assembly::AssemblyParams;
use spm_core::Par;

pub(crate) fn assemble(args: &SceneArgs, store: &StoreArgs) -> Result<()> {
    let (spec, origin) = load_scene(args, &[])?;
    if store.no_store {
        anyhow::bail!("spm assemble: --no-store leaves nothing to do");
    }
    let (_, ops, src) = spm_store::obtain_operators(
        &spec,
        &store.policy(),
        AssemblyParams {
            par: Par::Rayon,
            memory_limit: args.memory_limit_gb.map(|g| (g * 1e9) as u64),
        },
        false,
    )?;
    // Filling the store is this command's whole point: a store that cannot be written is
    // its failure (a run warns and goes on).
    if src.source == "assembled_not_stored" {
        anyhow::bail!(
            "spm assemble: {origin}: the operators of key {} were assembled but not stored \
             (see the warning above)",
            src.key
        );
    }
    eprintln!(
        "spm assemble: {origin}: key {}, {} ({:.3} s), {} particles, {} blocks in L, {:.1} MB; {}",
        src.key,
        src.source,
        src.seconds,
        ops.particles,
        ops.system.nnz_blocks(),
        ops.bytes() as f64 / 1e6,
        src.path
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    );
    Ok(())
}
