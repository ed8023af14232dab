fn main() {
    if let Err(e) = spm_cli::run(std::env::args_os()) {
        eprintln!("error: {e:#}");
        // 130 (128 + SIGINT) for a run stopped by a signal, as shells report one.
        let interrupted = matches!(
            e.downcast_ref::<spm_run::RunError>(),
            Some(spm_run::RunError::Interrupted { .. })
        );
        std::process::exit(if interrupted { 130 } else { 1 });
    }
}
