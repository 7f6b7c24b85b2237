//! The `glance-gated` process: grasp hypotheses in, p(task succeeds) and accept / reject out,
//! over iceoryx2 request–response. The model is in [`crate::task::gate`]; this is the IPC
//! shell around a [`GateEngine`].
//!
//! One answer per query, always: a query that fails validation is answered `INVALID` (and
//! counted), one for a task the model lacks `NO_MODEL`; nothing is dropped silently.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use glance_ipc::{GateVerdict, GraspQuery, GraspVerdict, Header, ProcessKind, leaf, qos};
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};

use super::GlanceConfig;
use super::Publication;
use super::health::{HealthBoard, HealthThread};
use crate::rt::monotonic_ns;
use crate::task::features::Task;
use crate::task::gate::{GateEngine, GateError, GateModel};

/// Errors of the gate daemon.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GatedError {
    /// The model file could not be loaded.
    #[error("gate.model: {0}")]
    Model(#[from] GateError),
    /// No model configured.
    #[error(
        "no gate model: set gate.model or pass --model (train one with `glance experiment gate`)"
    )]
    NoModel,
    /// iceoryx2 failed.
    #[error("glance-gated, {what}: {message}")]
    Ipc {
        /// What was being done.
        what: &'static str,
        /// The error.
        message: String,
    },
}

/// Counts of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GatedSummary {
    /// Queries answered ACCEPTED or REJECTED.
    pub answered: u64,
    /// Of those, accepted.
    pub accepted: u64,
    /// Queries rejected by validation (answered INVALID).
    pub invalid: u64,
    /// Queries for a task the model lacks (answered NO_MODEL).
    pub no_model: u64,
    /// Answers that could not be sent (the client went away).
    pub send_failures: u64,
}

fn ipc_err(what: &'static str) -> impl Fn(String) -> GatedError {
    move |message| GatedError::Ipc { what, message }
}

/// Decides one query (no IPC): the verdict with probability and threshold.
pub fn decide(engine: &mut GateEngine, q: &GraspQuery, summary: &mut GatedSummary) -> GraspVerdict {
    let mut v = GraspVerdict {
        header: Header::default(),
        hypothesis: q.hypothesis,
        task: q.task,
        stage: q.stage,
        verdict: GateVerdict::INVALID,
        reserved: 0,
        p_success: f64::NAN,
        threshold: f64::NAN,
    };
    if let Err(e) = q.validate() {
        summary.invalid += 1;
        tracing::warn!(hypothesis = q.hypothesis, "rejected a grasp query: {e}");
        return v;
    }
    let Some(task) = Task::from_id(q.task) else {
        summary.invalid += 1;
        return v;
    };
    let executed = q.stage == glance_ipc::GateStage::EXECUTED;
    match engine.p_success(task, executed, &q.features) {
        Ok((p, threshold)) => {
            v.p_success = p;
            v.threshold = threshold;
            v.verdict = if p >= threshold {
                summary.accepted += 1;
                GateVerdict::ACCEPTED
            } else {
                GateVerdict::REJECTED
            };
            summary.answered += 1;
        }
        Err(GateError::NoTask(_)) => {
            summary.no_model += 1;
            v.verdict = GateVerdict::NO_MODEL;
        }
        Err(e) => {
            summary.invalid += 1;
            tracing::warn!(hypothesis = q.hypothesis, "cannot gate the query: {e}");
        }
    }
    v
}

/// Runs the gate daemon until `stop` is set.
pub fn run_gated(config: GlanceConfig, stop: Arc<AtomicBool>) -> Result<GatedSummary, GatedError> {
    let names = glance_ipc::ServiceNames::new(config.prefix());
    let path = config.gate.model.as_ref().ok_or(GatedError::NoModel)?;
    let mut model = GateModel::load(path)?;
    if let Some(t) = config.gate.threshold {
        model.set_threshold(t);
    }
    let tasks: Vec<&str> = model.tasks().map(|t| t.column()).collect();
    tracing::info!(model = %path.display(), ?tasks, "gate model loaded");
    let mut engine = GateEngine::new(model)?;
    super::daemon::quiet_iceoryx2_log();
    let node = NodeBuilder::new()
        .name(&NodeName::new("glance-gated").map_err(|e| ipc_err("node name")(format!("{e:?}")))?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ipc_err("node")(format!("{e:?}")))?;
    let server =
        qos::open_request_response::<ipc::Service, GraspQuery, GraspVerdict>(&node, &names.gate())
            .map_err(|e| ipc_err("gate service")(format!("{e:?}")))?
            .server_builder()
            .create()
            .map_err(|e| ipc_err("gate server")(format!("{e:?}")))?;
    // Every verdict is also published, for recorders and monitors.
    let verdicts = Publication::<ipc::Service, GraspVerdict>::open(&node, names.gate_verdicts())
        .map_err(|e| ipc_err("gate verdict service")(e.to_string()))?;

    let board = Arc::new(HealthBoard::new(ProcessKind::Gated, &[(leaf::GATE, 0)]));
    let queries = board.input(leaf::GATE);
    let _health =
        HealthThread::start(&names, board).map_err(|e| ipc_err("health thread")(e.to_string()))?;

    let idle = Duration::from_micros(config.gate.idle_poll_us);
    let mut summary = GatedSummary::default();
    let mut seq = 0u64;
    tracing::info!(prefix = %config.ipc.prefix, "gate daemon running");
    while !stop.load(Ordering::Relaxed) {
        let mut served = false;
        loop {
            let request = match server.receive() {
                Ok(Some(r)) => r,
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("gate server receive: {e:?}");
                    break;
                }
            };
            served = true;
            let q: &GraspQuery = request.payload();
            // `decide` answers an invalid query INVALID; the count is for health.
            queries.admit(q);
            let mut verdict = decide(&mut engine, q, &mut summary);
            let now = monotonic_ns();
            verdict.header = Header::new(seq, now, q.header.stamp_ns);
            seq += 1;
            if let Err(e) = request.send_copy(verdict) {
                summary.send_failures += 1;
                tracing::warn!("cannot answer hypothesis {}: {e:?}", q.hypothesis);
            }
            if let Err(e) = verdicts.publish_valid(verdict) {
                tracing::warn!("cannot publish verdict of hypothesis {}: {e}", q.hypothesis);
            }
        }
        if !served {
            std::thread::sleep(idle);
        }
    }
    Ok(summary)
}
