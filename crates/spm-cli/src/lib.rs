//! # spm-cli
//!
//! The `spm` command: `run` (a scene in time, with receivers, reference and figures; the
//! default when no subcommand is given), `lamb-table` (the Lamb test's measured errors as a
//! doc page), `export` (every operator of a scene, in Matrix Market and CSV), `patch-test`
//! (the patch-test table of a scene at several h/dx) and `scene` (print the embedded default
//! scene). [`run`] takes the arguments, so tests call it in-process.

mod check_cmd;
mod compare;
mod lamb_table;
mod spectrum_cmd;
mod stability_cmd;
mod study_cmd;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use spm_assembly::{assemble_scene, export, patch, AssemblyParams};
use spm_core::Par;
use spm_scene::spec::DEFAULT_SCENE_TOML;
use spm_scene::SceneSpec;
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
#[command(
    name = "spm",
    version,
    about = "Smoothed point method (Ding et al. 2005) for linear elastic waves"
)]
struct Cli {
    /// Without a subcommand: `spm run` on the embedded default scene (the paper's test).
    #[command(subcommand)]
    command: Option<Command>,
    /// Worker threads (default: all cores; at most 4 per core, as more only contend).
    /// Results do not depend on it.
    #[arg(long, global = true, value_parser = thread_count)]
    threads: Option<usize>,
}

/// `--threads`: 1 to 4 per logical core.
fn thread_count(s: &str) -> Result<usize, String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match s.parse::<usize>() {
        Ok(n) if (1..=4 * cores).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a thread count from 1 to {} (4 per logical core of this machine's {cores}; \
             more threads only contend for them)",
            4 * cores
        )),
    }
}

/// `--memory-limit-gb`: a finite number of GB above 0.
fn gigabytes(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(g) if g.is_finite() && g > 0.0 => Ok(g),
        _ => Err("expected a finite number of GB above 0, e.g. 8 or 0.5".into()),
    }
}

#[derive(clap::Args, Debug)]
struct SceneArgs {
    /// Scene file (TOML); the embedded default scene (the paper's test) when omitted.
    scene: Option<PathBuf>,
    /// Override a scene key by its dotted path, e.g. `--set lattice.n=29`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Refuse scenes whose operators are estimated above this many GB (default: the
    /// machine's available memory).
    #[arg(long, value_name = "GB", value_parser = gigabytes)]
    memory_limit_gb: Option<f64>,
}

#[derive(clap::Args, Debug, Clone, Default)]
struct StoreArgs {
    /// Operator store directory (default: $SPM_STORE, else `operators/` at the project root).
    #[arg(long, value_name = "DIR")]
    store: Option<PathBuf>,
    /// Neither read nor write the store: assemble.
    #[arg(long, conflicts_with = "rebuild")]
    no_store: bool,
    /// Assemble and replace the store entry.
    #[arg(long)]
    rebuild: bool,
}

/// The project's store: `operators/` at the root of the source tree this binary was built
/// from.
const PROJECT_STORE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../operators");

impl StoreArgs {
    fn store(&self) -> spm_store::Store {
        match &self.store {
            Some(d) => spm_store::Store::new(d),
            None => {
                let dir = Path::new(PROJECT_STORE);
                spm_store::Store::from_env_or(dir.canonicalize().unwrap_or(dir.to_path_buf()))
            }
        }
    }
    fn policy(&self) -> spm_run::StorePolicy {
        if self.no_store {
            spm_run::StorePolicy::Off
        } else if self.rebuild {
            spm_run::StorePolicy::Rebuild(self.store())
        } else {
            spm_run::StorePolicy::Use(self.store())
        }
    }
}

