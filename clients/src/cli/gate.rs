//! `glance gate demo`: the double-guarded grasp loop of paper D, Fig. 7–8, against
//! `glance-gated`. Grasp hypotheses for one object are proposed by the simulator's
//! sampler; each is first judged as PLANNED (object and planned action features); an
//! accepted one is executed (with pose noise) and judged again as EXECUTED (final hand
//! configuration and tactile features too); the loop ends at the first hypothesis that
//! passes both guards, which is then checked against the simulated manipulation.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use glance::task::features::Task;
use glance_ipc::{GRASP_FEATURES, GateStage, GateVerdict, GraspQuery};
use glance_sim::grasp::dataset::{DatasetParams, hypothesis_rng};
use glance_sim::grasp::execute::{execute, object_to_world, plan};
use glance_sim::grasp::features::features;
use glance_sim::grasp::labels::geometric;
use glance_sim::grasp::objects::{GRASP_OBJECTS, grasp_object};
use glance_sim::grasp::sampler::sample;
use glance_sim::grasp::stability::{Manipulation, assess, contacts};
use glance_sim::touch::objects::TouchObject;

use super::procs::{ChildGuard, sibling};
use crate::{GateClient, Glance};

/// `glance gate …`.
#[derive(clap::Subcommand, Debug)]
pub enum GateCommand {
    /// Propose grasps for one object and task until one passes both guards.
    Demo(DemoArgs),
}

/// `glance gate demo`.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// The task.
    #[arg(long, value_enum, default_value = "pouring")]
    pub task: Task,
    /// The object (detergent, water, wine, mug-1 … mug-4).
    #[arg(long, default_value = "detergent")]
    pub object: String,
    /// Start glance-gated with this model (from `glance experiment gate`) instead of
    /// using one already running.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Acceptance threshold on p(success) for the glance-gated this command starts
    /// (default: the model's, 0.5 — the networks are trained on balanced data, so a
    /// cautious user raises it).
    #[arg(long, requires = "model")]
    pub threshold: Option<f64>,
    /// Give up after this many hypotheses.
    #[arg(long, default_value_t = 60)]
    pub max_hypotheses: usize,
    /// Seed of the hypotheses.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
}

fn query(task: Task, stage: u32, hypothesis: usize, values: &[f64]) -> GraspQuery {
    let mut q = GraspQuery {
        hypothesis: hypothesis as u64,
        task: task.id(),
        stage,
        ..GraspQuery::default()
    };
    q.features[..GRASP_FEATURES].copy_from_slice(&values[..GRASP_FEATURES]);
    q
}

fn verdict_p(v: &glance_ipc::GraspVerdict) -> anyhow::Result<(f64, bool)> {
    match v.verdict {
        GateVerdict::ACCEPTED => Ok((v.p_success, true)),
        GateVerdict::REJECTED => Ok((v.p_success, false)),
        GateVerdict::NO_MODEL => anyhow::bail!("the gate's model has no network for this task"),
        _ => anyhow::bail!("the gate rejected the query as invalid"),
    }
}

/// Runs the demonstration.
pub fn run(prefix: &str, command: &GateCommand) -> anyhow::Result<()> {
    let GateCommand::Demo(a) = command;
    let object = grasp_object(&a.object).with_context(|| {
        format!(
            "unknown object '{}' (known: {})",
            a.object,
            GRASP_OBJECTS.join(", ")
        )
    })?;
    let _gated = match &a.model {
        Some(m) => {
            let exe = sibling("glance-gated")?;
            let mut args = vec![
                "--model".to_string(),
                m.display().to_string(),
                "--prefix".into(),
                prefix.to_string(),
            ];
            if let Some(t) = a.threshold {
                args.extend(["--threshold".to_string(), t.to_string()]);
            }
            Some(ChildGuard::spawn("glance-gated", &exe, &args, false)?)
        }
        None => None,
    };
    let glance = Glance::attach(prefix)?;
    let mut gate = GateClient::open(&glance)?;
    // The first answer may wait for a freshly started gate to load its model.
    let first_timeout = Duration::from_secs(if a.model.is_some() { 20 } else { 2 });
    let params = DatasetParams::default();
    let hand = &params.hand;
    let placed = TouchObject::new(object.shape().clone(), params.placement);
    let to_object = object_to_world(&placed).inverse();
    let manipulation = Manipulation::ALL[task_index(a.task)];
    println!(
        "task {}, object {}: proposing grasps until one passes both guards",
        a.task.column(),
        a.object
    );
    let mut timeout = first_timeout;
    let mut judged = 0usize;
    for i in 0..a.max_hypotheses {
        let mut rng = hypothesis_rng(a.seed, 0, i);
        let h = sample(&object, &params.sampler, &mut rng);
        let planned = plan(hand, &object, &placed, &h, &mut rng);
        let fingers = planned.cells.iter().fold([false; 3], |mut f, c| {
            f[c.finger] = true;
            f
        });
        if fingers.iter().filter(|&&f| f).count() < 2 {
            println!(
                "  #{i:<3} planned grasp holds nothing (fewer than two fingers in contact): replan"
            );
            continue;
        }
        let planned_hand = to_object * planned.hand_pose;
        let planned_values = features(&object, &hand.model, &planned_hand, &planned).values();
        let v = gate
            .ask(
                query(a.task, GateStage::PLANNED, i, &planned_values),
                timeout,
            )
            .context("PLANNED query")?;
        timeout = Duration::from_secs(2);
        let (p_plan, ok) = verdict_p(&v)?;
        if !ok {
            println!(
                "  #{i:<3} PLANNED  p = {p_plan:.3} < {:.2}: rejected before execution",
                v.threshold
            );
            judged += 1;
            continue;
        }
        let executed = execute(hand, &placed, &planned.hand_pose, &params.noise, &mut rng);
        let values = features(&object, &hand.model, &planned_hand, &executed).values();
        let v = gate
            .ask(query(a.task, GateStage::EXECUTED, i, &values), timeout)
            .context("EXECUTED query")?;
        let (p_exec, ok) = verdict_p(&v)?;
        let geom = geometric(
            &object,
            &hand.model,
            &planned_hand,
            planned.finger_angles,
            &params.labels,
        )[task_index(a.task)];
        let cs = contacts(&executed, &hand.model, &to_object);
        let stable = assess(
            &object,
            &cs,
            &(to_object * executed.hand_pose),
            manipulation,
            &params.stability,
        )
        .stable();
        let truth = geom && stable;
        judged += 1;
        if !ok {
            println!(
                "  #{i:<3} PLANNED  p = {p_plan:.3} accepted; EXECUTED p = {p_exec:.3} < {:.2}: release and replan (simulation: {})",
                v.threshold,
                if truth {
                    "would have succeeded"
                } else {
                    "would have failed"
                }
            );
            continue;
        }
        println!(
            "  #{i:<3} PLANNED  p = {p_plan:.3} accepted; EXECUTED p = {p_exec:.3} accepted: lift and {}",
            a.task.column()
        );
        println!(
            "  simulated {}: {}",
            a.task.column(),
            if truth {
                "success"
            } else {
                "FAILED (the gate was wrong)"
            }
        );
        println!("{} hypotheses judged until both guards passed", judged);
        return Ok(());
    }
    anyhow::bail!(
        "no hypothesis passed both guards within {} tries",
        a.max_hypotheses
    )
}

fn task_index(t: Task) -> usize {
    match t {
        Task::HandOver => 0,
        Task::Pouring => 1,
        Task::DishWashing => 2,
    }
}
