//! `glance slip train`: the training campaign of paper B in the simulator (or recordings of
//! one, [`super::slip_train_recorded`]), peak extraction, GP fit, model file.

use std::path::PathBuf;

use anyhow::Context;
use glance::gp::FitOptions;
use glance::node::config::{GlanceConfig, Process};
use glance::slip::training::example_from_profile;
use glance::slip::{Feature, PeakOptions, SensorMount, SlipModel, TrainingAction, TrainingExample};
use glance_sim::actions::ActionRun;
use glance_sim::campaign::{Campaign, CampaignRuns};

use super::slip_train_recorded::{self as recorded, SensorSetup};

/// Which action trains the τ_slip GP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TauAction {
    /// Pushing the object on a corner (paper B, Fig. 8): consistent with pushes in use.
    Push,
    /// Rotating the hand about the held object (Fig. 9).
    Rotate,
}

/// Arguments of `glance slip train`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// Model file to write.
    #[arg(long, short, default_value = "glance-slip-model.toml")]
    pub out: PathBuf,
    /// Action that trains τ_slip.
    #[arg(long, value_enum, default_value = "push")]
    pub tau_action: TauAction,
    /// Sliding examples for f_slip.
    #[arg(long, default_value_t = 14)]
    pub slides: usize,
    /// Pushing (or rotation) examples for τ_slip.
    #[arg(long, default_value_t = 10)]
    pub pushes: usize,
    /// Grip force during training, N.
    #[arg(long, default_value_t = 12.0)]
    pub grip_force: f64,
    /// Seed of the simulation.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Restarts of the hyperparameter search.
    #[arg(long, default_value_t = 8)]
    pub restarts: usize,
    /// Train from recordings instead of the simulator: a recording (`glance record`, wrench
    /// and grasp services) of sliding actions for f_slip, one grasp per action. Repeatable.
    #[arg(long, value_name = "FILE.mcap", requires = "tau_recordings")]
    pub slides_from: Vec<PathBuf>,
    /// Recorded pushes on a corner for τ_slip (with `--slides-from`). Repeatable.
    #[arg(
        long,
        value_name = "FILE.mcap",
        group = "tau_recordings",
        requires = "slides_from"
    )]
    pub pushes_from: Vec<PathBuf>,
    /// Recorded hand rotations for τ_slip (with `--slides-from`), instead of pushes.
    /// Repeatable.
    #[arg(
        long,
        value_name = "FILE.mcap",
        group = "tau_recordings",
        requires = "slides_from"
    )]
    pub rotations_from: Vec<PathBuf>,
    /// Grasp features of a model trained from recordings, comma-separated (hand_x, hand_y,
    /// hand_z, grip_force, extra0 …).
    #[arg(long, value_delimiter = ',', default_value = "hand_x")]
    pub features: Vec<String>,
    /// Configuration file for training from recordings: the sensor mount and range of
    /// `[slip.sensor]` (default: the simulated hand's).
    #[arg(long, short)]
    pub config: Option<PathBuf>,
}

/// Training examples from simulated runs: the peak of each profile.
pub fn examples(runs: &[ActionRun]) -> anyhow::Result<Vec<TrainingExample>> {
    let mount = SensorMount::SIMULATED_HAND;
    runs.iter()
        .enumerate()
        .map(|(i, r)| {
            example_from_profile(
                &r.profile,
                r.setup.action,
                vec![r.setup.x],
                &mount,
                &PeakOptions::default(),
            )
            .with_context(|| {
                format!(
                    "{} action {i} at x = {:.3} m",
                    r.setup.action.as_str(),
                    r.setup.x
                )
            })
        })
        .collect()
}

/// Trains a model from a campaign, τ_slip from `tau_action`.
pub fn train(
    runs: &CampaignRuns,
    tau_action: TauAction,
    options: &FitOptions,
) -> anyhow::Result<SlipModel> {
    let mut ex = examples(&runs.slides)?;
    ex.extend(examples(match tau_action {
        TauAction::Push => &runs.pushes,
        TauAction::Rotate => &runs.rotations,
    })?);
    let mut model = SlipModel::train(vec![Feature::HandX], &ex, options)?;
    model.description = format!(
        "trained by glance {} from {} simulated slides and {} simulated {}es",
        env!("CARGO_PKG_VERSION"),
        runs.slides.len(),
        ex.len() - runs.slides.len(),
        match tau_action {
            TauAction::Push => "push",
            TauAction::Rotate => "rotation",
        }
    );
    Ok(model)
}

