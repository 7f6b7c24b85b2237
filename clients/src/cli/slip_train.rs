//! `glance slip train`: the training campaign of paper B in the simulator, peak extraction,
//! GP fit, model file.

use std::path::PathBuf;

use anyhow::Context;
use glance::gp::FitOptions;
use glance::slip::training::example_from_profile;
use glance::slip::{Feature, PeakOptions, SensorMount, SlipModel, TrainingExample};
use glance_sim::actions::ActionRun;
use glance_sim::campaign::{Campaign, CampaignRuns};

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

/// Runs `glance slip train`.
pub fn run(args: &TrainArgs) -> anyhow::Result<()> {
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
    let options = FitOptions {
        restarts: args.restarts,
        seed: args.seed,
        ..FitOptions::default()
    };
    let model = train(&runs, args.tau_action, &options)?;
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
