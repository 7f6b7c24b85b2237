//! `glance slip add`: one new training example added to a model file, online: the GP's
//! Cholesky factor is extended in O(n²), and with `--refit` the hyperparameters are optimised
//! again.

use std::path::PathBuf;

use anyhow::Context;
use glance::slip::{SlipModel, TrainingAction, TrainingExample};

/// The action of the new example.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ActionArg {
    /// A slide: the value is f_slip, N.
    Slide,
    /// A push: the value is τ_slip, N·m.
    Push,
    /// A rotation: the value is τ_slip, N·m.
    Rotate,
}

/// Arguments of `glance slip add`.
#[derive(clap::Args, Debug)]
pub struct AddArgs {
    /// Model file to update (rewritten in place unless `--out` is given).
    #[arg(long)]
    pub model: PathBuf,
    /// Where to write the updated model.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The action that measured the value.
    #[arg(long, value_enum)]
    pub action: ActionArg,
    /// Feature values in the model's order, comma-separated (e.g. the hand's x in m).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub features: Vec<f64>,
    /// The measured f_slip (N) or τ_slip (N·m).
    #[arg(long, allow_hyphen_values = true)]
    pub value: f64,
    /// Optimise the hyperparameters again over all examples.
    #[arg(long)]
    pub refit: bool,
}

/// Runs `glance slip add`.
pub fn run(args: &AddArgs) -> anyhow::Result<()> {
    let mut model = SlipModel::load(&args.model)?;
    anyhow::ensure!(
        args.value.is_finite() && args.value > 0.0,
        "--value must be positive and finite"
    );
    let action = match args.action {
        ActionArg::Slide => TrainingAction::Slide,
        ActionArg::Push => TrainingAction::Push,
        ActionArg::Rotate => TrainingAction::Rotate,
    };
    let example = TrainingExample {
        action,
        features: args.features.clone(),
        value: args.value,
    };
    model
        .add_example(&example, args.refit)
        .with_context(|| format!("adding the example to {}", args.model.display()))?;
    let out = args.out.as_ref().unwrap_or(&args.model);
    model.save(out)?;
    let gp = if action.is_torsional() {
        &model.tau_slip
    } else {
        &model.f_slip
    };
    let p = gp.predict(&args.features);
    println!(
        "{} now has {} examples; at the new point: mean {:.4}, lower 2σ bound {:.4}; log marginal likelihood {:.3}; wrote {}",
        if action.is_torsional() {
            "tau_slip"
        } else {
            "f_slip"
        },
        gp.len(),
        p.mean,
        p.lower(model.confidence_k),
        gp.log_marginal_likelihood(),
        out.display()
    );
    Ok(())
}
