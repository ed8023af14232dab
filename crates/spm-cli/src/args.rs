//! The command line: `spm`'s subcommands and their options (clap derive).

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
#[command(
    name = "spm",
    version,
    about = "Smoothed point method (Ding et al. 2005) for linear elastic waves"
)]
pub(crate) struct Cli {
    /// Without a subcommand: `spm run` on the embedded default scene (the paper's test).
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
    /// Worker threads (default: all cores; at most 4 per core, as more only contend).
    /// Results do not depend on it.
    #[arg(long, global = true, value_parser = thread_count)]
    pub(crate) threads: Option<usize>,
}

/// A bad value of a numeric option (clap prefixes the option's name).
#[derive(Debug, thiserror::Error)]
pub(crate) enum ValueError {
    #[error(
        "expected a thread count from 1 to {} (4 per logical core of this machine's {cores}; \
         more threads only contend for them)",
        4 * cores
    )]
    Threads { cores: usize },
    #[error("expected a finite number of GB above 0, e.g. 8 or 0.5")]
    Gigabytes,
}

/// `--threads`: 1 to 4 per logical core.
pub(crate) fn thread_count(s: &str) -> Result<usize, ValueError> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match s.parse::<usize>() {
        Ok(n) if (1..=4 * cores).contains(&n) => Ok(n),
        _ => Err(ValueError::Threads { cores }),
    }
}

/// `--memory-limit-gb`: a finite number of GB above 0.
pub(crate) fn gigabytes(s: &str) -> Result<f64, ValueError> {
    match s.parse::<f64>() {
        Ok(g) if g.is_finite() && g > 0.0 => Ok(g),
        _ => Err(ValueError::Gigabytes),
    }
}

#[derive(clap::Args, Debug)]
pub(crate) struct SceneArgs {
    /// Scene file (TOML); the embedded default scene (the paper's test) when omitted.
    pub(crate) scene: Option<PathBuf>,
    /// Override a scene key by its dotted path, e.g. `--set lattice.n=29`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(crate) set: Vec<String>,
    /// Refuse scenes whose operators are estimated above this many GB (default: the
    /// machine's available memory).
    #[arg(long, value_name = "GB", value_parser = gigabytes)]
    pub(crate) memory_limit_gb: Option<f64>,
}

#[derive(clap::Args, Debug, Clone, Default)]
pub(crate) struct StoreArgs {
    /// Operator store directory (default: $SPM_STORE, else `operators/` at the project root).
    #[arg(long, value_name = "DIR")]
    pub(crate) store: Option<PathBuf>,
    /// Neither read nor write the store: assemble.
    #[arg(long, conflicts_with = "rebuild")]
    pub(crate) no_store: bool,
    /// Assemble and replace the store entry.
    #[arg(long)]
    pub(crate) rebuild: bool,
}

/// The project's store: `operators/` at the root of the source tree this binary was built
/// from.
const PROJECT_STORE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../operators");

