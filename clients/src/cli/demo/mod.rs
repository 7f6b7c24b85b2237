//! `glance demo`: every process on the embedded robot, objects and simulator, one scripted
//! scenario through all four capabilities, a recording and a report, and nothing left behind.
//!
//! 1. `glanced --pose` tracks the simulated arm in the simulated Kinect's frames for the
//!    whole run (checked against the simulator's true camera pose);
//! 2. the tactile hand explores an object for `glance-touchd` until its category is clear
//!    (the best category stays the same and leads the next by a margin) or the touches run out;
//! 3. grasp hypotheses for a bottle are gated by `glance-gated` until one passes both guards
//!    (PLANNED, then EXECUTED after a noisy execution);
//! 4. one run of the lift-and-pour scenario while the slip margin is watched.
//!
//! Everything published goes to `demo.mcap` (camera frames only with `--record-camera`, as
//! they make up 99 % of the bytes); `report.md`, `demo.png` and `summary.json` go beside it.

mod pose_watch;
mod references;
pub(crate) mod report;
mod slip_watch;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use glance::gp::FitOptions;
use glance::task::features::Task;
use glance_sim::campaign::Campaign;
use glance_sim::scenario::MANIPULATE_DURATION_S;
use glance_sim::touch::objects::{PAPER_OBJECTS, paper_object};
use glance_sim::touch::world::{SceneLayout, TouchWorld};
use iceoryx2::prelude::{CallbackProgression, Config, Service, ipc};

use super::gate::{GateStep, gate_until_pass};
use super::procs::{ChildGuard, sibling};
use super::record::{RecordArgs, RecordSummary, record};
use super::slip_train::{TauAction, train};
use super::touch_session::TouchSession;
use crate::{GateClient, Glance};

pub use pose_watch::PoseSample;
pub use slip_watch::SlipSummary;

/// The task-gating model `glance experiment gate` trained (docs/gate), carried in the binary
/// so that the demo needs no files.
pub(crate) const GATE_MODEL: &str = include_str!("../../../../docs/gate/gate-model.json");

/// Arguments of `glance demo`.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// Output folder: demo.mcap, report.md, demo.png, summary.json, the models.
    #[arg(long, default_value = "glance-demo")]
    pub out: PathBuf,
    /// Length of the watched lift-and-pour run, s (default: one run of the scenario).
    #[arg(long, default_value_t = MANIPULATE_DURATION_S)]
    pub duration: f64,
    /// Use this slip model instead of training one first.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The object the hand explores by touch (one of paper A's ten).
    #[arg(long, default_value = "cyl-1")]
    pub touch_object: String,
    /// Most touches before the category must be clear.
    #[arg(long, default_value_t = 8)]
    pub touches: usize,
    /// The object whose grasps are gated.
    #[arg(long, default_value = "detergent")]
    pub grasp_object: String,
    /// The task the grasp must serve.
    #[arg(long, value_enum, default_value = "pouring")]
    pub task: Task,
    /// Also record the raw camera frames (about 10 MB/s).
    #[arg(long)]
    pub record_camera: bool,
    /// Short run for tests: 3 touches at most.
    #[arg(long)]
    pub short: bool,
    /// Print a line every half second instead of redrawing one status line.
    #[arg(long)]
    pub plain: bool,
}

/// What the touch phase observed.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct TouchSummary {
    /// The object.
    pub object: String,
    /// Its true category.
    pub true_category: String,
    /// Touches made.
    pub touches: usize,
    /// Best category after each update (index 0: the first view).
    pub best: Vec<String>,
    /// Largest posterior variance after each update.
    pub max_variance: Vec<f64>,
    /// The category when the exploration stopped.
    pub category: Option<String>,
    /// Whether it was clear (stable and leading) when the exploration stopped.
    pub clear: bool,
}

/// What the gating phase observed.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct GateSummary {
    /// The object.
    pub object: String,
    /// The task.
    pub task: String,
    /// Every hypothesis judged.
    pub steps: Vec<GateStep>,
    /// Whether one passed both guards.
    pub passed: bool,
}

