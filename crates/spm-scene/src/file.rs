//! Reading a scene file: bounded, UTF-8, errors that name the file.

use std::path::{Path, PathBuf};

/// The largest scene file read: 16 MiB. Scene files are a few kB of TOML; a path to a device
/// or a huge file is refused after reading that much, not read whole first.
pub const MAX_SCENE_FILE_BYTES: u64 = 16 << 20;

/// Why a scene file could not be read as text.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneFileError {
    #[error("reading scene file {}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error(
        "{}: larger than {} MiB; a scene file is TOML text",
        path.display(),
        MAX_SCENE_FILE_BYTES >> 20
    )]
    TooLarge { path: PathBuf },
    #[error(
        "{}: not UTF-8 text (byte {valid_up_to} is not); a scene file is TOML text",
        path.display()
    )]
    NotUtf8 { path: PathBuf, valid_up_to: usize },
}

/// The text of a scene file: at most [`MAX_SCENE_FILE_BYTES`] read, UTF-8 (`spm run`, `spm
/// check`, `spm study`, `spm run --resume`).
pub fn read_scene_file(path: &Path) -> Result<String, SceneFileError> {
    use std::io::Read;
    let io = |error| SceneFileError::Io {
        path: path.to_path_buf(),
        error,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENE_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_SCENE_FILE_BYTES {
        return Err(SceneFileError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    String::from_utf8(bytes).map_err(|e| SceneFileError::NotUtf8 {
        path: path.to_path_buf(),
        valid_up_to: e.utf8_error().valid_up_to(),
    })
}
