//! What every glance binary does around its own work: logs via `tracing` to stderr (level
//! from `RUST_LOG`, else `default_level`), errors printed with their chain, exit code 2.

use std::process::ExitCode;

/// Runs `body` as the whole program `name`: sets up logging, maps an error to exit code 2
/// with `name: error: …` on stderr.
pub fn run_main(
    name: &str,
    default_level: &str,
    body: impl FnOnce() -> anyhow::Result<()>,
) -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| default_level.into()),
        )
        .with_writer(std::io::stderr)
        .init();
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
