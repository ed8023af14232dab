//! # spm-store
//!
//! The operator store: the [`RunOperators`] of a geometry, assembled once and reused by
//! every load case. An entry lives in `STORE/KEY/` as
//!
//! - `operators.bin`: the checked binary format of [`format`](mod@format) (magic, format version, spm
//!   version, key, payload length, BLAKE3 checksum of all of these and the payload, bincode 2
//!   payload);
//! - `meta.toml`: which scene inputs produced it, sizes, nnz, assembly time, and what was
//!   built and why.
//!
//! `KEY` is the hash of exactly the scene inputs that change an operator ([`KeyInputs`]).
//! Writes are atomic (a temporary file in the entry's directory, then a rename), so a writer
//! killed mid-way leaves the old file or none, and two writers of one key end with one valid
//! file; the temporary file a killed writer leaves is removed by a later save
//! ([`Store::remove_stale_temporaries`]). Every load checks the header (format and spm
//! version), the size limit, the checksum (which covers the header, so an entry whose key was
//! rewritten is refused) and the key before it decodes, and the decoded operators' sizes
//! against the scene.

pub mod format;
mod key;
pub mod policy;

pub use format::FormatError;
pub use key::{key_of, Key, KeyInputs, OPERATORS_VERSION};
pub use policy::{obtain_operators, system_target, OperatorSource, StorePolicy};

use spm_assembly::RunOperators;
use spm_scene::SceneSpec;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A store error: which file, and why.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}: {error}", path.display())]
    Format { path: PathBuf, error: FormatError },
    #[error("{}: the operators do not fit the scene: {why}", path.display())]
    Mismatch {
        path: PathBuf,
        why: spm_assembly::MismatchError,
    },
}

/// What a load took.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub path: PathBuf,
    pub bytes: u64,
    pub seconds: f64,
    pub spm_version: String,
}

/// A directory of entries.
#[derive(Clone, Debug)]
pub struct Store {
    dir: PathBuf,
}

/// The environment variable naming the store directory.
pub const STORE_ENV: &str = "SPM_STORE";

impl Store {
    /// A store in `dir` (created on the first save).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// `$SPM_STORE` if set, else `default` (the CLI passes the project's `operators/`).
    pub fn from_env_or(default: impl Into<PathBuf>) -> Self {
        match std::env::var_os(STORE_ENV) {
            Some(d) if !d.is_empty() => Self::new(PathBuf::from(d)),
            _ => Self::new(default),
        }
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The directory of an entry.
    pub fn entry_dir(&self, key: &Key) -> PathBuf {
        self.dir.join(key.short())
    }

    /// The binary of an entry.
    pub fn entry_path(&self, key: &Key) -> PathBuf {
        self.entry_dir(key).join("operators.bin")
    }

    /// The entry of `key` for a scene of `particles` particles: `Ok(None)` when there is
    /// none, an error when there is one that cannot be used (the caller decides whether to
    /// rebuild; nothing is ever returned unchecked).
    pub fn load(
        &self,
        key: &Key,
        particles: usize,
        limit: u64,
    ) -> Result<Option<(RunOperators, Loaded)>, StoreError> {
        let path = self.entry_path(key);
        let t = Instant::now();
        let mut file = match std::fs::File::open(&path) {
            Ok(f) => f,
            // No such file, or a path through a regular file (no entry can be there).
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                return Ok(None)
            }
            Err(error) => return Err(StoreError::Io { path, error }),
        };
        let (header, ops): (_, RunOperators) =
            match format::read_file_as(&format::MAGIC, &mut file, key, limit) {
                Ok(x) => x,
                Err(format::ReadError::Io(error)) => return Err(StoreError::Io { path, error }),
                Err(format::ReadError::Format(error)) => {
                    return Err(StoreError::Format { path, error })
                }
            };
        ops.verify(particles).map_err(|why| StoreError::Mismatch {
            path: path.clone(),
            why,
        })?;
        let bytes = file.metadata().map_or(0, |m| m.len());
        Ok(Some((
            ops,
            Loaded {
                path,
                bytes,
                seconds: t.elapsed().as_secs_f64(),
                spm_version: header.spm_version,
            },
        )))
    }

