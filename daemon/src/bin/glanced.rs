//! `glanced`: the glance perception daemon (slip-boundary loop at 650 Hz, robot pose tracker).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use glance::node::daemon::{RunOptions, run};
use glance::node::{GlanceConfig, Process};
use glance::rt::LoopSummary;

/// The glance perception daemon: computes the slip boundary of the held object and the margin
/// of the measured wrench to it at 650 Hz, and publishes both over iceoryx2.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Configuration file (TOML), shared by every glance process; glanced uses `[ipc]`,
    /// `[slip]`, `[rt]`, `[pose]` and `[camera]`. Every key is optional; `--print-config`
    /// shows them all with their defaults.
    #[arg(long, short)]
    config: Option<PathBuf>,
    /// Service prefix, overriding `ipc.prefix`.
    #[arg(long)]
    prefix: Option<String>,
    /// Slip model file, overriding `slip.model` (train one with `glance slip train`).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Loop rate in Hz, overriding `slip.rate_hz`.
    #[arg(long)]
    rate: Option<f64>,
    /// CPU to pin the loop to, overriding `rt.cpu`.
    #[arg(long)]
    cpu: Option<usize>,
    /// SCHED_FIFO priority, overriding `rt.priority`.
    #[arg(long)]
    priority: Option<i32>,
    /// Do not ask for SCHED_FIFO, locked memory or pinning.
    #[arg(long)]
    no_rt: bool,
    /// Stop after this many seconds.
    #[arg(long)]
    duration: Option<f64>,
    /// Write the final loop statistics as JSON to this file.
    #[arg(long)]
    stats_json: Option<PathBuf>,
    /// Run the robot pose tracker on the camera stream (`pose.enabled`).
    #[arg(long)]
    pose: bool,
    /// Print the whole configuration file (every process's sections) with its defaults and
    /// exit.
    #[arg(long)]
    print_config: bool,
    /// Run the slip estimator (with `--pose` also the pose tracker) over this recording (from
    /// `glance record`) as fast as possible, instead of on live services; needs `--out`.
    #[arg(long, value_name = "IN.mcap", requires = "out")]
    offline: Option<PathBuf>,
    /// Where `--offline` writes the slip states and pose estimates (MCAP).
    #[arg(long, value_name = "OUT.mcap", requires = "offline")]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    glance::node::process::run_main("glanced", "info", real_main)
}

fn real_main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.print_config {
        print!("{}", GlanceConfig::default_toml());
        return Ok(());
    }
    let mut config = match &args.config {
        Some(p) => GlanceConfig::load_for(p, Process::Glanced)?,
        None => GlanceConfig::default(),
    };
    if let Some(p) = args.prefix {
        config.ipc.prefix = p;
    }
    if args.pose {
        config.pose.enabled = true;
    }
    if let Some(r) = args.rate {
        config.slip.rate_hz = r;
    }
    if let Some(c) = args.cpu {
        config.rt.cpu = Some(c);
    }
    if let Some(p) = args.priority {
        config.rt.priority = Some(p);
    }
    // The file's values were checked when it was read: what fails now came from a flag.
    config
        .validate_for(Process::Glanced, std::path::Path::new("command line"))
        .context("invalid configuration")?;
    if let (Some(input), Some(output)) = (&args.offline, &args.out) {
        let monitor = glance::node::daemon::load_monitor(&config, args.model.as_deref())?;
        let pose = config
            .pose
            .enabled
            .then(|| {
                glance::node::pose_core::PoseCore::new(
                    &config.pose,
                    glance::node::daemon::pose_intrinsics(&config),
                    Default::default(),
                )
                .map(|mut core| {
                    // Offline runs are deterministic: the keypoint database is ready before
                    // the first frame, not whenever its background build ends.
                    core.wait_for_keypoints();
                    core
                })
            })
            .transpose()
            .context("the pose tracker")?;
        let summary = glance::node::offline::run_offline(
            glance::node::daemon::slip_settings(&config),
            monitor,
            pose,
            &config.prefix(),
            input,
            output,
        )?;
        eprintln!(
            "glanced --offline: {} wrench samples and {} grasp states over {:.1} s → {} slip \
             states in {} ({} rejected)",
            summary.wrench_samples,
            summary.grasp_states,
            summary.seconds,
            summary.slip_states,
            output.display(),
            summary.rejected
        );
        if config.pose.enabled {
            eprintln!(
                "glanced --offline: {} camera frames and {} joint states → {} pose estimates \
                 ({} converged, {} bad frames)",
                summary.frames,
                summary.joint_states,
                summary.pose_estimates,
                summary.pose_converged,
                summary.bad_frames
            );
        }
        if let Some(p) = args.stats_json {
            std::fs::write(&p, serde_json::to_string_pretty(&summary)? + "\n")
                .with_context(|| format!("writing {}", p.display()))?;
        }
        if let Some(e) = summary.input_error {
            anyhow::bail!("the recording ends early (everything before this was used): {e}");
        }
        return Ok(());
    }
    let options = RunOptions {
        duration_s: args.duration,
        no_rt: args.no_rt,
        model: args.model,
    };
    let stats = run(&config, &options)?;
    let summary = LoopSummary::of(&stats);
    eprintln!("glanced: {summary}");
    if let Some(p) = args.stats_json {
        std::fs::write(&p, serde_json::to_string_pretty(&summary)? + "\n")
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