/// What the pose check observed.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct PoseSummary {
    /// Estimates received.
    pub estimates: usize,
    /// Converged ones.
    pub converged: usize,
    /// Median position error of converged estimates, mm.
    pub median_error_mm: f64,
    /// Median orientation error of converged estimates, degrees.
    pub median_error_deg: f64,
    /// Every estimate.
    #[serde(skip)]
    pub samples: Vec<PoseSample>,
}

/// What the demo observed.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct DemoSummary {
    /// Service prefix the demo ran under.
    pub prefix: String,
    /// The lift-and-pour run (its fields at the top level of `summary.json`).
    #[serde(flatten)]
    pub slip: SlipSummary,
    /// The pose check.
    pub pose: PoseSummary,
    /// The touch phase.
    pub touch: TouchSummary,
    /// The gating phase.
    pub gate: GateSummary,
    /// The recording.
    pub recording: Option<RecordSummary>,
    /// Seconds the demo took.
    pub seconds: f64,
    /// Services of this prefix still present after shutdown.
    pub leftover_services: usize,
}

/// Services whose name starts with `prefix/`.
pub fn services_with_prefix(prefix: &str) -> anyhow::Result<Vec<String>> {
    glance::node::daemon::quiet_iceoryx2_log();
    let mut found = Vec::new();
    let want = format!("{prefix}/");
    ipc::Service::list(Config::global_config(), |s| {
        let name = s.static_details.name().to_string();
        if name.starts_with(&want) {
            found.push(name);
        }
        CallbackProgression::Continue
    })
    .map_err(|e| anyhow::anyhow!("listing iceoryx2 services: {e:?}"))?;
    Ok(found)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A child of the demo. Its warnings (a stale stream on a loaded machine, a lost track) are
/// counted in the summary; on the terminal they would bury the progress lines, so the
/// children log errors only unless `RUST_LOG` says otherwise.
fn spawn(name: &str, args: Vec<String>, capture: bool) -> anyhow::Result<ChildGuard> {
    ChildGuard::spawn_logging(name, &sibling(name)?, &args, capture, "error")
}

/// The category is clear when the best one is the same after two updates in a row and leads
/// the next by at least this much (scores are similarities in [0, 1]).
const CLEAR_MARGIN: f64 = 0.05;

fn touch_phase(
    glance: &Glance,
    prefix: &str,
    args: &DemoArgs,
    categories: &[String],
    touchd: &mut Option<ChildGuard>,
) -> anyhow::Result<TouchSummary> {
    let shape = paper_object(&args.touch_object).with_context(|| {
        format!(
            "unknown --touch-object {:?}; the paper's objects are {PAPER_OBJECTS:?}",
            args.touch_object
        )
    })?;
    let mut summary = TouchSummary {
        object: args.touch_object.clone(),
        true_category: references::category_name(shape.category()).into(),
        ..Default::default()
    };
    let world = TouchWorld::new(shape, SceneLayout::default(), 1);
    let mut session = TouchSession::start(glance, prefix, world, Duration::from_secs(120), touchd)?;
    let max_touches = if args.short {
        args.touches.min(3)
    } else {
        args.touches
    };
    let name_of = |i: u32| categories.get(i as usize).cloned().unwrap_or("?".into());
    let record = |session: &TouchSession, summary: &mut TouchSummary| -> (String, f64) {
        let Some(s) = session.shape else {
            return ("?".into(), 0.0);
        };
        let mut scores: Vec<f64> = s.category_scores[..(s.n_categories as usize).min(8)].to_vec();
        scores.sort_by(|a, b| b.total_cmp(a));
        let lead = scores.first().copied().unwrap_or(0.0) - scores.get(1).copied().unwrap_or(0.0);
        let best = name_of(s.best_category);
        summary.best.push(best.clone());
        summary.max_variance.push(s.max_variance);
        (best, lead)
    };
    let (mut best, mut lead) = record(&session, &mut summary);
    eprintln!(
        "  first view: best category {best} (lead {lead:.2}), max variance {:.4}",
        summary.max_variance.last().copied().unwrap_or(f64::NAN)
    );
    for t in 1..=max_touches {
        let step = session.touch(touchd)?;
        let previous = best.clone();
        (best, lead) = record(&session, &mut summary);
        summary.touches = t;
        eprintln!(
            "  touch {t}: {} cells at {:.0}°, {:.3} m; best category {best} (lead {lead:.2}), max variance {:.4}",
            step.cells,
            step.action.angle.to_degrees(),
            step.action.height,
            summary.max_variance.last().copied().unwrap_or(f64::NAN)
        );
        if best == previous && lead >= CLEAR_MARGIN {
            summary.clear = true;
            break;
        }
    }
    summary.category = Some(best);
    Ok(summary)
}

/// `given`, or a slip model trained from the simulator's slides and pushes, saved in `out`.
pub fn slip_model(out: &Path, given: Option<&Path>) -> anyhow::Result<PathBuf> {
    if let Some(m) = given {
        return Ok(m.to_path_buf());
    }
    eprintln!("  training a slip model from simulated slides and pushes …");
    let runs = Campaign {
        tests: 0,
        ..Campaign::default()
    }
    .run();
    let model = train(&runs, TauAction::Push, &FitOptions::default())?;
    let path = out.join("slip-model.toml");
    model.save(&path)?;
    Ok(path)
}

/// Runs `glance demo`.
pub fn run(_prefix: &str, args: &DemoArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.duration > 0.5, "--duration must be more than 0.5 s");
    let started = Instant::now();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    // A private prefix, so the demo never meets another glance instance on this machine.
    let prefix = format!("glance-demo-{}", std::process::id());
    eprintln!("[1/6] models");
    let slip_model = slip_model(&args.out, args.model.as_deref())?;
    let gate_model = args.out.join("gate-model.json");
    std::fs::write(&gate_model, GATE_MODEL)
        .with_context(|| format!("writing {}", gate_model.display()))?;
    eprintln!("  touch references: paper A's ten objects, fully observed …");
    let refs_path = args.out.join("touch-references.json");
    let refs = references::build(&refs_path)?;

    eprintln!(
        "[2/6] starting glanced (slip loop, pose tracker), glance-touchd, glance-gated, glance-sim"
    );
    let p = |s: &str| s.to_string();
    let mut daemon = spawn(
        "glanced",
        vec![
            p("--prefix"),
            prefix.clone(),
            p("--model"),
            slip_model.display().to_string(),
            p("--pose"),
        ],
        false,
    )?;
    let mut touchd = Some(spawn(
        "glance-touchd",
        vec![
            p("--prefix"),
            prefix.clone(),
            p("--references"),
            refs_path.display().to_string(),
        ],
        false,
    )?);
    let mut gated = spawn(
        "glance-gated",
        vec![
            p("--prefix"),
            prefix.clone(),
            p("--model"),
            gate_model.display().to_string(),
        ],
        false,
    )?;
    let glance = Glance::attach(&prefix)?;
    let mut slip = glance.slip()?;
    let wait = Instant::now();
    while slip.next(Duration::from_millis(200))?.is_none() {
        if daemon.has_exited() || wait.elapsed() > Duration::from_secs(15) {
            bail!("glanced did not start (see its messages above)");
        }
    }
    // Record everything from before the simulator's first sample.
    let stop_recording = Arc::new(AtomicBool::new(false));
    let recorder = {
        let services = glance::recording::Stream::ALL
            .iter()
            .filter(|s| args.record_camera || **s != glance::recording::Stream::Rgbd)
            .map(|s| s.name().to_string())
            .collect();
        let rec_args = RecordArgs {
            file: args.out.join("demo.mcap"),
            services,
            duration: None,
            summary: None,
            quiet: true,
            priority: 10,
        };
        let (prefix, stop) = (prefix.clone(), Arc::clone(&stop_recording));
        std::thread::spawn(move || record(&prefix, &rec_args, || stop.load(Ordering::Relaxed)))
    };
    let mut simulator = spawn(
        "glance-sim",
        vec![p("--prefix"), prefix.clone(), p("--camera")],
        true,
    )?;
    let (tx, events) = mpsc::channel();
    let stdout = simulator
        .child_mut()
        .stdout
        .take()
        .context("simulator stdout")?;
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line) {
                let _ = tx.send(v);
            }
        }
    });
    let stop_pose = Arc::new(AtomicBool::new(false));
    let pose_thread = {
        let (prefix, stop) = (prefix.clone(), Arc::clone(&stop_pose));
        std::thread::spawn(move || pose_watch::watch(&prefix, stop))
    };

    let mut summary = DemoSummary {
        prefix: prefix.clone(),
        ..Default::default()
    };
    eprintln!(
        "[3/6] touch: exploring {} until its category is clear (at most {} touches)",
        args.touch_object,
        if args.short {
            args.touches.min(3)
        } else {
            args.touches
        }
    );
    summary.touch = touch_phase(&glance, &prefix, args, &refs.categories, &mut touchd)?;
    eprintln!(
        "  → {} after {} touches ({}; truly a {})",
        summary.touch.category.as_deref().unwrap_or("?"),
        summary.touch.touches,
        if summary.touch.clear {
            "clear"
        } else {
            "not clear yet"
        },
        summary.touch.true_category
    );

    eprintln!(
        "[4/6] gate: grasps of the {} for {} until one passes both guards",
        args.grasp_object,
        args.task.column()
    );
    let mut gate = GateClient::open(&glance)?;
    let steps = gate_until_pass(
        &mut gate,
        args.task,
        &args.grasp_object,
        7,
        60,
        Duration::from_secs(30),
        |s| eprintln!("  {}", s.describe(args.task)),
    );
    summary.gate = GateSummary {
        object: args.grasp_object.clone(),
        task: args.task.column().to_string(),
        passed: steps.is_ok(),
        steps: steps.unwrap_or_default(),
    };

    eprintln!("[5/6] lift and pour, slip margin watched (one scenario run)");
    let slip_summary = slip_watch::watch(&mut slip, &events, args.duration, args.plain, || {
        !simulator.has_exited()
    })?;

    eprintln!("[6/6] stopping everything");
    stop_pose.store(true, Ordering::Relaxed);
    stop_recording.store(true, Ordering::Relaxed);
    let pose = pose_thread
        .join()
        .map_err(|_| anyhow::anyhow!("the pose watch panicked"))??;
    summary.recording = Some(
        recorder
            .join()
            .map_err(|_| anyhow::anyhow!("the recorder panicked"))??,
    );
    simulator.stop(Duration::from_secs(2));
    if let Some(t) = touchd.as_mut() {
        t.stop(Duration::from_secs(3));
    }
    gated.stop(Duration::from_secs(3));
    daemon.stop(Duration::from_secs(3));
    drop(slip);
    drop(gate);
    drop(glance);

    let converged: Vec<&PoseSample> = pose.iter().filter(|s| s.converged).collect();
    summary.pose = PoseSummary {
        estimates: pose.len(),
        converged: converged.len(),
        median_error_mm: median(converged.iter().map(|s| s.error_mm).collect()),
        median_error_deg: median(converged.iter().map(|s| s.error_deg).collect()),
        samples: pose,
    };
    summary.slip = slip_summary;
    summary.leftover_services = services_with_prefix(&prefix)?.len();
    summary.seconds = started.elapsed().as_secs_f64();
    std::fs::write(
        args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    report::write(&args.out, &summary)?;
    report::print(&args.out, &summary);
    if summary.leftover_services > 0 {
        bail!("shared-memory services of {prefix} were left behind");
    }
    if !summary.gate.passed {
        bail!("no grasp passed both guards");
    }
    Ok(())
}