    /// Saves an entry (binary and `meta.toml`), atomically; returns the binary's path. The
    /// stale temporary files of the store are removed first
    /// ([`Store::remove_stale_temporaries`]).
    pub fn save(
        &self,
        key: &Key,
        spec: &SceneSpec,
        ops: &RunOperators,
        assembly_seconds: f64,
    ) -> Result<PathBuf, StoreError> {
        let dir = self.entry_dir(key);
        std::fs::create_dir_all(&dir).map_err(|error| StoreError::Io {
            path: dir.clone(),
            error,
        })?;
        self.remove_stale_temporaries();
        let path = self.entry_path(key);
        let len = write_atomic_with(&path, |f| {
            format::write_file_as(&format::MAGIC, f, key, ops)
        })?;
        write_atomic(
            &dir.join("meta.toml"),
            meta_toml(key, spec, ops, len as usize, assembly_seconds).as_bytes(),
        )?;
        Ok(path)
    }

    /// Removes the temporary files that killed writers left in the entry directories of the
    /// store, and returns their paths (a file that cannot be removed is left, silently: this
    /// is housekeeping, never a reason to fail a save).
    ///
    /// A temporary file is named `NAME.tmp-PID-N` ([`write_atomic`]: the writer's process id
    /// and a counter of that process). It is stale when its writer cannot be writing it any
    /// more:
    ///
    /// - on Linux (with `/proc` mounted), when `/proc/PID` does not exist: no process of
    ///   that id runs on this machine. A live process of that id, the writer or one that
    ///   reused its id, keeps the file until it ends.
    /// - elsewhere, or without `/proc`, when it was last modified more than
    ///   [`STALE_TEMPORARY_AGE`] ago.
    ///
    /// A writer on another machine or in another PID namespace sharing the store can be
    /// misjudged as dead; its rename then fails and its run warns and goes on without storing.
    pub fn remove_stale_temporaries(&self) -> Vec<PathBuf> {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return Vec::new();
        };
        let mut removed: Vec<PathBuf> = entries
            .filter_map(|e| e.ok())
            .flat_map(|entry| remove_stale_temporaries_in(&entry.path()))
            .collect();
        removed.sort();
        removed
    }

    /// Every entry directory (key names) in the store.
    pub fn entries(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(&self.dir)
            .map(|rd| {
                rd.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.join("operators.bin").exists())
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    }
}

/// How old a temporary file of the store must be to count as stale where process ids cannot
/// be checked ([`Store::remove_stale_temporaries`]): one hour.
pub const STALE_TEMPORARY_AGE: std::time::Duration = std::time::Duration::from_secs(3600);

/// Removes the stale temporary files of [`write_atomic`] in one directory (not below it), by
/// the rule of [`Store::remove_stale_temporaries`]: a run's output directory, where a run
/// killed while writing its checkpoint leaves `checkpoint.tmp-PID-N`. Returns them, sorted.
pub fn remove_stale_temporaries_in(dir: &Path) -> Vec<PathBuf> {
    let Ok(files) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut removed: Vec<PathBuf> = files
        .filter_map(|e| e.ok())
        .map(|f| f.path())
        .filter(|path| is_stale_temporary(path) && std::fs::remove_file(path).is_ok())
        .collect();
    removed.sort();
    removed
}

/// The writer's process id of a temporary file name `NAME.tmp-PID-X` of [`write_atomic`]
/// (X: the [`TEMPORARY_RANDOM_CHARS`] random characters of `tempfile`, or the decimal counter
/// of earlier releases).
fn temporary_pid(name: &str) -> Option<u32> {
    let (_, tail) = name.rsplit_once(".tmp-")?;
    let (pid, x) = tail.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let random = x.len() == TEMPORARY_RANDOM_CHARS && x.bytes().all(|b| b.is_ascii_alphanumeric());
    if !digits(pid) || !(digits(x) || random) {
        return None;
    }
    pid.parse().ok()
}