#[derive(Subcommand, Debug)]
enum Command {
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
struct BandwidthArgs {
    /// Lattices (points per side) of the bench scene (the embedded scene with the paper's
    /// formulation, filter off); a lattice that would not fit in memory is skipped.
    #[arg(long, value_delimiter = ',', default_value = "15,31,63,95")]
    sizes: Vec<usize>,
    /// Values of h/dx.
    #[arg(long, value_delimiter = ',', default_value = "1.0,1.5")]
    h_over_dx: Vec<f64>,
    /// Thread counts of the mat-vec and step timings (and the triad).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    bench_threads: Vec<usize>,
    /// Numbers of load cases stepped together.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4,8,16")]
    cases: Vec<usize>,
    /// Repeats of each mat-vec timing (the best is kept).
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// Steps per step timing, three times over; the fastest single step is kept (as the fastest mat-vec is).
    #[arg(long, default_value_t = 5)]
    steps: usize,
    /// Elements of each triad array (default 2^26: 512 MiB each).
    #[arg(long, default_value_t = spm_run::bandwidth::TRIAD_LEN)]
    triad_len: usize,
    /// CSV and Markdown files are written here.
    #[arg(long, default_value = "out/bench")]
    out: PathBuf,
}

#[derive(Subcommand, Debug)]
enum BenchWhat {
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

/// Runs the CLI on `args` (the first is the program name).
pub fn run<I, T>(args: I) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        // --help and --version are answers, not errors.
        Err(e) if !e.use_stderr() => {
            e.print()?;
            return Ok(());
        }
        // A bad argument is the caller's to report (the process is not exited from here).
        Err(e) => {
            let text = e.render().to_string();
            let text = text.strip_prefix("error: ").unwrap_or(&text).trim_end();
            return Err(anyhow::anyhow!("{text}"));
        }
    };
    if let Some(t) = cli.threads {
        // Ignore a second initialisation (in-process tests call run() repeatedly).
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let command = cli.command.unwrap_or(Command::Run {
        scene: SceneArgs {
            scene: None,
            set: vec![],
            memory_limit_gb: None,
        },
        out: None,
        quiet: false,
        store: StoreArgs::default(),
        resume: None,
        abort_after_step: None,
        overwrite: false,
    });
    match command {
        Command::Run {
            scene,
            out,
            quiet,
            store,
            resume,
            abort_after_step,
            overwrite,
        } => cmd_run(
            &scene,
            out,
            quiet,
            &store,
            resume,
            abort_after_step,
            overwrite,
        ),
        Command::Assemble { scene, store } => cmd_assemble(&scene, &store),
        Command::LambTable {
            out,
            runs,
            n,
            h_over_dx,
            set,
        } => lamb_table::lamb_table(&lamb_table::TableArgs {
            out,
            runs,
            n,
            h_over_dx,
            set,
        }),
        Command::CompareFormulations {
            out,
            runs,
            n,
            paper_h,
            galerkin_h,
            lumped_h,
            central_h,
        } => compare::compare(&compare::CompareArgs {
            out,
            runs,
            n,
            paper_h,
            galerkin_h,
            lumped_h,
            central_h,
        }),
        Command::Export {
            scene,
            out,
            full,
            store,
        } => cmd_export(&scene, &out, full, &store),
        Command::PatchTest {
            scene,
            h_over_dx,
            json,
            markdown,
        } => cmd_patch(&scene, &h_over_dx, json.as_deref(), markdown.as_deref()),
        Command::Spectrum {
            scene,
            store,
            out,
            modes,
        } => {
            let (spec, origin) = load_scene(&scene, &[])?;
            let r = spectrum_cmd::spectrum(&spec, &store.policy(), Some(&out), modes)?;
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
        Command::Dispersion { out, h_over_dx } => spectrum_cmd::dispersion(&out, &h_over_dx),
        Command::Stability { out, runs, only } => stability_cmd::stability(&out, &runs, &only),
        Command::Study {
            scene,
            set,
            out,
            runs,
            full,
            jobs,
            n,
            only,
            store,
            report_only,
        } => study_cmd::study(&study_cmd::StudyArgs {
            scene: scene.as_deref(),
            sets: &set,
            out: &out,
            runs: &runs,
            full,
            jobs,
            threads: cli.threads,
            n: &n,
            only: &only,
            store: store.as_deref(),
            report_only,
        }),
        Command::SpectraReport { out, n, h_over_dx } => {
            spectrum_cmd::spectra_report(&out, n, &h_over_dx)
        }
        Command::Bench {
            what:
                Some(BenchWhat::Store {
                    sizes,
                    h_over_dx,
                    cases,
                    steps,
                    store,
                    out,
                }),
            ..
        } => cmd_bench_store(&sizes, &h_over_dx, &cases, steps, &store, &out),
        Command::Bench {
            what: None,
            bandwidth,
        } => cmd_bench_bandwidth(&bandwidth),
        Command::Check { scene, store, out } => check_cmd::check(&scene, &store, out),
        Command::Scene { print_default } => {
            if !print_default {
                anyhow::bail!("spm scene: nothing to do; use --print-default");
            }
            print!("{DEFAULT_SCENE_TOML}");
            Ok(())
        }
    }
}

/// The largest scene file read: a scene is a few kB of TOML, and a larger file (a device
/// such as `/dev/zero`, a data file given by mistake) is refused at this many bytes instead of
/// read whole first.
pub const MAX_SCENE_FILE_BYTES: u64 = 16 << 20;

/// The text of a scene file: at most [`MAX_SCENE_FILE_BYTES`] read, UTF-8; errors name the
/// file (`spm run`, `spm check`, `spm study`, `spm run --resume`).
pub(crate) fn read_scene_file(path: &Path) -> Result<String> {
    use std::io::Read;
    let what = || format!("reading scene file {}", path.display());
    let file = std::fs::File::open(path).with_context(what)?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENE_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .with_context(what)?;
    if bytes.len() as u64 > MAX_SCENE_FILE_BYTES {
        anyhow::bail!(
            "{}: larger than {} MiB; a scene file is TOML text",
            path.display(),
            MAX_SCENE_FILE_BYTES >> 20
        );
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{}: not UTF-8 text (byte {} is not); a scene file is TOML text",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

fn load_scene(args: &SceneArgs, extra: &[String]) -> Result<(SceneSpec, String)> {
    let (text, origin) = match &args.scene {
        Some(p) => (read_scene_file(p)?, p.display().to_string()),
        None => (
            DEFAULT_SCENE_TOML.to_string(),
            "the embedded default scene".to_string(),
        ),
    };
    let mut overrides = args.set.clone();
    overrides.extend_from_slice(extra);
    let spec = SceneSpec::parse_with_overrides(&text, &overrides)
        .with_context(|| format!("in {origin}"))?;
    Ok((spec, origin))
}

fn params(args: &SceneArgs) -> AssemblyParams {
    AssemblyParams {
        par: Par::Rayon,
        memory_limit: args.memory_limit_gb.map(|g| (g * 1e9) as u64),
    }
}

fn cmd_assemble(args: &SceneArgs, store: &StoreArgs) -> Result<()> {
    let (spec, origin) = load_scene(args, &[])?;
    if store.no_store {
        anyhow::bail!("spm assemble: --no-store leaves nothing to do");
    }
    let (_, ops, src) = spm_run::obtain_operators(
        &spec,
        &store.policy(),
        AssemblyParams {
            par: Par::Rayon,
            memory_limit: args.memory_limit_gb.map(|g| (g * 1e9) as u64),
        },
        false,
    )?;
    // Filling the store is this command's whole point: a store that cannot be written is
    // its failure (a run warns and goes on).
    if src.source == "assembled_not_stored" {
        anyhow::bail!(
            "spm assemble: {origin}: the operators of key {} were assembled but not stored \
             (see the warning above)",
            src.key
        );
    }
    eprintln!(
        "spm assemble: {origin}: key {}, {} ({:.3} s), {} particles, {} blocks in L, {:.1} MB; {}",
        src.key,
        src.source,
        src.seconds,
        ops.particles,
        ops.system.nnz_blocks(),
        ops.bytes() as f64 / 1e6,
        src.path
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    );
    Ok(())
}

/// `spm run`'s output directory when `--out` is not given: `out/lamb` for the embedded
/// scene, else `out/STEM` of the scene file.
fn default_out(args: &SceneArgs) -> PathBuf {
    match &args.scene {
        None => PathBuf::from("out/lamb"),
        Some(p) => PathBuf::from("out").join(p.file_stem().unwrap_or(p.as_os_str())),
    }
}

/// The directory a scene's relative paths (time-function tables) are read from: the scene
/// file's, else the working directory.
fn base_dir(args: &SceneArgs) -> PathBuf {
    args.scene
        .as_ref()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The flag SIGINT and SIGTERM set, cleared for this run: the run finishes its step, writes
/// its outputs and a checkpoint, and stops. A second signal while the flag is set ends the
/// process at once (exit status 130), for a run that does not reach the end of its step.
fn interrupt_flag() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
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

fn cmd_run(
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
            "  {} steps of dt = {:.4e} in {:.2} s (assembly {:.2} s); outputs in {}",
            summary.steps,
            summary.dt,
            summary.wall_seconds.stepping,
            summary.wall_seconds.assembly,
            out.display()
        );
        for (name, r) in &summary.receivers {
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
    }
    Ok(())
}

fn cmd_bench_bandwidth(a: &BandwidthArgs) -> Result<()> {
    use spm_run::bandwidth::{bandwidth, csv, markdown, BandwidthPlan};
    if a.bench_threads.contains(&0) {
        anyhow::bail!("--bench-threads: thread counts must be >= 1");
    }
    if a.sizes.iter().any(|&n| n < 3) {
        anyhow::bail!("--sizes: lattices need at least 3 points per side");
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let plan = BandwidthPlan {
        sizes: a.sizes.clone(),
        h_over_dx: a.h_over_dx.clone(),
        threads: a.bench_threads.clone(),
        cases: a.cases.clone(),
        repeats: a.repeats,
        steps: a.steps,
        triad_len: a.triad_len,
        ..BandwidthPlan::default()
    };
    let r = bandwidth(&plan, |line| eprintln!("{line}"))?;
    let write = |name: &str, text: String| -> Result<()> {
        let path = a.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
        Ok(())
    };
    write("triad.csv", csv(&r.triad))?;
    write("kernels.csv", csv(&r.kernels))?;
    write("cases.csv", csv(&r.cases))?;
    write("assembly.csv", csv(&r.assembly))?;
    let cmd: Vec<String> = std::env::args().skip(1).collect();
    let md = format!(
        "# spm bench\n\nMachine: {}. Command: `spm {}`. Bench scene: the embedded Lamb scene \
         with the paper's formulation at n³ and h/dx, filter off. Bytes moved by a mat-vec: \
         the stored arrays of L, x once and y once; GB/s = those bytes over the best of the \
         repeats; \"of triad\": over the STREAM triad at the same threads; \"× sprs\": \
         sprs's serial CSR mat-vec time over this one; step: one central-difference step \
         (mat-vec, 1/ρ, load, dashpots, update, blow-up check), the fastest of the steps \
         timed (as the mat-vec is the fastest of its repeats); max rel. diff: against the \
         blocks-f64 product. CSV: triad.csv, kernels.csv, cases.csv, assembly.csv.\n\n{}",
        spm_run::bandwidth::machine(),
        cmd.join(" "),
        markdown(&r)
    );
    write("bench.md", md.clone())?;
    println!("{md}");
    Ok(())
}

fn cmd_bench_store(
    sizes: &[usize],
    h_over_dx: &[f64],
    cases: &[usize],
    steps: usize,
    store: &Path,
    out: &Path,
) -> Result<()> {
    use spm_run::bench::{case_timings, store_timing};
    std::fs::create_dir_all(out)?;
    let mut csv =
        String::from("n,h_over_dx,particles,blocks,file_bytes,assemble_s,save_s,load_s,speedup\n");
    let mut md = String::from(
        "| n | h/dx | particles | L blocks | file MB | assemble s | save s | load s | assemble / load |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for &n in sizes {
        for &h in h_over_dx {
            let dir = store.join(format!("n{n}_h{h}"));
            let t = store_timing(n, h, &dir, 3)?;
            let _ = std::fs::remove_dir_all(&dir);
            csv += &format!(
                "{},{},{},{},{},{},{},{},{}\n",
                t.n,
                t.h_over_dx,
                t.particles,
                t.blocks,
                t.file_bytes,
                t.assemble_s,
                t.save_s,
                t.load_s,
                t.speedup
            );
            let row = format!(
                "| {} | {} | {} | {} | {:.1} | {:.3} | {:.3} | {:.3} | {:.1} |\n",
                t.n,
                t.h_over_dx,
                t.particles,
                t.blocks,
                t.file_bytes as f64 / 1e6,
                t.assemble_s,
                t.save_s,
                t.load_s,
                t.speedup
            );
            eprint!("{row}");
            md += &row;
        }
    }
    std::fs::write(out.join("store.csv"), &csv)?;
    let mut csv2 = String::from("n,h_over_dx,k,step_s,per_case_s,relative\n");
    md += "\n| n | h/dx | k | s per step (all k) | s per step per case | relative to k = 1 |\n|---|---|---|---|---|---|\n";
    for &n in sizes {
        for &h in h_over_dx {
            for t in case_timings(n, h, cases, steps, Par::Rayon)? {
                csv2 += &format!(
                    "{},{},{},{},{},{}\n",
                    t.n, t.h_over_dx, t.k, t.step_s, t.per_case_s, t.relative
                );
                let row = format!(
                    "| {} | {} | {} | {:.4e} | {:.4e} | {:.3} |\n",
                    t.n, t.h_over_dx, t.k, t.step_s, t.per_case_s, t.relative
                );
                eprint!("{row}");
                md += &row;
            }
        }
    }
    std::fs::write(out.join("cases.csv"), &csv2)?;
    println!("{md}");
    Ok(())
}

fn cmd_export(args: &SceneArgs, out: &Path, full: bool, store: &StoreArgs) -> Result<()> {
    let (spec, origin) = load_scene(args, &[])?;
    let files = if full {
        let (p, ops) = assemble_scene(&spec, params(args))?;
        eprintln!(
            "assembled {origin}: {} particles ({} boundary), h = {}, {} blocks in L; {:.3} s (neighbours {:.3}, weights {:.3}, operators {:.3})",
            p.len(),
            p.boundary.len(),
            ops.h,
            ops.system.nnz_blocks(),
            ops.seconds.iter().sum::<f64>(),
            ops.seconds[0],
            ops.seconds[1],
            ops.seconds[2]
        );
        export::export_operators(out, &p, &ops, &spec.to_toml())
    } else {
        let (p, ops, src) = spm_run::obtain_operators(&spec, &store.policy(), params(args), false)?;
        eprintln!(
            "{origin}: run operators ({}, key {}): {} particles, {} blocks in L",
            src.source,
            src.key,
            p.len(),
            ops.system.nnz_blocks()
        );
        export::export_run_operators(out, &p, &ops, &spec.to_toml())
    }
    .with_context(|| format!("writing to {}", out.display()))?;
    for f in files {
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}

fn cmd_patch(
    args: &SceneArgs,
    h_over_dx: &[f64],
    json: Option<&Path>,
    markdown: Option<&Path>,
) -> Result<()> {
    let mut table = Vec::new();
    let mut variant = spm_scene::spec::Variant::default();
    for &hdx in h_over_dx {
        let (spec, _) = load_scene(args, &[format!("kernel.h_over_dx={hdx}")])?;
        let (p, ops) = assemble_scene(&spec, params(args))?;
        let report = patch::patch_tests_of_scene(&spec, &p, &ops, 2.0 * ops.h)?;
        variant = spec.formulation.variant;
        table.push(PatchRow {
            h_over_dx: hdx,
            lattice: p.dims,
            report,
        });
    }
    let md = patch_markdown(&table, args, variant);
    println!("{md}");
    if let Some(path) = json {
        std::fs::write(path, serde_json::to_string_pretty(&table)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = markdown {
        std::fs::write(path, md).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// The patch-test page of `galerkin` (docs/galerkin-patch-tests.md).
fn galerkin_patch_markdown(table: &[PatchRow], args: &SceneArgs) -> String {
    let mut s = String::new();
    let sets: String = args.set.iter().map(|x| format!(" --set {x}")).collect();
    s += "# Patch tests of the galerkin formulation\n\n";
    s += &format!(
        "Regenerate: `cargo run --release -- patch-test --h-over-dx {}{sets} --markdown \
         docs/galerkin-patch-tests.md`. The tests `unit::galerkin` assert these residuals \
         below C·ε·‖L‖∞·max|u| (docs/galerkin.md).\n\n",
        table
            .iter()
            .map(|r| r.h_over_dx.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    s += "Residual r = L u + f of an exact static field, max over the rows of each class, \
          dimensionless as for the paper's table (docs/patch-tests.md): translation \
          |r|/(μ/h²), rotation |r|/(μ|ω|/h), constant strain (f: the traction σ·n of each \
          face integrated against ψ_I with the same face points as the smoothed strains) \
          |r|/(|σ|_F/h). Rounding-level numbers in every class: the formulation is \
          consistent.\n\n";
    s + &patch_tables(table, 2)
}

/// One h/dx of the patch-test table.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct PatchRow {
    pub h_over_dx: f64,
    pub lattice: [usize; 3],
    pub report: patch::PatchReport,
}

fn patch_markdown(
    table: &[PatchRow],
    args: &SceneArgs,
    variant: spm_scene::spec::Variant,
) -> String {
    if variant == spm_scene::spec::Variant::Galerkin {
        return galerkin_patch_markdown(table, args);
    }
    let mut s = String::new();
    let scene = args
        .scene
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "the default scene".into());
    let sets: String = args.set.iter().map(|x| format!(" --set {x}")).collect();
    s += "# Patch tests of the paper's formulation\n\n";
    s += &format!(
        "Regenerate: `cargo run --release -- patch-test{} --json tests/reference/patch_tests_paper.json --markdown docs/patch-tests.md`\n\
         ({scene}{sets}). The test `unit::patch_tests` pins these numbers.\n\n",
        args.scene.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default()
    );
    s += "Residual r = L u + B T of an exact static field, max over the rows of each class, dimensionless:\n\
          translation |r|/(μ/h²) (max over the three directions), infinitesimal rotation about the box centre\n\
          |r|/(μ|ω|/h), constant strain (with its traction T = σ·n on every facet) |r|/(|σ|_F/h).\n\
          A consistent method gives rounding-level numbers (≈1e-13); the paper's formulation does not\n\
          (FORMULATION.md): in the interior Σ_b K V_b = K0/dx² ≠ 0, and at the boundary the Shepard\n\
          volumes and areas add more.\n\n";
    s + &patch_tables(table, 4)
}

/// The per-h/dx tables of a patch-test page, residuals with `digits` decimals.
fn patch_tables(table: &[PatchRow], digits: usize) -> String {
    let mut s = String::new();
    for row in table {
        s += &format!(
            "## h/dx = {} (lattice {}×{}×{})\n\n",
            row.h_over_dx, row.lattice[0], row.lattice[1], row.lattice[2]
        );
        s += "| row class | rows | translation | rotation | constant strain |\n|---|---:|---:|---:|---:|\n";
        for c in &row.report.classes {
            s += &format!(
                "| {} | {} | {:.d$e} | {:.d$e} | {:.d$e} |\n",
                c.class.name(),
                c.rows,
                c.translation,
                c.rotation,
                c.constant_strain,
                d = digits
            );
        }
        s += "\n";
    }
    s
}
