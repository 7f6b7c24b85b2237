//! `glance-sim`: the simulated hand, wrist F/T sensor and grasped object.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use glance::node::config::SimScenario;
use glance::node::{GlanceConfig, Process, signals};
use glance::render::PinholeCamera;
use glance::slip::SensorMount;
use glance_sim::ft_sensor::FtSensorModel;
use glance_sim::publisher::{SimOptions, run};
use glance_sim::scenario::{Manipulate, Scenario, TrainingPlay};

/// Simulated robot hand with a wrist F/T sensor holding a box: publishes wrench samples at
/// 650 Hz and grasp states over iceoryx2, like a real driver would. Settings come from
/// `[ipc]`, `[sim]` and `[camera]` of the configuration file; each flag overrides its key.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Configuration file (TOML), shared by every glance process; glance-sim uses `[ipc]`,
    /// `[sim]` and `[camera]`. `--print-config` shows every key with its default.
    #[arg(long, short)]
    config: Option<PathBuf>,
    /// Service prefix, overriding `ipc.prefix` (default "glance").
    #[arg(long)]
    prefix: Option<String>,
    /// Scenario to play, overriding `sim.scenario` (default manipulate).
    #[arg(long, value_enum)]
    scenario: Option<SimScenario>,
    /// Stop after this many seconds (default: run until SIGINT/SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Hand-frame wrench for `--scenario hold`: fx,fy,fz,tx,ty,tz in N and N·m, overriding
    /// `sim.hold.wrench`.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    wrench: Option<Vec<f64>>,
    /// Grasp position along the box for `--scenario hold`, m, overriding `sim.hold.grasp_x`.
    #[arg(long)]
    grasp_x: Option<f64>,
    /// Grip force for `--scenario hold`, N, overriding `sim.hold.grip_force`.
    #[arg(long)]
    grip_force: Option<f64>,
    /// Action of `--scenario training`, overriding `sim.training.action`.
    #[arg(long, value_enum)]
    training_action: Option<glance::slip::TrainingAction>,
    /// Number of actions of `--scenario training`, overriding `sim.training.count`.
    #[arg(long)]
    training_count: Option<usize>,
    /// Ideal sensor: no noise, bias or quantisation (`sim.noise = false`).
    #[arg(long)]
    no_noise: bool,
    /// Seed of the sensor noise, overriding `sim.seed`.
    #[arg(long)]
    seed: Option<u64>,
    /// Wrench rate, Hz, overriding `sim.wrench_rate_hz`.
    #[arg(long)]
    rate: Option<f64>,
    /// Fault injection: make every N-th wrench sample NaN (0: never), overriding
    /// `sim.nan_every`.
    #[arg(long)]
    nan_every: Option<u64>,
    /// Also stream RGB-D frames and the true camera pose (`sim.camera = true`).
    #[arg(long)]
    camera: bool,
    /// Encoder noise σ of the published joint states, rad, overriding `sim.encoder_noise`.
    #[arg(long)]
    encoder_noise: Option<f64>,
    /// Encoder bias of the published joint states, rad, overriding `sim.encoder_bias`.
    #[arg(long, allow_hyphen_values = true)]
    encoder_bias: Option<f64>,
    /// Print the whole configuration file (every process's sections) with its defaults and
    /// exit.
    #[arg(long)]
    print_config: bool,
}

fn main() -> ExitCode {
    glance::node::process::run_main("glance-sim", "info", real_main)
}

/// The configuration with the flags applied.
fn configure(args: &Args) -> anyhow::Result<GlanceConfig> {
    let mut config = match &args.config {
        Some(p) => GlanceConfig::load_for(p, Process::Sim)?,
        None => GlanceConfig::default(),
    };
    let sim = &mut config.sim;
    if let Some(p) = &args.prefix {
        // Named as the user wrote it, not as the configuration key it overrides.
        glance_ipc::ServicePrefix::new(p).with_context(|| format!("--prefix {p:?}"))?;
        config.ipc.prefix = p.clone();
    }
    if let Some(s) = args.scenario {
        sim.scenario = s;
    }
    if let Some(w) = &args.wrench {
        anyhow::ensure!(
            w.len() == 6,
            "--wrench takes 6 values fx,fy,fz,tx,ty,tz, got {}",
            w.len()
        );
        sim.hold.wrench.copy_from_slice(w);
    }
    if let Some(x) = args.grasp_x {
        sim.hold.grasp_x = x;
    }
    if let Some(f) = args.grip_force {
        sim.hold.grip_force = f;
    }
    if let Some(a) = args.training_action {
        sim.training.action = a;
    }
    if let Some(n) = args.training_count {
        sim.training.count = n;
    }
    if args.no_noise {
        sim.noise = false;
    }
    if let Some(s) = args.seed {
        sim.seed = s;
    }
    if let Some(r) = args.rate {
        sim.wrench_rate_hz = r;
    }
    if let Some(n) = args.nan_every {
        sim.nan_every = n;
    }
    if args.camera {
        sim.camera = true;
    }
    if let Some(n) = args.encoder_noise {
        sim.encoder_noise = n;
    }
    if let Some(b) = args.encoder_bias {
        sim.encoder_bias = b;
    }
    config
        .validate_for(
            Process::Sim,
            args.config.as_deref().unwrap_or(Path::new("command line")),
        )
        .context("invalid settings")?;
    Ok(config)
}

fn real_main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.print_config {
        print!("{}", GlanceConfig::default_toml());
        return Ok(());
    }
    let config = configure(&args)?;
    let sim = &config.sim;
    let hold = &sim.hold;
    let scenario = match sim.scenario {
        SimScenario::Manipulate => Scenario::Manipulate(Manipulate::new()),
        SimScenario::Hold => Scenario::Hold {
            x: hold.grasp_x,
            f_n: hold.grip_force,
            force: [hold.wrench[0], hold.wrench[1], hold.wrench[2]],
            torque: [hold.wrench[3], hold.wrench[4], hold.wrench[5]],
        },
        SimScenario::Training => {
            let t = &sim.training;
            Scenario::Training(TrainingPlay::new(t.action, t.count, t.grip_force, sim.seed))
        }
    };
    let c = &config.camera;
    signals::install();
    let options = SimOptions {
        prefix: config.prefix(),
        scenario,
        duration_s: args.duration,
        sensor: if sim.noise {
            FtSensorModel::ATI_MINI45
        } else {
            FtSensorModel::IDEAL
        },
        seed: sim.seed,
        rate_hz: sim.wrench_rate_hz,
        grasp_rate_hz: sim.grasp_rate_hz,
        mount: SensorMount::SIMULATED_HAND,
        nan_every: sim.nan_every,
        camera: sim.camera,
        camera_model: PinholeCamera::from_intrinsics(&c.intrinsics()),
        camera_mount: (c.eye, c.target),
        encoder_noise: sim.encoder_noise,
        encoder_bias: sim.encoder_bias,
    };
    run(&options, signals::stop_requested)?;
    Ok(())
}