/// The random characters of a temporary file's name ([`write_atomic`]).
const TEMPORARY_RANDOM_CHARS: usize = 6;

/// Whether `path` is a temporary file of [`write_atomic`] whose writer is gone (the rule of
/// [`Store::remove_stale_temporaries`]).
fn is_stale_temporary(path: &Path) -> bool {
    let Some(pid) = path
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(temporary_pid)
    else {
        return false;
    };
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return false;
    };
    if !meta.is_file() {
        return false;
    }
    let proc = Path::new("/proc");
    if cfg!(target_os = "linux") && proc.join("self").exists() {
        return !proc.join(pid.to_string()).exists();
    }
    meta.modified()
        .ok()
        .and_then(|t| t.elapsed().ok())
        .is_some_and(|age| age > STALE_TEMPORARY_AGE)
}

/// Writes `bytes` to `path` through a uniquely named temporary file in the same directory,
/// `NAME.tmp-PID-XXXXXX` (this process's id and random characters, by `tempfile`), synced,
/// then renamed over `path` (atomic on POSIX file systems). On an error the temporary file
/// is removed; a writer killed mid-way leaves it, for [`Store::remove_stale_temporaries`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    write_atomic_with(path, |f| f.write_all(bytes).map(|()| bytes.len() as u64)).map(|_| ())
}

