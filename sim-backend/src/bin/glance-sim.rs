//! `glance-sim`: the simulated hand, wrist F/T sensor and grasped object.

use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, ValueEnum};
use glance::node::signals;
use glance::slip::SensorMount;
use glance_ipc::ServicePrefix;
use glance_sim::ft_sensor::FtSensorModel;
use glance_sim::publisher::{SimOptions, run};
use glance_sim::scenario::{Manipulate, Scenario};

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ScenarioArg {
    /// Grasp, lift, transport, pour until the box rotates in the hand, release (6.2 s, repeats).
    Manipulate,
    /// Hold a constant wrench (`--wrench`) at a fixed grasp (`--grasp-x`, `--grip-force`).
    Hold,
}

/// Simulated robot hand with a wrist F/T sensor holding a box: publishes wrench samples at
/// 650 Hz and grasp states over iceoryx2, like a real driver would.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Service prefix.
    #[arg(long, default_value = glance_ipc::DEFAULT_PREFIX)]
    prefix: String,
    /// Scenario to play.
    #[arg(long, value_enum, default_value = "manipulate")]
    scenario: ScenarioArg,
    /// Stop after this many seconds (default: run until SIGINT/SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Hand-frame wrench for `--scenario hold`: fx,fy,fz,tx,ty,tz in N and N·m.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0,0,0,0,0,0"
    )]
    wrench: Vec<f64>,
    /// Grasp position along the box for `--scenario hold`, m.
    #[arg(long, default_value_t = 0.12)]
    grasp_x: f64,
    /// Grip force for `--scenario hold`, N.
    #[arg(long, default_value_t = 12.0)]
    grip_force: f64,
    /// Ideal sensor: no noise, bias or quantisation.
    #[arg(long)]
    no_noise: bool,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Wrench rate, Hz.
    #[arg(long, default_value_t = 650.0)]
    rate: f64,
    /// Fault injection: make every N-th wrench sample NaN (0: never).
    #[arg(long, default_value_t = 0)]
    nan_every: u64,
    /// Also stream RGB-D frames (640×480, 30 Hz) and the true camera pose.
    #[arg(long)]
    camera: bool,
    /// Encoder noise σ of the published joint states, rad.
    #[arg(long, default_value_t = 0.0005)]
    encoder_noise: f64,
    /// Encoder bias of the published joint states, rad.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    encoder_bias: f64,
}

fn main() -> ExitCode {
    glance::node::process::run_main("glance-sim", "info", real_main)
}

fn real_main() -> anyhow::Result<()> {
    let args = Args::parse();
    let prefix = ServicePrefix::new(&args.prefix).context("--prefix")?;
    anyhow::ensure!(
        args.rate > 0.0 && args.rate <= 10_000.0,
        "--rate must be in (0, 10000] Hz"
    );
    anyhow::ensure!(
        args.wrench.len() == 6,
        "--wrench takes 6 values fx,fy,fz,tx,ty,tz, got {}",
        args.wrench.len()
    );
    anyhow::ensure!(
        args.wrench.iter().all(|v| v.is_finite()),
        "--wrench values must be finite"
    );
    let scenario = match args.scenario {
        ScenarioArg::Manipulate => Scenario::Manipulate(Manipulate::new()),
        ScenarioArg::Hold => Scenario::Hold {
            x: args.grasp_x,
            f_n: args.grip_force,
            force: [args.wrench[0], args.wrench[1], args.wrench[2]],
            torque: [args.wrench[3], args.wrench[4], args.wrench[5]],
        },
    };
    signals::install();
    let options = SimOptions {
        prefix,
        scenario,
        duration_s: args.duration,
        sensor: if args.no_noise {
            FtSensorModel::IDEAL
        } else {
            FtSensorModel::ATI_MINI45
        },
        seed: args.seed,
        rate_hz: args.rate,
        grasp_rate_hz: 50.0,
        mount: SensorMount::SIMULATED_HAND,
        nan_every: args.nan_every,
        camera: args.camera,
        encoder_noise: args.encoder_noise,
        encoder_bias: args.encoder_bias,
    };
    run(&options, signals::stop_requested)?;
    Ok(())
}
