//! `glance-gated`: task gating (paper D) as its own process.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;

use clap::Parser;
use glance::node::gated::run_gated;
use glance::node::{GlanceConfig, Process};

/// The glance task gate: loads trained Bayesian networks (one per task) and answers grasp
/// hypotheses over iceoryx2 request–response with p(task succeeds) and accept / reject —
/// from object and planned action features (PLANNED) or with the executed grasp's hand
/// configuration and tactile features too (EXECUTED).
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Configuration file (TOML), shared by every glance process; glance-gated uses `[ipc]` and `[gate]`.
    /// `--print-config` shows every key with its default.
    #[arg(long, short)]
    config: Option<PathBuf>,
    /// Trained gate model (JSON from `glance experiment gate`), overriding `gate.model`.
    #[arg(long, short)]
    model: Option<PathBuf>,
    /// Service prefix, overriding `ipc.prefix`.
    #[arg(long)]
    prefix: Option<String>,
    /// Acceptance threshold on p(success), overriding the model's.
    #[arg(long)]
    threshold: Option<f64>,
    /// Stop after this many seconds.
    #[arg(long)]
    duration: Option<f64>,
    /// Print the whole configuration file (every process's sections) with its defaults and
    /// exit.
    #[arg(long)]
    print_config: bool,
}

fn main() -> ExitCode {
    glance::node::process::run_main("glance-gated", "info", real_main)
}

fn real_main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.print_config {
        print!("{}", GlanceConfig::default_toml());
        return Ok(());
    }
    let mut config = match &args.config {
        Some(p) => GlanceConfig::load_for(p, Process::Gated)?,
        None => GlanceConfig::default(),
    };
    if let Some(p) = args.prefix {
        config.ipc.prefix = p;
    }
    if let Some(m) = args.model {
        config.gate.model = Some(m);
    }
    if let Some(t) = args.threshold {
        config.gate.threshold = Some(t);
    }
    // The file's values were checked when it was read: what fails now came from a flag.
    config.validate_for(Process::Gated, std::path::Path::new("command line"))?;
    glance::node::signals::install();
    let (stop, watcher) = glance::node::process::stop_flag(args.duration);
    let result = run_gated(config, stop.clone());
    stop.store(true, Ordering::Relaxed);
    let _ = watcher.join();
    let summary = result?;
    tracing::info!(?summary, "glance-gated stopped");
    Ok(())
}