/// [`write_atomic`] of what `write` writes to the temporary file (returning its length).
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<u64>,
) -> Result<u64, StoreError> {
    let io = |error| StoreError::Io {
        path: path.to_path_buf(),
        error,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let mut builder = tempfile::Builder::new();
    let prefix = format!("{stem}.tmp-{}-", std::process::id());
    builder.prefix(&prefix).rand_bytes(TEMPORARY_RANDOM_CHARS);
    // The permissions of a file created the usual way (0o666 less the umask), not
    // tempfile's private 0o600: a store is shared by the users of a project.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut tmp = builder.tempfile_in(dir).map_err(io)?;
    let len = write(tmp.as_file_mut()).map_err(io)?;
    tmp.as_file().sync_all().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(len)
}

fn meta_toml(
    key: &Key,
    spec: &SceneSpec,
    ops: &RunOperators,
    file_bytes: usize,
    seconds: f64,
) -> String {
    let inputs = KeyInputs::of(spec).expect("a validated scene");
    let m = spec.material().expect("a validated scene");
    let mut s = String::new();
    s += "# An spm operator-store entry: the operators of one geometry, reused by every load\n";
    s += "# case of it. Delete the directory to drop it; `spm assemble --rebuild` rebuilds it.\n\n";
    s += &format!("key = \"{}\"\n", key.hex());
    s += &format!("spm_version = \"{}\"\n", format::SPM_VERSION);
    s += &format!("format_version = {}\n", format::FORMAT_VERSION);
    s += &format!("operators_version = {}\n\n", OPERATORS_VERSION);
    s += "[inputs]\n# Exactly what the key hashes.\n";
    s += &format!("domain_min = {:?}\n", spec.domain.min);
    s += &format!("domain_max = {:?}\n", spec.domain.max);
    s += &format!("lattice_dims = {:?}\n", inputs.dims);
    s += &format!("jitter = {:?}\n", spec.lattice.jitter);
    s += &format!("seed = {}\n", inputs.seed);
    s += &format!("kernel = \"{:?}\"\n", spec.kernel.kind);
    s += &format!("h_over_dx = {:?}\n", spec.kernel.h_over_dx);
    s += &format!("h = {:?}\n", ops.h);
    s += &format!(
        "lambda = {:?}\nmu = {:?}\nrho = {:?}\n",
        m.lambda, m.mu, m.rho
    );
    let f = &spec.formulation;
    s += &format!(
        "formulation = {{ variant = {:?}, volume_factor = {:?}, shepard = {:?}, basis = {:?}, \
         subcells = {} }}\n",
        f.variant.name(),
        format!("{:?}", f.volume_factor).to_lowercase(),
        format!("{:?}", f.shepard).to_lowercase(),
        format!("{:?}", f.basis).to_lowercase(),
        f.subcells
    );
    s += &format!(
        "boundary = {}\n",
        toml::to_string(&spec.boundary)
            .map(|t| format!("{{ {} }}", t.trim().replace('\n', ", ")))
            .unwrap_or_default()
    );
    s += &format!("filter_alpha = {:?}\n", spec.filter.alpha);
    if let Some(g) = &spec.material.grid {
        let hash: String = g.hash.iter().map(|b| format!("{b:02x}")).collect();
        s += &format!(
            "model = {{ path = {:?}, blake3 = \"{hash}\", grid = {:?} }}\n",
            g.path,
            g.describe()
        );
    }
    for (i, r) in spec.materials.iter().enumerate() {
        let m = r
            .material
            .material_at(&format!("materials[{i}].material"))
            .expect("a validated scene");
        s += &format!(
            "materials_{i} = {{ region = {:?}, lambda = {:?}, mu = {:?}, rho = {:?} }}\n",
            format!("{:?}", r.region),
            m.lambda,
            m.mu,
            m.rho
        );
    }
    s += "\n";
    s += "[sizes]\n";
    s += &format!("particles = {}\n", ops.particles);
    s += &format!("system_blocks = {}\n", ops.system.nnz_blocks());
    s += &format!("system_nnz = {}\n", ops.system.nnz());
    s += &format!(
        "filter_pairs = {}\n",
        ops.filter.as_ref().map_or(0, |f| f.nnz_pairs())
    );
    s += &format!("file_bytes = {file_bytes}\n");
    s += &format!("assembly_seconds = {seconds:?}\n\n");
    s += "[built]\n# What the entry holds, and why (or why not).\n";
    for (k, why) in ops.built(spec) {
        s += &format!("{:?} = {:?}\n", k, why);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_give_the_writer_s_pid() {
        assert_eq!(temporary_pid("operators.tmp-123-0"), Some(123));
        assert_eq!(temporary_pid("meta.tmp-4194305-17"), Some(4_194_305));
        for name in [
            "operators.bin",
            "meta.toml",
            "operators.tmp-",
            "operators.tmp-12",
            "operators.tmp-12-",
            "operators.tmp--3",
            "operators.tmp-x-3",
            "operators.tmp-12-3a",
            "notes.tmp-mine",
        ] {
            assert_eq!(temporary_pid(name), None, "{name}");
        }
    }

    #[test]
    fn only_temporaries_of_dead_writers_are_stale() {
        let dir = std::env::temp_dir().join(format!("spm-store-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = |name: String| {
            let p = dir.join(name);
            std::fs::write(&p, b"x").unwrap();
            p
        };
        let live = file(format!("operators.tmp-{}-5", std::process::id()));
        let other = file("operators.bin".into());
        assert!(!is_stale_temporary(&live) && !is_stale_temporary(&other));
        if cfg!(target_os = "linux") && Path::new("/proc/self").exists() {
            // Above Linux's largest pid_max (2²²): no such process.
            assert!(is_stale_temporary(&file("operators.tmp-4194305-0".into())));
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[cfg(test)]
mod atomic_tests {
    use super::*;

    /// An atomic write leaves the content, no temporary, and the permissions a plain
    /// `File::create` gives (not tempfile's private 0o600).
    #[test]
    fn an_atomic_write_replaces_the_file_with_usual_permissions() {
        let dir = std::env::temp_dir().join(format!("spm-store-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (path, plain) = (dir.join("entry.bin"), dir.join("plain.bin"));
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        std::fs::write(&plain, b"").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode(&path), mode(&plain));
        }
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
        // The temporary's name is one the stale-file rule recognises.
        assert_eq!(temporary_pid("entry.tmp-123-aB3dE9"), Some(123));
        assert_eq!(temporary_pid("entry.tmp-123-x"), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
