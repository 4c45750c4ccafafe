//! The `simgrasp` binary: parses the command line and dispatches to `cli`, whose modules turn
//! flags into the library's config structs; maps errors to exit codes (2: bad input, 1: a failed
//! regression check or any other failure).

mod cli;

use clap::Parser;
use cli::{Cli, Command};
use std::process::ExitCode;

/// Mesa's lavapipe complains on every start when XDG_RUNTIME_DIR is unset (harmless); give it a
/// private folder. Called first thing in main, before any thread exists.
fn quiet_lavapipe() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        let dir = std::env::temp_dir().join(format!("simgrasp-runtime-{}", std::process::id()));
        if std::fs::create_dir_all(&dir).is_ok() {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
            // SAFETY: no other thread exists yet.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}

fn main() -> ExitCode {
    let process_start = std::time::Instant::now();
    quiet_lavapipe();
    // libtorch's CUDA part is loaded by simgrasp::util::torch on first use, not here: commands that never
    // touch a tensor start without it.
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_target(false)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::CornellEval(args) => cli::eval::run(args),
        Command::Scene(args) => cli::scene::run(args).map(|()| false),
        Command::Check(args) => cli::check::run(args).map(|()| false),
        Command::Trial(args) => cli::trial::run(args).map(|()| false),
        Command::Render(args) => cli::render::run(args, process_start).map(|()| false),
        Command::Batch(args) => cli::batch::run(args),
        Command::Merge(args) => cli::batch::merge(args),
        Command::Ceiling(args) => cli::batch::ceiling(args).map(|()| false),
        Command::Synth(args) => cli::synth::run(args).map(|()| false),
        #[cfg(feature = "torch")]
        Command::Train(args) => cli::train::train_command(args).map(|()| false),
        #[cfg(feature = "torch")]
        Command::Model(args) => cli::model::run(args).map(|()| false),
        #[cfg(feature = "torch")]
        Command::Predict(args) => cli::predict::predict_command(args).map(|()| false),
        Command::Objects(args) => cli::objects::run(args).map(|()| false),
        Command::Bench(args) => cli::bench::run(args),
        Command::Info => cli::info().map(|()| false),
    };
    match result {
        Ok(false) => ExitCode::SUCCESS,
        Ok(true) => ExitCode::from(1),
        Err(error) => {
            eprintln!("error: {error:#}");
            let user_input = error.chain().any(|cause| {
                cause
                    .downcast_ref::<simgrasp::Error>()
                    .is_some_and(|e| e.is_user_input())
            });
            ExitCode::from(if user_input { 2 } else { 1 })
        }
    }
}
