//! The errors of a run.

use spm_assembly::AssemblyError;
use spm_scene::SceneError;
use std::path::{Path, PathBuf};

/// A failed run. Outputs written before the failure stay on disk.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    /// A scene input that only a run can check (a CSV table, …).
    #[error("{key}: {message}")]
    Input { key: String, message: String },
    /// A trace `output.sac` cannot write as SAC (uneven times, a value beyond 32-bit floats).
    #[error("output.sac: {}: {error}", file.display())]
    Sac {
        file: PathBuf,
        error: spm_output::sac::SacError,
    },
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// Δt above the critical step.
    #[error(
        "time.dt = {dt:e} is above the critical step {dt_critical:e} of {integrator} \
         (Omega_crit/sqrt(max|eig(L/rho)|), Omega_crit = {omega_crit}, max|eig| = {lambda:e}); \
         use time.dt = \"auto\" or a smaller step, or set time.allow_unstable = true to run \
         it anyway"
    )]
    Unstable {
        dt: f64,
        dt_critical: f64,
        lambda: f64,
        integrator: &'static str,
        omega_crit: f64,
    },
    /// SIGINT or SIGTERM ([`crate::RunOptions::interrupt`]): the step was finished, the outputs
    /// and a checkpoint written.
    #[error(
        "interrupted at step {step} of {steps} (t = {t}); the receivers' rows so far, \
         summary.json (status \"interrupted\") and a checkpoint are in {}; continue with \
         spm run --resume {}",
        out.display(), out.display()
    )]
    Interrupted {
        step: u64,
        t: f64,
        steps: u64,
        out: PathBuf,
    },
    /// The state became non-finite or exploded.
    #[error(
        "the run diverged at step {step} (t = {t}): particle {particle} at \
         ({:.6}, {:.6}, {:.6}), displacement u{} = {value:e}; outputs up to the previous \
         recorded level are in {}",
        position[0], position[1], position[2], component + 1, out.display()
    )]
    Diverged {
        step: u64,
        t: f64,
        particle: usize,
        component: usize,
        position: [f64; 3],
        value: f64,
        out: PathBuf,
    },
}

impl RunError {
    pub(crate) fn io(path: &Path, error: std::io::Error) -> Self {
        RunError::Io {
            path: path.to_path_buf(),
            error,
        }
    }
}
