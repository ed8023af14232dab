//! `spm spectrum`: the spectra of a scene's operator and of one time step.

use super::load_scene;
use crate::args::{SceneArgs, StoreArgs};
use anyhow::Result;
use std::path::Path;

pub(crate) fn spectrum(
    scene: &SceneArgs,
    store: &StoreArgs,
    out: &Path,
    modes: usize,
) -> Result<()> {
    let (spec, origin) = load_scene(scene, &[])?;
    let r = spm_studies::spectra::spectrum(&spec, &store.policy(), Some(out), modes)?;
    eprintln!(
                "{origin}: {} unknowns; max|eig(L/rho)| = {:.6e} (Arnoldi, dimension {}), dt_c = {:.6e}, dt = {:.6e}{}{}; outputs in {}",
                r.unknowns,
                r.lambda_max_abs,
                r.arnoldi_dimension,
                r.dt_critical,
                r.dt,
                r.full.as_ref().map_or(String::new(), |s| format!(
                    "; {} complex, {} positive real, {} near zero, growth rate {:.4}",
                    s.n_complex, s.n_positive_real, s.n_near_zero, s.max_growth_rate
                )),
                r.amplification_spectral_radius
                    .map_or(String::new(), |x| format!("; one step amplifies by {x:.6}")),
                out.display()
            );
    Ok(())
}
