//! The `glance` command-line tool. Each subcommand lives in its own module; `main` in
//! `bin/glance.rs` only parses and dispatches.

pub mod bench_render;
pub mod bn;
pub mod camera;
pub mod config_check;
pub mod demo;
pub mod experiment_gate;
pub mod experiment_gate_maps;
pub mod experiment_gate_plots;
pub mod experiment_slip;
pub mod experiment_touch;
pub mod experiment_touch_plots;
pub mod experiment_vvs;
pub mod gate;
pub mod mesh_picture;
pub mod monitor;
pub mod plot;
pub mod procs;
pub mod record;
pub mod render;
pub mod replay;
pub mod robot_args;
pub mod slip_add;
pub mod slip_fit;
pub mod slip_train;
pub mod slip_train_recorded;
pub mod soak;
pub mod top;
pub mod touch_explore;
pub mod touch_session;
pub mod vvs_keypoints;
pub mod vvs_track;

use clap::{Parser, Subcommand};

/// glance: real-time perception for robot manipulation (slip boundary, robot pose, touch
/// planning, task gating) over iceoryx2 shared memory.
#[derive(Parser, Debug)]
#[command(name = "glance", version, propagate_version = true)]
pub struct Cli {
    /// Service prefix of the glance instance to talk to.
    #[arg(long, global = true, default_value = glance_ipc::DEFAULT_PREFIX)]
    pub prefix: String,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the simulator and the daemon, play a grasp-and-manipulate scenario and show the
    /// slip margin live; leaves no processes or shared memory behind.
    Demo(demo::DemoArgs),
    /// Record glance services to an MCAP file (opens in Foxglove; replays with `glance
    /// replay`).
    Record(record::RecordArgs),
    /// Publish the sensor streams of a recording again, paced as recorded or as fast as
    /// possible.
    Replay(replay::ReplayArgs),
    /// The configuration file shared by every glance process: check one, print the defaults.
    Config {
        /// What to do.
        #[command(subcommand)]
        command: config_check::ConfigCommand,
    },
    /// Camera tools: write RGB-D frames to the RGB-D folder format.
    Camera {
        /// What to do.
        #[command(subcommand)]
        command: camera::CameraCommand,
    },
    /// Live rates, latencies, gaps and attached ports of every service of the prefix, and the
    /// slip loop's timing (like `top`; `--once` for one table, `--json` for scripts).
    Top(top::TopArgs),
    /// Run the whole system for a long time under client churn and SIGKILL restarts; report
    /// memory, slip-loop lateness, rejected and lost samples (soak.json, soak.md, soak.png).
    Soak(soak::SoakArgs),
    /// Print live states of a service.
    Monitor {
        /// Which service.
        #[command(subcommand)]
        what: MonitorWhat,
    },
    /// Slip models: train from the simulator, fit a GP to your own table.
    Slip {
        /// Which action.
        #[command(subcommand)]
        command: SlipCommand,
    },
    /// Render a robot's silhouette, depth and link-index maps to a PNG (check a URDF and a
    /// camera set-up).
    Render(render::RenderArgs),
    /// Robot pose by virtual visual servoing.
    Vvs {
        /// What to do.
        #[command(subcommand)]
        command: VvsCommand,
    },
    /// Touch planning: explore an object with the simulated tactile hand.
    Touch {
        /// What to do.
        #[command(subcommand)]
        command: TouchCommand,
    },
    /// Bayesian networks on your own data: learn from a CSV table, query, sample.
    Bn {
        /// What to do.
        #[command(subcommand)]
        command: bn::BnCommand,
    },
    /// Task gating: the double-guarded grasp loop against a running glance-gated.
    Gate {
        /// What to do.
        #[command(subcommand)]
        command: gate::GateCommand,
    },
    /// Timing checks that the design depends on.
    Bench {
        /// What to time.
        #[command(subcommand)]
        what: BenchWhat,
    },
    /// Reproduce a paper's experiment in simulation: CSV, PNG plots and a Markdown table.
    Experiment {
        /// Which experiment.
        #[command(subcommand)]
        what: ExperimentWhat,
    },
}

