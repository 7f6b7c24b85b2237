//! `glance-touchd`: touch planning (paper A) as its own process.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;

use clap::Parser;
use glance::node::touchd::run_touchd;
use glance::node::{GlanceConfig, Process};
use glance::touch::planner::Strategy;

/// The glance touch planner: builds a GP implicit surface of the object from its point
/// cloud and the tactile contacts of each touch, and publishes the most informative next
/// touch and a shape summary (descriptors, category scores) after every update.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Configuration file (TOML), shared by every glance process; glance-touchd uses `[ipc]` and `[touch]`.
    /// `--print-config` shows every key with its default.
    #[arg(long, short)]
    config: Option<PathBuf>,
    /// Service prefix, overriding `ipc.prefix`.
    #[arg(long)]
    prefix: Option<String>,
    /// Touch selection: ordered (maximum variance), random or exhaustive.
    #[arg(long)]
    strategy: Option<Strategy>,
    /// Seed of the random strategy.
    #[arg(long)]
    seed: Option<u64>,
    /// Reference library for category scores, overriding `touch.references`.
    #[arg(long)]
    references: Option<PathBuf>,
    /// Write the model (PLY with variances, points as CSV) into this folder after every
    /// update, overriding `touch.snapshot_dir`.
    #[arg(long)]
    snapshot_dir: Option<PathBuf>,
    /// Stop after this many seconds.
    #[arg(long)]
    duration: Option<f64>,
    /// Print the whole configuration file (every process's sections) with its defaults and
    /// exit.
    #[arg(long)]
    print_config: bool,
}

fn main() -> ExitCode {
    glance::node::process::run_main("glance-touchd", "info", real_main)
}

fn real_main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.print_config {
        print!("{}", GlanceConfig::default_toml());
        return Ok(());
    }
    let mut config = match &args.config {
        Some(p) => GlanceConfig::load_for(p, Process::Touchd)?,
        None => GlanceConfig::default(),
    };
    if let Some(p) = args.prefix {
        config.ipc.prefix = p;
    }
    if let Some(s) = args.strategy {
        config.touch.strategy = s;
    }
    if let Some(s) = args.seed {
        config.touch.seed = s;
    }
    if let Some(d) = args.snapshot_dir {
        config.touch.snapshot_dir = Some(d);
    }
    if let Some(r) = args.references {
        config.touch.references = Some(r);
    }
    // The file's values were checked when it was read: what fails now came from a flag.
    config.validate_for(Process::Touchd, std::path::Path::new("command line"))?;
    glance::node::signals::install();
    let (stop, watcher) = glance::node::process::stop_flag(args.duration);
    let result = run_touchd(config, stop.clone());
    stop.store(true, Ordering::Relaxed);
    let _ = watcher.join();
    let summary = result?;
    tracing::info!(?summary, "glance-touchd stopped");
    Ok(())
}
