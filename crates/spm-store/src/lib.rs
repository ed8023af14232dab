//! # spm-store
//!
//! The operator store: the [`RunOperators`] of a geometry, assembled once and reused by
//! every load case. An entry lives in `STORE/KEY/` as
//!
//! - `operators.bin`: the checked binary format of [`format`] (magic, format version, spm
//!   version, key, payload length, BLAKE3 checksum, bincode 2 payload);
//! - `meta.toml`: which scene inputs produced it, sizes, nnz, assembly time, and what was
//!   built and why.
//!
//! `KEY` is the hash of exactly the scene inputs that change an operator ([`KeyInputs`]).
//! Writes are atomic (a temporary file in the entry's directory, then a rename), so a writer
//! killed mid-way leaves the old file or none, and two writers of one key end with one valid
//! file. Every load checks the header, the key, the size limit and the checksum before it
//! decodes, and the decoded operators' sizes against the scene.

pub mod format;
mod key;

pub use format::FormatError;
pub use key::{key_of, Key, KeyInputs, OPERATORS_VERSION};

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
    Mismatch { path: PathBuf, why: String },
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
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(error) => return Err(StoreError::Io { path, error }),
        };
        let (header, ops): (_, RunOperators) =
            format::decode(&bytes, key, limit).map_err(|error| StoreError::Format {
                path: path.clone(),
                error,
            })?;
        ops.check(particles).map_err(|why| StoreError::Mismatch {
            path: path.clone(),
            why,
        })?;
        Ok(Some((
            ops,
            Loaded {
                path,
                bytes: bytes.len() as u64,
                seconds: t.elapsed().as_secs_f64(),
                spm_version: header.spm_version,
            },
        )))
    }

    /// Saves an entry (binary and `meta.toml`), atomically; returns the binary's path.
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
        let bytes = format::encode(key, ops);
        let path = self.entry_path(key);
        write_atomic(&path, &bytes)?;
        write_atomic(
            &dir.join("meta.toml"),
            meta_toml(key, spec, ops, bytes.len(), assembly_seconds).as_bytes(),
        )?;
        Ok(path)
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

/// Writes `bytes` to `path` through a uniquely named temporary file in the same directory
/// and a rename (atomic on POSIX file systems).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let io = |error| StoreError::Io {
        path: path.to_path_buf(),
        error,
    };
    let tmp = path.with_extension(format!(
        "tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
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
    s += &format!("spm_version = \"{}\"\n", env!("CARGO_PKG_VERSION"));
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
    s += &format!("filter_alpha = {:?}\n\n", spec.filter.alpha);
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
