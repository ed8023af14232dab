//! # spm-cli
//!
//! The `spm` command: `run` (a scene in time, with receivers, reference and figures; the
//! default when no subcommand is given), `lamb-table` (the Lamb test's measured errors as a
//! doc page), `export` (every operator of a scene, in Matrix Market and CSV), `patch-test`
//! (the patch-test table of a scene at several h/dx) and `scene` (print the embedded default
//! scene). [`run`] takes the arguments, so tests call it in-process.

mod args;
mod commands;

use anyhow::Result;
use args::{BenchWhat, Cli, Command, SceneArgs, StoreArgs};
use clap::Parser;
use spm_scene::spec::DEFAULT_SCENE_TOML;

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
    dispatch(command, cli.threads)
}

/// Runs one command (`threads`: the `--threads` given, which studies pass to their runs).
fn dispatch(command: Command, threads: Option<usize>) -> Result<()> {
    match command {
        Command::Run {
            scene,
            out,
            quiet,
            store,
            resume,
            abort_after_step,
            overwrite,
        } => commands::run::run(
            &scene,
            out,
            quiet,
            &store,
            resume,
            abort_after_step,
            overwrite,
        ),
        Command::Assemble { scene, store } => commands::assemble::assemble(&scene, &store),
        Command::Export {
            scene,
            out,
            full,
            store,
        } => commands::export::export(&scene, &out, full, &store),
        Command::PatchTest {
            scene,
            h_over_dx,
            json,
            markdown,
        } => commands::patch::patch(&scene, &h_over_dx, json.as_deref(), markdown.as_deref()),
        Command::Spectrum {
            scene,
            store,
            out,
            modes,
        } => commands::spectrum::spectrum(&scene, &store, &out, modes),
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
        } => spm_studies::bench::store_page(&sizes, &h_over_dx, &cases, steps, &store, &out),
        Command::Bench {
            what: None,
            bandwidth,
        } => commands::bench::bandwidth(&bandwidth),
        Command::Check { scene, store, out } => commands::check::check(&scene, &store, out),
        Command::Scene { print_default } => {
            if !print_default {
                anyhow::bail!("spm scene: nothing to do; use --print-default");
            }
            print!("{DEFAULT_SCENE_TOML}");
            Ok(())
        }
        study => run_study(study, threads),
    }
}

/// The studies behind the documentation pages (spm-studies).
fn run_study(command: Command, threads: Option<usize>) -> Result<()> {
    match command {
        Command::LambTable {
            out,
            runs,
            n,
            h_over_dx,
            set,
        } => spm_studies::lamb_table::lamb_table(&spm_studies::lamb_table::TableArgs {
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
        } => spm_studies::compare::compare(&spm_studies::compare::CompareArgs {
            out,
            runs,
            n,
            paper_h,
            galerkin_h,
            lumped_h,
            central_h,
        }),
        Command::Dispersion { out, h_over_dx } => {
            spm_studies::spectra::dispersion(&out, &h_over_dx)
        }
        Command::Stability { out, runs, only } => {
            spm_studies::stability::page::stability(&out, &runs, &only)
        }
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
        } => spm_studies::study::study(&spm_studies::study::StudyArgs {
            scene: scene.as_deref(),
            sets: &set,
            out: &out,
            runs: &runs,
            full,
            jobs,
            threads,
            n: &n,
            only: &only,
            store: store.as_deref(),
            report_only,
        }),
        Command::SpectraReport { out, n, h_over_dx } => {
            spm_studies::spectra::spectra_report(&out, n, &h_over_dx)
        }
        _ => unreachable!("dispatch sends only the studies here"),
    }
}
