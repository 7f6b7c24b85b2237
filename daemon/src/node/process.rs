//! What every glance binary does around its own work: logs via `tracing` to stderr (level
//! from `RUST_LOG`, else `default_level`), errors printed with their chain, exit code 2.

use std::process::ExitCode;

/// An error meaning "the command has already reported its outcome; exit with this code",
/// for commands whose result is an exit status (`glance config check` exits 1 when the file
/// has errors, after listing them).
#[derive(Debug, thiserror::Error)]
#[error("exit status {0}")]
pub struct ExitWith(pub u8);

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
        Err(e) => match e.downcast_ref::<ExitWith>() {
            Some(ExitWith(code)) => ExitCode::from(*code),
            None => {
                eprintln!("{name}: error: {}", error_message(&e));
                ExitCode::from(2)
            }
        },
    }
}

/// The error and its causes, `: `-separated, leaving out a cause whose text the message
/// already ends with: the library errors name their cause in their own text (`{path}: {source}`)
/// and also return it as `source()`, which `{:#}` would print a second time.
pub fn error_message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// A stop flag for a daemon's main loop: set on SIGINT / SIGTERM (once
/// [`super::signals::install`] ran) or when `duration_s` seconds have passed. The watcher
/// thread polls every 20 ms and ends once the flag is set; join it after the loop.
pub fn stop_flag(
    duration_s: Option<f64>,
) -> (
    std::sync::Arc<std::sync::atomic::AtomicBool>,
    std::thread::JoinHandle<()>,
) {
    use std::sync::atomic::Ordering;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let deadline = duration_s
        .map(|s| std::time::Instant::now() + std::time::Duration::from_secs_f64(s.max(0.0)));
    let watcher = std::thread::spawn(move || {
        while !flag.load(Ordering::Relaxed) {
            if super::signals::stop_requested()
                || deadline.is_some_and(|d| std::time::Instant::now() >= d)
            {
                flag.store(true, Ordering::Relaxed);
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    });
    (stop, watcher)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_already_in_the_message_is_printed_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file");
        #[derive(Debug, thiserror::Error)]
        #[error("/a.mcap: {source}")]
        struct Named {
            source: std::io::Error,
        }
        let e = anyhow::Error::new(Named { source: io }).context("reading the recording");
        assert_eq!(
            error_message(&e),
            "reading the recording: /a.mcap: No such file"
        );
        let plain = anyhow::anyhow!("inner").context("outer");
        assert_eq!(error_message(&plain), "outer: inner");
    }
}
