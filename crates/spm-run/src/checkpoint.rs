//! A run's checkpoint: written every `output.checkpoint_every` steps or minutes and on
//! SIGINT/SIGTERM, read by `--resume`, which continues bit for bit.

use crate::{energy, recorder, RunError};
use spm_scene::spec::SceneSpec;
use std::path::{Path, PathBuf};

/// The file name of a run's checkpoint.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

pub(crate) fn checkpoint_key(hash: &[u8; 32]) -> spm_store::Key {
    spm_store::Key(*hash)
}

/// A run's checkpoint (`OUT/checkpoint.bin`, the store's checked format with its own magic
/// number): everything needed to continue bit-identically.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct Checkpoint {
    pub(crate) scene_hash: [u8; 32],
    pub(crate) operator_key: [u8; 32],
    pub(crate) base_dir: PathBuf,
    pub(crate) dt: f64,
    pub(crate) step: u64,
    pub(crate) u_prev: Vec<f64>,
    pub(crate) u: Vec<f64>,
    /// Generalized-α's v and a (empty with central differences).
    pub(crate) v: Vec<f64>,
    pub(crate) a: Vec<f64>,
    pub(crate) recorders: Vec<recorder::RecorderState>,
    pub(crate) energy: Vec<Option<energy::EnergyState>>,
}

/// Before a resume changes any file: every file the checkpoint continues exists and holds at
/// least the bytes it recorded (each is then cut back to that length), and the checkpoint
/// records the scene's cases and receivers. All short or missing files are named at once.
pub(crate) fn check_resume_files(
    spec: &SceneSpec,
    out: &Path,
    ck: &Checkpoint,
) -> Result<(), RunError> {
    let cases = spec.load_cases();
    if ck.recorders.len() != cases.len() {
        return Err(refuse(format!(
            "the checkpoint records {} load case(s), the scene has {}; nothing was changed",
            ck.recorders.len(),
            cases.len()
        )));
    }
    let mut expected = Vec::new();
    for (q, (name, cs)) in cases.iter().enumerate() {
        let dir = if name.is_empty() {
            out.to_path_buf()
        } else {
            out.join(name)
        };
        let names: Vec<String> = cs.receivers.iter().map(|r| r.name.clone()).collect();
        let st = &ck.recorders[q];
        if st.receiver_count() != names.len() {
            return Err(refuse(format!(
                "the checkpoint records {} receiver(s) in {}, the scene has {}; nothing was \
                 changed",
                st.receiver_count(),
                dir.display(),
                names.len()
            )));
        }
        expected.extend(st.files(&dir.join("receivers"), &names));
        if let Some(Some(e)) = ck.energy.get(q) {
            expected.push((dir.join("energy.csv"), e.len()));
        }
    }
    let short: Vec<String> = expected
        .iter()
        .filter_map(|(path, len)| match std::fs::metadata(path) {
            Ok(m) if m.is_file() && m.len() >= *len => None,
            Ok(m) if m.is_file() => Some(format!(
                "{} has {} bytes, fewer than the {len} the checkpoint recorded",
                path.display(),
                m.len()
            )),
            Ok(_) => Some(format!("{} is not a file", path.display())),
            Err(e) => Some(format!("{}: {e}", path.display())),
        })
        .collect();
    if short.is_empty() {
        return Ok(());
    }
    Err(refuse(format!(
        "{}; the run's files no longer match its checkpoint, so nothing was changed (start \
         again without --resume, or restore the files)",
        short.join("; ")
    )))
}

pub(crate) fn scene_hash(spec: &SceneSpec) -> [u8; 32] {
    *blake3::hash(spec.to_toml().as_bytes()).as_bytes()
}

impl Checkpoint {
    /// The checkpoint in `out` of a run of `spec`, refused when it belongs to another scene or
    /// the run's files no longer match it ([`check_resume_files`]); nothing is changed.
    pub(crate) fn read(spec: &SceneSpec, out: &Path) -> Result<Self, RunError> {
        let path = out.join(CHECKPOINT_FILE);
        let bytes = std::fs::read(&path).map_err(|e| RunError::io(&path, e))?;
        let hash = scene_hash(spec);
        let (_, ck): (_, Checkpoint) = spm_store::format::decode_as(
            &spm_store::format::CHECKPOINT_MAGIC,
            &bytes,
            &checkpoint_key(&hash),
            u64::MAX,
        )
        .map_err(|e| {
            refuse(match e {
                spm_store::FormatError::KeyMismatch { .. } => format!(
                    "{} belongs to another scene than {} (the scene was changed since the \
                     checkpoint was written); refusing to resume",
                    path.display(),
                    out.join("scene.toml").display()
                ),
                e => format!("{}: {e}", path.display()),
            })
        })?;
        check_resume_files(spec, out, &ck)?;
        Ok(ck)
    }

    /// Writes the checkpoint atomically to `out` (a killed writer leaves the previous one).
    pub(crate) fn write(&self, out: &Path) -> Result<(), RunError> {
        let bytes = spm_store::format::encode_as(
            &spm_store::format::CHECKPOINT_MAGIC,
            &checkpoint_key(&self.scene_hash),
            self,
        );
        spm_store::write_atomic(&out.join(CHECKPOINT_FILE), &bytes).map_err(|e| RunError::Input {
            key: "output.checkpoint_every".into(),
            message: e.to_string(),
        })
    }

    /// Refused unless the checkpoint was written with operators of `key`.
    pub(crate) fn check_operator_key(&self, key: &spm_store::Key) -> Result<(), RunError> {
        if self.operator_key == key.0 {
            return Ok(());
        }
        Err(refuse(format!(
            "the checkpoint was written with operators of key {}, this scene's key is {key}; \
             refusing to resume",
            spm_store::Key(self.operator_key)
        )))
    }

    /// Refused unless the checkpoint was written with the time step `dt`, bit for bit.
    pub(crate) fn check_dt(&self, dt: f64) -> Result<(), RunError> {
        if self.dt.to_bits() == dt.to_bits() {
            return Ok(());
        }
        Err(refuse(format!(
            "the checkpoint's time step {:e} differs from this run's {dt:e}",
            self.dt
        )))
    }
}

/// A refused `--resume`.
pub(crate) fn refuse(message: String) -> RunError {
    RunError::Input {
        key: "--resume".into(),
        message,
    }
}
