//! `output.sac = true`: each receiver's recorded trace as SAC binary seismograms
//! (`spm_output::sac`), written with `receivers.npz` when the run ends.
//!
//! Files `OUT/sac/NAME.C.sac` (each case's in `OUT/CASE/sac/`), one per component C of
//! [`COMPONENTS`] — `ux`, `uy`, `uz` (IDEP = IDISP) and `vx`, `vy`, `vz` (IDEP = IVEL) — the
//! columns of `NAME.csv` and of `receivers.npz`'s `NAME` (galerkin's interpolated field, the
//! paper's de-convolved one; the raw particle values stay in `NAME.smoothed.*`). The header:
//! DELTA = `output.record_every`·Δt, B the first row's t, KSTNM the name's first 8
//! characters (the scene refuses two receivers of a case that share them), KNETWK the
//! receiver's `network`, KCMPNM the component; USER0–2 the recorded position (x, y, z, the
//! particle's with `snap = "nearest"`), and when `boundary.z_min` is free — spm's convention
//! for the free surface, z increasing into the medium — STEL = 0 and STDP = z − z_min, the
//! depth below it. Samples are 32-bit floats; a value they cannot hold is refused (a
//! diverged run, whose last values approach the blow-up bound, writes no SAC files).

use crate::recorder::Series;
use crate::RunError;
use spm_output::sac::{check_even, sac_bytes, station_name, Quantity, SacHeader};
use spm_scene::spec::{FaceType, SceneSpec, SnappedReceiver};
use std::path::Path;

/// The components of the files, in the order of a recorded row after t.
pub const COMPONENTS: [&str; 6] = ["ux", "uy", "uz", "vx", "vy", "vz"];

/// Writes the SAC files of one load case into `dir/sac/`: every receiver of `snapped` (in
/// the order of `spec.receivers`) with its recorded `series`, sampled every `delta`.
pub(crate) fn write_case(
    dir: &Path,
    spec: &SceneSpec,
    snapped: &[SnappedReceiver],
    series: &[Series],
    delta: f64,
) -> Result<(), RunError> {
    let dir = dir.join("sac");
    std::fs::create_dir_all(&dir).map_err(|e| RunError::io(&dir, e))?;
    let free_top = spec.boundary.z_min == FaceType::Free;
    for ((r, s), spec_r) in snapped.iter().zip(series).zip(&spec.receivers) {
        let t: Vec<f64> = s.main.iter().map(|row| row[0]).collect();
        let refuse = |path: &Path, error| RunError::Sac {
            file: path.to_path_buf(),
            error,
        };
        let first = dir.join(format!("{}.{}.sac", r.name, COMPONENTS[0]));
        let b = check_even(&t, delta).map_err(|e| refuse(&first, e))?;
        for (c, component) in COMPONENTS.iter().enumerate() {
            let path = dir.join(format!("{}.{component}.sac", r.name));
            let header = SacHeader {
                delta,
                b,
                quantity: if c < 3 {
                    Quantity::Displacement
                } else {
                    Quantity::Velocity
                },
                station: station_name(&r.name),
                network: spec_r.network.as_deref(),
                component,
                position: r.position,
                depth: free_top.then(|| r.position[2] - spec.domain.min[2]),
            };
            let samples: Vec<f64> = s.main.iter().map(|row| row[1 + c]).collect();
            let bytes = sac_bytes(&header, &samples).map_err(|e| refuse(&path, e))?;
            std::fs::write(&path, bytes).map_err(|e| RunError::io(&path, e))?;
        }
    }
    Ok(())
}