/// Trains from the recordings named in `args`.
fn train_from_recordings(args: &TrainArgs, options: &FitOptions) -> anyhow::Result<SlipModel> {
    let features = args
        .features
        .iter()
        .map(|f| Feature::parse(f).with_context(|| format!("--features {f:?}")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let config = match &args.config {
        Some(p) => GlanceConfig::load_for(p, Process::Glanced)?,
        None => GlanceConfig::default(),
    };
    let sensor = SensorSetup {
        mount: config.mount(),
        limits: config.wrench_limits(),
    };
    let (tau_action, tau_name, tau_files) = if args.rotations_from.is_empty() {
        (TrainingAction::Push, "pushes", &args.pushes_from)
    } else {
        (TrainingAction::Rotate, "rotations", &args.rotations_from)
    };
    let f = recorded::examples(&args.slides_from, TrainingAction::Slide, &features, &sensor)?;
    let tau = recorded::examples(tau_files, tau_action, &features, &sensor)?;
    for (set, what) in [(&f, "slides"), (&tau, tau_name)] {
        for s in &set.skipped {
            tracing::warn!("left out: {s}");
        }
        eprintln!(
            "{what}: {} grasp episodes, {} examples, {} left out, {} samples rejected",
            set.episodes,
            set.examples.len(),
            set.skipped.len(),
            set.rejected
        );
    }
    anyhow::ensure!(
        f.examples.len() >= 2 && tau.examples.len() >= 2,
        "need at least 2 examples of each action, found {} slides and {} {tau_name}",
        f.examples.len(),
        tau.examples.len(),
    );
    let files = |p: &[PathBuf]| {
        p.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let description = format!(
        "trained by glance {} from {} recorded slides ({}) and {} recorded {tau_name} ({})",
        env!("CARGO_PKG_VERSION"),
        f.examples.len(),
        files(&args.slides_from),
        tau.examples.len(),
        files(tau_files)
    );
    let mut examples = f.examples;
    examples.extend(tau.examples);
    let mut model = SlipModel::train(features, &examples, options)?;
    model.description = description;
    Ok(model)
}

/// Runs `glance slip train`.
pub fn run(args: &TrainArgs) -> anyhow::Result<()> {
    let options = FitOptions {
        restarts: args.restarts,
        seed: args.seed,
        ..FitOptions::default()
    };
    let model = if args.slides_from.is_empty() {
        train_from_simulation(args, &options)?
    } else {
        train_from_recordings(args, &options)?
    };
    model.save(&args.out)?;
    for (name, gp, unit) in [
        ("f_slip", &model.f_slip, "N"),
        ("tau_slip", &model.tau_slip, "N·m"),
    ] {
        let k = gp.kernel();
        println!(
            "{name}: {} examples, σ_f = {:.4} {unit}, l = {:.4} m, σ_n = {:.4} {unit}, log marginal likelihood = {:.3}",
            gp.len(),
            k.signal_std,
            k.length_scales[0],
            k.noise_std,
            gp.log_marginal_likelihood()
        );
    }
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Simulates the campaign `args` describe and trains on it.
fn train_from_simulation(args: &TrainArgs, options: &FitOptions) -> anyhow::Result<SlipModel> {
    anyhow::ensure!(
        args.slides >= 2 && args.pushes >= 2,
        "need at least 2 slides and 2 pushes"
    );
    let campaign = Campaign {
        slides: args.slides,
        pushes: args.pushes,
        rotations: args.pushes,
        tests: 0,
        f_n: args.grip_force,
        seed: args.seed,
        ..Campaign::default()
    };
    eprintln!(
        "simulating {} slides and {} {:?} actions …",
        args.slides, args.pushes, args.tau_action
    );
    let runs = campaign.run();
    train(&runs, args.tau_action, options)
}
