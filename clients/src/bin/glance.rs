//! `glance`: the command-line tool (demo, monitor, slip models, experiments).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = glance_client::cli::Cli::parse();
    match glance_client::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glance: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
