//! `spm run`: a scene stepped in time (the default command), `--resume` of an interrupted one.

use super::load_scene;
use crate::args::{SceneArgs, StoreArgs};
use anyhow::{Context, Result};
use spm_core::Par;
use spm_scene::{read_scene_file, SceneSpec};
use std::path::{Path, PathBuf};

/// `spm run`'s output directory when `--out` is not given: `out/lamb` for the embedded
/// scene, else `out/STEM` of the scene file.
pub(crate) fn default_out(args: &SceneArgs) -> PathBuf {
    match &args.scene {
        None => PathBuf::from("out/lamb"),
        Some(p) => PathBuf::from("out").join(p.file_stem().unwrap_or(p.as_os_str())),
    }
}

/// The directory a scene's relative paths (time-function tables, STATIONS files) are read
/// from: the scene file's, else the working directory.
pub(crate) fn base_dir(args: &SceneArgs) -> PathBuf {
    args.scene
        .as_ref()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The flag SIGINT and SIGTERM set, cleared for this run: the run finishes its step, writes
/// its outputs and a checkpoint, and stops. A second signal while the flag is set ends the
/// process at once (exit status 130), for a run that does not reach the end of its step.
pub(crate) fn interrupt_flag() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, OnceLock};
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    let flag = match FLAG.get() {
        Some(f) => f.clone(),
        None => {
            let f = Arc::new(AtomicBool::new(false));
            for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
                // Registered first, so it sees the flag as the previous signal left it.
                signal_hook::flag::register_conditional_shutdown(sig, 130, f.clone())
                    .context("installing the SIGINT/SIGTERM handlers")?;
                signal_hook::flag::register(sig, f.clone())
                    .context("installing the SIGINT/SIGTERM handlers")?;
            }
            FLAG.get_or_init(|| f).clone()
        }
    };
    flag.store(false, Ordering::Relaxed);
    Ok(flag)
}

pub(crate) fn run(
    args: &SceneArgs,
    out: Option<PathBuf>,
    quiet: bool,
    store: &StoreArgs,
    resume: Option<PathBuf>,
    abort_after_step: Option<u64>,
    overwrite: bool,
) -> Result<()> {
    let (spec, origin, out) = match &resume {
        Some(dir) => {
            if args.scene.is_some() || !args.set.is_empty() {
                anyhow::bail!(
                    "spm run --resume {}: the run continues with the scene saved there; give no \
                     SCENE and no --set",
                    dir.display()
                );
            }
            let path = dir.join("scene.toml");
            let text = read_scene_file(&path).with_context(|| {
                format!(
                    "reading {} (is {} a run's output directory?)",
                    path.display(),
                    dir.display()
                )
            })?;
            let spec = SceneSpec::parse(&text).with_context(|| format!("in {}", path.display()))?;
            (spec, path.display().to_string(), Some(dir.clone()))
        }
        None => {
            let (spec, origin) = load_scene(args, &[])?;
            (spec, origin, out)
        }
    };
    let out = out.unwrap_or_else(|| default_out(args));
    let base_dir = base_dir(args);
    if !quiet {
        eprintln!("spm run: {origin} -> {}", out.display());
    }
    let opts = spm_run::RunOptions {
        out: out.clone(),
        base_dir,
        par: Par::Rayon,
        memory_limit: args.memory_limit_gb.map(|g| (g * 1e9) as u64),
        quiet,
        store: store.policy(),
        resume: resume.is_some(),
        abort_after_step,
        overwrite,
        scene_file: args.scene.clone(),
        interrupt: Some(interrupt_flag()?),
    };
    let summary = spm_run::run(&spec, &opts).with_context(|| format!("running {origin}"))?;
    if !quiet {
        eprintln!(
            "  {} steps of dt = {:.4e} in {:.2} s; outputs in {}",
            summary.steps,
            summary.dt,
            summary.wall_seconds.stepping,
            out.display()
        );
        for (name, r) in &summary.results.receivers {
            match (&r.metrics, &summary.comparison) {
                (Some(m), Some(cmp)) => eprintln!(
                    "  {name:>8}: particle {} at ({}, {}, {}), distance {:.3e}; v_{c} rel. L2 [0, {w}] = {:.4} (whole run {:.4}), low-passed at {:.4} = {:.4}, TF envelope / phase misfit = {:.4} / {:.4}, peak ratio = {:.4}, peak time error = {:+.4}",
                    r.particle, r.position[0], r.position[1], r.position[2], r.distance,
                    m.rel_l2, m.rel_l2_all, m.lowpass_hz, m.rel_l2_lowpass, m.tf_em, m.tf_pm,
                    m.peak_ratio, m.peak_time_error,
                    c = ["x", "y", "z"][m.component],
                    w = cmp.window_end,
                ),
                _ => eprintln!(
                    "  {name:>8}: particle {} at ({}, {}, {}), distance {:.3e}",
                    r.particle, r.position[0], r.position[1], r.position[2], r.distance
                ),
            }
        }
        eprintln!(
            "  phases ({}): {}",
            summary.operators.source.replace('_', " "),
            summary.wall_seconds.phases()
        );
        let m = &summary.memory;
        if let (Some(peak), Some(per), Some(rest), Some(ratio)) = (
            m.peak_memory_bytes,
            m.peak_bytes_per_particle,
            m.scratch_bytes,
            m.peak_over_operators_and_state,
        ) {
            eprintln!(
                "  memory: peak {:.3} GB ({:.1} KB per particle; {ratio:.2} x operators + state): \
                 operators {:.3} GB, state {:.3} GB, the rest {:.3} GB",
                peak as f64 / 1e9,
                per / 1e3,
                m.operators_bytes as f64 / 1e9,
                m.state_bytes as f64 / 1e9,
                rest as f64 / 1e9
            );
        }
    }
    Ok(())
}