/// `glance vvs …`.
#[derive(Subcommand, Debug)]
pub enum VvsCommand {
    /// Track a recorded RGB-D folder offline; one pose per frame as CSV and JSON.
    Track(vvs_track::TrackArgs),
    /// Build a robot's model keypoint database (ORB on renders from many viewpoints) for
    /// starts far from the truth.
    Keypoints(vvs_keypoints::KeypointsArgs),
}

/// `glance touch …`.
#[derive(Subcommand, Debug)]
pub enum TouchCommand {
    /// Explore one object by touch through glance-touchd; writes the model, the contacts and
    /// a picture coloured by variance.
    Explore(touch_explore::ExploreArgs),
}

/// `glance monitor …`.
#[derive(Subcommand, Debug)]
pub enum MonitorWhat {
    /// Slip states from `glanced` (one line each; `--json` for JSON lines).
    Slip(monitor::MonitorSlipArgs),
}

/// `glance slip …`.
#[derive(Subcommand, Debug)]
pub enum SlipCommand {
    /// Train a slip model from simulated training actions and write the model file.
    Train(slip_train::TrainArgs),
    /// Fit a GP to a CSV table of your own and print hyperparameters and predictions.
    Fit(slip_fit::FitArgs),
    /// Add one measured example to a model file (online update, optional refit).
    Add(slip_add::AddArgs),
}

/// `glance bench …`.
#[derive(Subcommand, Debug)]
pub enum BenchWhat {
    /// Median render time against the 1 ms budget of virtual visual servoing.
    Render(bench_render::BenchRenderArgs),
}

/// `glance experiment …`.
#[derive(Subcommand, Debug)]
pub enum ExperimentWhat {
    /// Paper B, Section V: GPs of f_slip and τ_slip, test points, Fig. 10–12.
    Slip(experiment_slip::ExperimentSlipArgs),
    /// Paper A, Section IV: touch exploration of the ten objects, ordered vs random; Fig. 3,
    /// 4, 5, 7 and accuracy against the true shapes.
    Touch(experiment_touch::ExperimentTouchArgs),
    /// Paper D, Sec. IV–VI: grasp dataset, model selection, 50 hold-out trials of the
    /// Bayesian network and KLR (Table II, Fig. 4–6); writes the trained gate model.
    Gate(experiment_gate::ExperimentGateArgs),
    /// Paper C, Table I: VVS accuracy from random initial offsets, 2-D vs 2-D + 3-D.
    Vvs(experiment_vvs::ExperimentVvsArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Demo(a) => demo::run(&cli.prefix, &a),
        Command::Record(a) => record::run(&cli.prefix, &a),
        Command::Replay(a) => replay::run(&cli.prefix, &a),
        Command::Bn { command } => bn::run(&command),
        Command::Config { command } => config_check::run(&command),
        Command::Top(a) => top::run(&cli.prefix, &a),
        Command::Soak(a) => soak::run(&a),
        Command::Gate { command } => gate::run(&cli.prefix, &command),
        Command::Render(a) => render::run(&a),
        Command::Vvs {
            command: VvsCommand::Track(a),
        } => vvs_track::run(&a),
        Command::Vvs {
            command: VvsCommand::Keypoints(a),
        } => vvs_keypoints::run(&a),
        Command::Touch {
            command: TouchCommand::Explore(a),
        } => touch_explore::run(&cli.prefix, &a),
        Command::Camera {
            command: camera::CameraCommand::Snapshot(a),
        } => camera::snapshot(&cli.prefix, &a),
        Command::Bench {
            what: BenchWhat::Render(a),
        } => bench_render::run(&a),
        Command::Monitor {
            what: MonitorWhat::Slip(a),
        } => monitor::run(&cli.prefix, &a),
        Command::Slip {
            command: SlipCommand::Train(a),
        } => slip_train::run(&a),
        Command::Slip {
            command: SlipCommand::Fit(a),
        } => slip_fit::run(&a),
        Command::Slip {
            command: SlipCommand::Add(a),
        } => slip_add::run(&a),
        Command::Experiment {
            what: ExperimentWhat::Slip(a),
        } => experiment_slip::run(&a),
        Command::Experiment {
            what: ExperimentWhat::Touch(a),
        } => experiment_touch::run(&a),
        Command::Experiment {
            what: ExperimentWhat::Vvs(a),
        } => experiment_vvs::run(&a),
        Command::Experiment {
            what: ExperimentWhat::Gate(a),
        } => experiment_gate::run(&a),
    }
}
