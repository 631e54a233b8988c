//! The `lantern` binary: parses arguments and hands over to [`lantern::cli`].

use clap::Parser as _;

fn main() -> std::process::ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "warn,wgpu_hal=error,wgpu_core=error".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    match lantern::cli::run(lantern::cli::Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {}", lantern::cli::error_message(&error));
            std::process::ExitCode::FAILURE
        }
    }
}
