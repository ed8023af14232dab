//! The store policy of a run: load a geometry's operators from the store or assemble them,
//! and save what was assembled ([`obtain_operators`]). The store never fails a run: what
//! went wrong with it is a warning and the operators are assembled instead.

use crate::{key_of, FormatError, Store, StoreError};
use serde::Serialize;
use spm_assembly::{assemble_run_into, AssemblyError, AssemblyParams, SystemTarget};
use spm_scene::SceneSpec;
use std::path::PathBuf;
use std::time::Instant;

/// Whether and how a run uses the operator store.
#[derive(Clone, Debug, Default)]
pub enum StorePolicy {
    /// Assemble, do not store (the library default).
    #[default]
    Off,
    /// Load the scene's entry if it is there and valid; otherwise assemble and save it.
    Use(Store),
    /// Assemble and save, replacing any entry.
    Rebuild(Store),
}

/// Where a run's operators came from (`summary.json`, `operators`).
#[derive(Clone, Debug, Serialize)]
pub struct OperatorSource {
    /// The operator key (hex of its first 16 bytes).
    pub key: String,
    /// `assembled` (no store), `store` (loaded), `assembled_and_saved` (a miss or a rebuild),
    /// `assembled_not_stored` (the store could not be written: see `warnings`).
    pub source: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
    /// Seconds to load from the store, or to assemble.
    pub seconds: f64,
    /// Why an existing entry was not used, when it was rebuilt.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rebuilt_because: Option<String>,
    /// What went wrong with the store without stopping the run (an entry that could not be
    /// read or was refused, a save that failed), as printed on stderr.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// The scene's particles and run operators, from the store or assembled, per `policy`.
///
/// The store never fails a run: an entry that cannot be read or is refused (damaged,
/// altered, of another key, of another format or spm version) is re-assembled and replaced,
/// and a store that cannot be written leaves the assembled operators unstored; each says so
/// on stderr (also with `quiet`) and in [`OperatorSource::warnings`]. Only the assembly's own
/// errors (the memory limit, the scene) are errors.
pub fn obtain_operators(
    spec: &SceneSpec,
    policy: &StorePolicy,
    params: AssemblyParams,
    quiet: bool,
) -> Result<
    (
        spm_scene::Particles,
        spm_assembly::RunOperators,
        OperatorSource,
    ),
    AssemblyError,
> {
    let key = key_of(spec)?;
    let say = |m: String| {
        if !quiet {
            eprintln!("  {m}");
        }
    };
    let mut warnings: Vec<String> = Vec::new();
    // Store trouble is printed whatever `quiet` says: the user must know that the store was
    // not used as asked.
    let mut warn = |m: String| {
        eprintln!("  {m}");
        warnings.push(m);
    };
    // Before anything is allocated (the particles of a huge lattice alone can exhaust the
    // memory), and whether the operators will be loaded or assembled: a stored entry is as
    // large as the assembled operators.
    let target = system_target(spec, matches!(policy, StorePolicy::Off), &params);
    let estimate = spm_assembly::check_memory_limit(spec, &params, target)?;
    if let Some(m) = target_note(target, matches!(policy, StorePolicy::Off)) {
        say(m);
    }
    let assemble = || -> Result<_, AssemblyError> {
        say(assembling_note(&estimate, &params));
        let t = Instant::now();
        let (p, mut ops) = assemble_run_into(spec, params, target)?;
        let seconds = t.elapsed().as_secs_f64();
        // The critical step's eigenvalue belongs to the geometry: computed once, stored.
        let e = spm_spectra::critical::extreme(spec, &p, &ops, params.par)?;
        say(format!(
            "operators: max|eig(L)| {:.6e} ({} in {} products, {:.2} s)",
            e.bound,
            match e.method {
                spm_assembly::ExtremeMethod::Lanczos => "Lanczos upper bound",
                spm_assembly::ExtremeMethod::Power => "power iteration",
            },
            e.matvecs,
            e.seconds
        ));
        ops.extreme = Some(e);
        Ok((p, ops, seconds))
    };
    let (store, rebuild) = match policy {
        StorePolicy::Off => {
            let (p, ops, seconds) = assemble()?;
            return Ok((
                p,
                ops,
                OperatorSource {
                    key: key.short(),
                    source: "assembled".into(),
                    path: None,
                    seconds,
                    rebuilt_because: None,
                    warnings,
                },
            ));
        }
        StorePolicy::Use(s) => (s, false),
        StorePolicy::Rebuild(s) => (s, true),
    };
    let mut because = rebuild.then(|| "--rebuild".to_string());
    if !rebuild {
        let particles = spec.particles()?;
        let limit = params
            .memory_limit
            .or_else(spm_assembly::available_memory)
            .unwrap_or(u64::MAX);
        match store.load(&key, particles.len(), limit) {
            Ok(Some((ops, loaded))) => {
                say(format!(
                    "operators: store hit, key {key}, {:.1} MB loaded in {:.3} s from {}",
                    loaded.bytes as f64 / 1e6,
                    loaded.seconds,
                    loaded.path.display()
                ));
                return Ok((
                    particles,
                    ops,
                    OperatorSource {
                        key: key.short(),
                        source: "store".into(),
                        path: Some(loaded.path),
                        seconds: loaded.seconds,
                        rebuilt_because: None,
                        warnings,
                    },
                ));
            }
            Ok(None) => say(format!("operators: store miss, key {key}: assembling")),
            Err(e) => {
                warn(unusable_entry(&e));
                because = Some(e.to_string());
            }
        }
    }
    let (p, ops, seconds) = assemble()?;
    let saved = if ops.stepping.is_some() {
        Err(None)
    } else {
        store.save(&key, spec, &ops, seconds).map_err(Some)
    };
    let (source, path) = match saved {
        Ok(path) => {
            say(format!("operators: saved key {key} to {}", path.display()));
            ("assembled_and_saved", Some(path))
        }
        Err(Some(e)) => {
            warn(format!(
                "warning: operator store: cannot write {e}; the operators are not stored; the \
                 run goes on"
            ));
            ("assembled_not_stored", None)
        }
        Err(None) => {
            warn(format!(
                "note: operator store: key {key} not stored: L was assembled straight into the \
                 stencil storage, as its blocks would not fit"
            ));
            ("assembled_not_stored", None)
        }
    };
    Ok((
        p,
        ops,
        OperatorSource {
            key: key.short(),
            source: source.into(),
            path,
            seconds,
            rebuilt_because: because,
            warnings,
        },
    ))
}

/// What a run says of an assembly into the stencil storage (none for L's blocks).
fn target_note(target: SystemTarget, off: bool) -> Option<String> {
    (target != SystemTarget::Blocks).then(|| {
        format!(
            "operators: L assembled straight into the stencil storage ({})",
            if off {
                "no store: its blocks are never held"
            } else {
                "its blocks would not fit the memory limit; the store holds blocks, so this \
                 entry is not stored"
            }
        )
    })
}

/// What a run says before it assembles: the particles, L's rows and the memory estimate.
fn assembling_note(e: &spm_assembly::MemoryEstimate, params: &AssemblyParams) -> String {
    let limit = params.memory_limit.or_else(spm_assembly::available_memory);
    format!(
        "operators: assembling {} particles, about {:.0} blocks per interior row of L (radius \
         {:.3}); estimated {:.2} GB{}",
        e.particles,
        e.pairs_per_particle,
        e.radius,
        e.bytes as f64 / 1e9,
        limit.map_or(String::new(), |l| format!(
            " of {:.1} GB allowed",
            l as f64 / 1e9
        ))
    )
}

/// Where a run's assembly writes L: straight into the stencil storage
/// ([`SystemTarget::Stencil`]) when the scene steps with it (`operators.storage = "stencil"`),
/// its formulation streams L (`galerkin`) and L's blocks are not wanted: there is no store
/// (`off`), or the blocks would not fit the memory limit (`params.memory_limit`, else the
/// available memory; the entry is then not stored). Otherwise L's blocks, which the store
/// holds and every storage is converted from. Both give the same stencil storage, bit for bit
/// ([`spm_core::StencilBuilder`]).
pub fn system_target(spec: &SceneSpec, off: bool, params: &AssemblyParams) -> SystemTarget {
    let stencil = spec.operators.storage == spm_core::Storage::Stencil
        && spec.formulation.variant == spm_scene::spec::Variant::Galerkin;
    if !stencil {
        return SystemTarget::Blocks;
    }
    let fits = || {
        let limit = params.memory_limit.or_else(spm_assembly::available_memory);
        match (spm_assembly::memory_estimate(spec), limit) {
            (Ok(e), Some(l)) => e.bytes <= l,
            _ => true,
        }
    };
    if off || !fits() {
        SystemTarget::Stencil {
            f32: spec.operators.precision == spm_scene::spec::Precision::F32,
        }
    } else {
        SystemTarget::Blocks
    }
}

/// What a run says of a store entry it cannot use (and re-assembles instead).
fn unusable_entry(e: &StoreError) -> String {
    match e {
        StoreError::Io { path, error } => format!(
            "warning: operator store: cannot read {}: {error}; re-assembling the \
             operators",
            path.display()
        ),
        // Entries of another release: a miss, not damage.
        StoreError::Format {
            error: FormatError::Version { .. },
            ..
        } => format!("note: operator store: {e}; re-assembling"),
        StoreError::Format {
            error: FormatError::SpmVersion { .. },
            ..
        } => format!(
            "note: operator store: {e} (operators of another spm version are not \
             reused); re-assembling"
        ),
        _ => format!(
            "warning: operator store: {e}; the entry is not used: re-assembling \
             and replacing it"
        ),
    }
}