impl StoreArgs {
    pub(crate) fn store(&self) -> spm_store::Store {
        match &self.store {
            Some(d) => spm_store::Store::new(d),
            None => {
                let dir = Path::new(PROJECT_STORE);
                spm_store::Store::from_env_or(dir.canonicalize().unwrap_or(dir.to_path_buf()))
            }
        }
    }
    pub(crate) fn policy(&self) -> spm_store::StorePolicy {
        if self.no_store {
            spm_store::StorePolicy::Off
        } else if self.rebuild {
            spm_store::StorePolicy::Rebuild(self.store())
        } else {
            spm_store::StorePolicy::Use(self.store())
        }
    }
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// Run a scene: assemble, step in time, record receivers, compare with the reference,
    /// write CSV, JSON and PNG outputs.
    Run {
        #[command(flatten)]
        scene: SceneArgs,
        /// Output directory (default: out/lamb for the default scene, out/STEM for a file).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No pre-run report, no progress bar.
        #[arg(long)]
        quiet: bool,
        #[command(flatten)]
        store: StoreArgs,
        /// Continue the run in this output directory from its checkpoint (the scene saved
        /// there; no SCENE or --set).
        #[arg(long, value_name = "OUT", conflicts_with = "out")]
        resume: Option<PathBuf>,
        /// Abort the process right after this step (tests of checkpoint and resume).
        #[arg(long, hide = true)]
        abort_after_step: Option<u64>,
        /// Replace the outputs of another scene's run in the output directory, or discard its
        /// checkpoint (without it such a directory is refused; a rerun of the same scene
        /// replaces its own outputs). Files that are no run's output are left alone.
        #[arg(long, conflicts_with = "resume")]
        overwrite: bool,
    },
    /// Assemble a scene's run operators and save them in the operator store.
    Assemble {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        store: StoreArgs,
    },
    /// Assemble a scene's operators and write them in Matrix Market with points.csv.
    Export {
        #[command(flatten)]
        scene: SceneArgs,
        /// Output directory.
        #[arg(long, default_value = "out/export")]
        out: PathBuf,
        /// Assemble and write every operator (K·V, Γ·A, L, B, Φ, D), not only the run
        /// operators of the store (L, Φ, dashpots, weights).
        #[arg(long)]
        full: bool,
        #[command(flatten)]
        store: StoreArgs,
    },
    /// Patch tests (translation, rotation, constant strain) per row class and h/dx.
    PatchTest {
        #[command(flatten)]
        scene: SceneArgs,
        /// Values of h/dx to test.
        #[arg(long, value_delimiter = ',', default_value = "1.0,1.2,1.5,2.0")]
        h_over_dx: Vec<f64>,
        /// Write the table as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the table as a Markdown page here.
        #[arg(long)]
        markdown: Option<PathBuf>,
    },
    /// Measure the paper's Lamb test against the analytic solution over lattices, h/dx,
    /// filter and de-convolution; the paper's Figs. 2-5, energy, 1-D plane waves and the
    /// quarter model, as a doc page with CSV and PNG files.
    LambTable {
        /// Directory of the page and its files.
        #[arg(long, default_value = "docs/lamb")]
        out: PathBuf,
        /// Directory of the individual runs.
        #[arg(long, default_value = "out/lamb-table")]
        runs: PathBuf,
        /// Lattices (points per side).
        #[arg(long, value_delimiter = ',', default_value = "15,22,29,43")]
        n: Vec<usize>,
        /// Values of h/dx.
        #[arg(long, value_delimiter = ',', default_value = "1.0,1.2")]
        h_over_dx: Vec<f64>,
        /// Override a scene key on every run, e.g. `--set formulation.variant=difference`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Compare the paper's formulation with galerkin on the Lamb test: errors at the three
    /// receivers, observed orders, spectrum summary and cost, as a doc page (docs/galerkin).
    CompareFormulations {
        /// Directory of the page and its files.
        #[arg(long, default_value = "docs/galerkin")]
        out: PathBuf,
        /// Directory of the individual runs.
        #[arg(long, default_value = "out/compare-formulations")]
        runs: PathBuf,
        /// Lattices (points per side).
        #[arg(long, value_delimiter = ',', default_value = "15,22,29,43")]
        n: Vec<usize>,
        /// h/dx of the paper's formulation.
        #[arg(long, value_delimiter = ',', default_value = "1.0,1.2")]
        paper_h: Vec<f64>,
        /// h/dx of galerkin (its default reciprocal mass).
        #[arg(long, value_delimiter = ',', default_value = "0.65,1.0,1.2")]
        galerkin_h: Vec<f64>,
        /// h/dx of galerkin with the lumped mass (`formulation.reciprocal_mass = 0`).
        #[arg(long, value_delimiter = ',', default_value = "0.65")]
        lumped_h: Vec<f64>,
        /// h/dx of galerkin with central differences (`time.integrator =
        /// "central_difference"`), when that is not galerkin's default integrator.
        #[arg(long, value_delimiter = ',', default_value = "0.7")]
        central_h: Vec<f64>,
    },
    /// Spectra of a scene's operator L/ρ: extreme eigenvalue (Arnoldi), critical step, the
    /// full spectrum and the amplification factor of one step for small scenes.
    Spectrum {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        store: StoreArgs,
        /// Output directory.
        #[arg(long, default_value = "out/spectrum")]
        out: PathBuf,
        /// Export this many eigenvectors (fastest-growing first) as mode_NNN.vtp for
        /// ParaView (full spectrum sizes only).
        #[arg(long, default_value_t = 0)]
        modes: usize,
    },
    /// The spectra of the paper's formulation at several h/dx, as a doc page.
    SpectraReport {
        #[arg(long, default_value = "docs/spectra")]
        out: PathBuf,
        /// Particles per side of the box (dx = 0.5).
        #[arg(long, default_value_t = 7)]
        n: usize,
        #[arg(long, value_delimiter = ',', default_value = "1.0,1.2,1.5,2.0")]
        h_over_dx: Vec<f64>,
    },
    /// Bloch-wave dispersion of the interior operator: P and S phase-velocity error vs
    /// points per wavelength, as a doc page with CSV and PNG.
    Dispersion {
        #[arg(long, default_value = "docs/dispersion")]
        out: PathBuf,
        #[arg(long, value_delimiter = ',', default_value = "1.0,1.2,1.5,2.0")]
        h_over_dx: Vec<f64>,
    },
    /// Stability at the extremes (Δt near Δt_c, λ/μ up to 1000, h/dx 0.8 and 3, jitter,
    /// 10⁵-step energy, scale invariance, degenerate scenes): each case's outcome against what
    /// it expects, as a doc page with CSV (the same cases as the tests `unit::stability`).
    Stability {
        /// Directory of the page and its CSV.
        #[arg(long, default_value = "docs/stability")]
        out: PathBuf,
        /// Directory of the individual runs.
        #[arg(long, default_value = "out/stability")]
        runs: PathBuf,
        /// Only the cases whose names contain one of these (default: all).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
    },
    /// The speed/accuracy trade: a sweep over lattice, h/dx, formulation, filter,
    /// de-convolution and operator precision on a scene with an analytic reference, as
    /// study.csv, pareto.png and study.md (the front and the settings for three budgets).
    Study {
        /// Scene file (TOML) with an analytic reference; the embedded Lamb scene when omitted.
        scene: Option<PathBuf>,
        /// Override a scene key for every point (the grid's keys are set after these).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Directory of study.csv, pareto.png and study.md.
        #[arg(long, default_value = "docs/study")]
        out: PathBuf,
        /// Directory of the individual runs.
        #[arg(long, default_value = "out/study")]
        runs: PathBuf,
        /// Every combination of the axes for both formulations (hours), instead of the
        /// default grid (about 10 minutes on 2 cores).
        #[arg(long)]
        full: bool,
        /// Points run at once (each in its own process; bounds memory to that many runs).
        /// Default 1, so that the measured times are those of an otherwise idle machine.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Replace the grid's lattices (points per side).
        #[arg(long, value_delimiter = ',')]
        n: Vec<usize>,
        /// Only the points whose names contain one of these.
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Operator store directory of the runs (default: the project's).
        #[arg(long, value_name = "DIR")]
        store: Option<PathBuf>,
        /// Run nothing: rebuild study.csv, pareto.png and study.md from the runs already in
        /// --runs (a point without a summary.json is reported as failed).
        #[arg(long)]
        report_only: bool,
    },
    /// Benchmarks reported as tables and CSV. Without a subcommand: the memory-bandwidth
    /// bench (STREAM triad, the mat-vec of every storage of L against the triad and sprs, a
    /// full step, k load cases, the assembly) into out/bench.
    #[command(args_conflicts_with_subcommands = true)]
    Bench {
        #[command(subcommand)]
        what: Option<BenchWhat>,
        #[command(flatten)]
        bandwidth: BandwidthArgs,
    },
    /// Validate a scene without running it: every problem at once (unknown keys, wrong
    /// types, out-of-range values, receivers and loads off the box, the memory estimate
    /// against the machine, a fixed time.dt against the critical step), each with its key
    /// path; exit status 1 when there is any.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        store: StoreArgs,
        /// The output directory the run would use (its free space is checked against the
        /// outputs' size); default as `spm run`'s.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Print the embedded default scene.
    Scene {
        /// Print the default scene as a TOML file to start from.
        #[arg(long)]
        print_default: bool,
    },
}

/// Options of `spm bench` (the bandwidth bench).
#[derive(clap::Args, Debug)]
pub(crate) struct BandwidthArgs {
    /// Lattices (points per side) of the paper's bench scene (the embedded scene with the
    /// paper's formulation, filter off), each at every --h-over-dx; a lattice that would not
    /// fit in memory is skipped. Empty (`--sizes=`) for none.
    #[arg(long, value_delimiter = ',', default_value = "15,31,63,95")]
    pub(crate) sizes: Vec<usize>,
    /// Values of h/dx of the paper's bench scene.
    #[arg(long, value_delimiter = ',', default_value = "1.0,1.5")]
    pub(crate) h_over_dx: Vec<f64>,
    /// Lattices of galerkin's bench scene (the embedded scene, filter off, galerkin's
    /// default h/dx). Empty (`--galerkin-sizes=`) for none.
    #[arg(long, value_delimiter = ',', default_value = "15,31,63,95")]
    pub(crate) galerkin_sizes: Vec<usize>,
    /// Thread counts of the mat-vec and step timings (and the triad).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub(crate) bench_threads: Vec<usize>,
    /// Numbers of load cases stepped together.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4,8,16")]
    pub(crate) cases: Vec<usize>,
    /// Repeats of each mat-vec timing (the best is kept).
    #[arg(long, default_value_t = 5)]
    pub(crate) repeats: usize,
    /// Steps per step timing, three times over; the fastest single step is kept (as the fastest mat-vec is).
    #[arg(long, default_value_t = 5)]
    pub(crate) steps: usize,
    /// Elements of each triad array (default 2^26: 512 MiB each).
    #[arg(long, default_value_t = spm_studies::bench::bandwidth::TRIAD_LEN)]
    pub(crate) triad_len: usize,
    /// CSV and Markdown files are written here.
    #[arg(long, default_value = "out/bench")]
    pub(crate) out: PathBuf,
}

#[derive(Subcommand, Debug)]
pub(crate) enum BenchWhat {
    /// The operator store: load against assembly, and k load cases stepped together.
    Store {
        /// Lattices (points per side) of the default scene.
        #[arg(long, value_delimiter = ',', default_value = "15,31,63")]
        sizes: Vec<usize>,
        /// Values of h/dx.
        #[arg(long, value_delimiter = ',', default_value = "1.0,1.5")]
        h_over_dx: Vec<f64>,
        /// Numbers of load cases stepped together.
        #[arg(long, value_delimiter = ',', default_value = "1,2,4,8")]
        cases: Vec<usize>,
        /// Steps timed per measurement.
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Scratch store directory (removed afterwards).
        #[arg(long, default_value = "out/bench-store/store")]
        store: PathBuf,
        /// CSV files are written here.
        #[arg(long, default_value = "out/bench-store")]
        out: PathBuf,
    },
}
