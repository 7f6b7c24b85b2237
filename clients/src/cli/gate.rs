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

/// One judged hypothesis of [`gate_until_pass`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct GateStep {
    /// Hypothesis index.
    pub hypothesis: usize,
    /// p(success) at PLANNED (`None`: the planned grasp held nothing and was replanned).
    pub p_planned: Option<f64>,
    /// Threshold of the gate.
    pub threshold: f64,
    /// p(success) at EXECUTED (`None`: rejected before execution).
    pub p_executed: Option<f64>,
    /// Whether both guards passed.
    pub passed: bool,
    /// Whether the simulated task would succeed with the executed grasp (known only for
    /// executed grasps).
    pub would_succeed: Option<bool>,
}

impl GateStep {
    /// A one-line description without the task name.
    pub fn describe_plain(&self) -> String {
        self.describe_with("the task")
    }

    /// A one-line description.
    pub fn describe(&self, task: Task) -> String {
        self.describe_with(task.column())
    }

    fn describe_with(&self, task: &str) -> String {
        let i = self.hypothesis;
        let truth = |t: Option<bool>| match t {
            Some(true) => "would have succeeded",
            Some(false) => "would have failed",
            None => "?",
        };
        match (self.p_planned, self.p_executed) {
            (None, _) => format!(
                "#{i:<3} planned grasp holds nothing (fewer than two fingers in contact): replan"
            ),
            (Some(p), None) => format!(
                "#{i:<3} PLANNED  p = {p:.3} < {:.2}: rejected before execution",
                self.threshold
            ),
            (Some(p), Some(e)) if !self.passed => format!(
                "#{i:<3} PLANNED  p = {p:.3} accepted; EXECUTED p = {e:.3} < {:.2}: release and replan (simulation: {})",
                self.threshold,
                truth(self.would_succeed)
            ),
            (Some(p), Some(e)) => format!(
                "#{i:<3} PLANNED  p = {p:.3} accepted; EXECUTED p = {e:.3} accepted: lift and {} (simulation: {})",
                task,
                if self.would_succeed == Some(true) {
                    "success"
                } else {
                    "FAILED, the gate was wrong"
                }
            ),
        }
    }
}

/// Proposes grasp hypotheses for `object_name` until one passes both guards of `gate`
/// (PLANNED, then EXECUTED after a noisy execution in the simulator), calling `on_step` for
/// each; returns every step, the last one the grasp that passed.
pub fn gate_until_pass(
    gate: &mut GateClient,
    task: Task,
    object_name: &str,
    seed: u64,
    max_hypotheses: usize,
    first_timeout: Duration,
    mut on_step: impl FnMut(&GateStep),
) -> anyhow::Result<Vec<GateStep>> {
    let object = grasp_object(object_name).with_context(|| {
        format!(
            "unknown object '{object_name}' (known: {})",
            GRASP_OBJECTS.join(", ")
        )
    })?;
    let params = DatasetParams::default();
    let hand = &params.hand;
    let placed = TouchObject::new(object.shape().clone(), params.placement);
    let to_object = object_to_world(&placed).inverse();
    let manipulation = Manipulation::ALL[task_index(task)];
    let mut timeout = first_timeout;
    let mut steps = Vec::new();
    for i in 0..max_hypotheses {
        let mut rng = hypothesis_rng(seed, 0, i);
        let h = sample(&object, &params.sampler, &mut rng);
        let planned = plan(hand, &object, &placed, &h, &mut rng);
        let mut step = GateStep {
            hypothesis: i,
            p_planned: None,
            threshold: f64::NAN,
            p_executed: None,
            passed: false,
            would_succeed: None,
        };
        let fingers = planned.cells.iter().fold([false; 3], |mut f, c| {
            f[c.finger] = true;
            f
        });
        if fingers.iter().filter(|&&f| f).count() < 2 {
            on_step(&step);
            steps.push(step);
            continue;
        }
        let planned_hand = to_object * planned.hand_pose;
        let planned_values = features(&object, &hand.model, &planned_hand, &planned).values();
        let v = gate
            .ask(query(task, GateStage::PLANNED, i, &planned_values), timeout)
            .context("PLANNED query")?;
        timeout = Duration::from_secs(2);
        let (p_plan, ok) = verdict_p(&v)?;
        step.p_planned = Some(p_plan);
        step.threshold = v.threshold;
        if ok {
            let executed = execute(hand, &placed, &planned.hand_pose, &params.noise, &mut rng);
            let values = features(&object, &hand.model, &planned_hand, &executed).values();
            let v = gate
                .ask(query(task, GateStage::EXECUTED, i, &values), timeout)
                .context("EXECUTED query")?;
            let (p_exec, ok) = verdict_p(&v)?;
            let geom = geometric(
                &object,
                &hand.model,
                &planned_hand,
                planned.finger_angles,
                &params.labels,
            )[task_index(task)];
            let cs = contacts(&executed, &hand.model, &to_object);
            let stable = assess(
                &object,
                &cs,
                &(to_object * executed.hand_pose),
                manipulation,
                &params.stability,
            )
            .stable();
            step.p_executed = Some(p_exec);
            step.passed = ok;
            step.would_succeed = Some(geom && stable);
        }
        on_step(&step);
        let passed = step.passed;
        steps.push(step);
        if passed {
            return Ok(steps);
        }
    }
    anyhow::bail!("no hypothesis passed both guards within {max_hypotheses} tries")
}

/// Runs the demonstration.
pub fn run(prefix: &str, command: &GateCommand) -> anyhow::Result<()> {
    let GateCommand::Demo(a) = command;
    if grasp_object(&a.object).is_none() {
        anyhow::bail!(
            "unknown object '{}' (known: {})",
            a.object,
            GRASP_OBJECTS.join(", ")
        );
    }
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
    println!(
        "task {}, object {}: proposing grasps until one passes both guards",
        a.task.column(),
        a.object
    );
    let steps = gate_until_pass(
        &mut gate,
        a.task,
        &a.object,
        a.seed,
        a.max_hypotheses,
        first_timeout,
        |s| println!("  {}", s.describe(a.task)),
    )?;
    let judged = steps.iter().filter(|s| s.p_planned.is_some()).count();
    println!("{judged} hypotheses judged until both guards passed");
    Ok(())
}

fn task_index(t: Task) -> usize {
    match t {
        Task::HandOver => 0,
        Task::Pouring => 1,
        Task::DishWashing => 2,
    }
}
