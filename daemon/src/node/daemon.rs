//! `glanced`: builds the slip loop from a configuration and runs it until SIGINT/SIGTERM.

use std::path::Path;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use glance_ipc::{InputFlags, LoopStatistics, ProcessKind, ServiceNames, leaf};
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};

use super::config::IntrinsicsSource;
use super::health::{HealthBoard, HealthThread};
use super::pose_loop::{PoseInputs, run_pose_loop};
use super::{GlancedConfig, SlipLoop, SlipLoopError, SlipLoopSettings, signals};
use crate::rt::{FixedRate, LoopRecorder, LoopSummary, RtRequest, apply_rt, monotonic_ns};
use crate::slip::{ModelError, SlipModel, SlipMonitor};

/// Errors starting or running the daemon.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DaemonError {
    /// The slip model could not be loaded.
    #[error("slip model: {0}")]
    Model(#[from] ModelError),
    /// The iceoryx2 node could not be created.
    #[error("iceoryx2 node: {0}")]
    Node(String),
    /// The slip loop failed.
    #[error(transparent)]
    Loop(#[from] SlipLoopError),
    /// The pose loop failed.
    #[error(transparent)]
    Pose(#[from] super::pose_loop::PoseLoopError),
}

/// Options of one daemon run beyond the configuration file.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Stop after this many seconds (benchmarks, tests); run until a signal when `None`.
    pub duration_s: Option<f64>,
    /// Skip the real-time set-up entirely.
    pub no_rt: bool,
    /// Override of the model path.
    pub model: Option<PathBuf>,
}

/// iceoryx2 logs to stdout on its own; keep it to errors unless `IOX2_LOG_LEVEL` says otherwise.
pub fn quiet_iceoryx2_log() {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
}

/// Runs the slip loop until a stop is requested; returns its final statistics.
pub fn run(config: &GlancedConfig, options: &RunOptions) -> Result<LoopStatistics, DaemonError> {
    signals::install();
    quiet_iceoryx2_log();
    let monitor = load_monitor(config, options.model.as_deref())?;
    let name = NodeName::new("glanced").map_err(|e| DaemonError::Node(format!("{e:?}")))?;
    let node = NodeBuilder::new()
        .name(&name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| DaemonError::Node(format!("{e:?}")))?;
    let settings = slip_settings(config);
    let period_ns = settings.period_ns;
    let rt = if options.no_rt {
        apply_rt(&RtRequest {
            priority: None,
            cpu: None,
            lock_memory: false,
        })
    } else {
        apply_rt(&config.rt_request())
    };
    tracing::info!(prefix = %config.prefix(), rate_hz = config.slip.rate_hz, "real-time set-up: {}", rt.summary());
    let recorder = LoopRecorder::new(period_ns, rt.grant, rt.cpu);
    let names = ServiceNames::new(config.prefix());
    let board = Arc::new(HealthBoard::new(
        ProcessKind::Glanced,
        &[
            (leaf::WRENCH, 0),
            (leaf::GRASP, 0),
            // The pose tracker uses the newest frame and the joint states near it.
            (leaf::JOINTS, InputFlags::LATEST_ONLY),
            (leaf::RGBD, InputFlags::LATEST_ONLY),
        ],
    ));
    let mut slip_loop = SlipLoop::new(&node, settings, monitor, recorder)?
        .with_health(board.input(leaf::WRENCH), board.input(leaf::GRASP));
    let _health = HealthThread::start(&names, board.clone())
        .map_err(|e| DaemonError::Node(format!("health thread: {e}")))?;
    // The pose tracker runs beside the slip loop in its own thread (and iceoryx2 node), so a
    // slow frame never delays a slip tick.
    let pose_stop = Arc::new(AtomicBool::new(false));
    let pose_thread = if config.pose.enabled {
        let (names, cfg, stop) = (names.clone(), config.pose.clone(), pose_stop.clone());
        let inputs = PoseInputs {
            joints: board.input(leaf::JOINTS),
            frames: board.input(leaf::RGBD),
        };
        let intrinsics = pose_intrinsics(config);
        Some(
            std::thread::Builder::new()
                .name("glanced-pose".into())
                .spawn(move || run_pose_loop(names, cfg, intrinsics, inputs, stop))
                .map_err(|e| DaemonError::Node(format!("pose thread: {e}")))?,
        )
    } else {
        None
    };
    let mut timer = FixedRate::new(period_ns);
    let stop_at = options
        .duration_s
        .map(|s| monotonic_ns() + (s * 1e9) as u64);
    tracing::info!("slip loop running");
    while !signals::stop_requested() {
        let Some(tick) = timer.wait() else { continue };
        slip_loop.tick(&tick)?;
        if stop_at.is_some_and(|t| tick.woke_ns >= t) {
            break;
        }
        // The pose thread runs until told to stop: ended early, it failed (a bad URDF or
        // keypoint database at start-up, an IPC error); stop and report it now, not at exit.
        if pose_thread.as_ref().is_some_and(|t| t.is_finished()) {
            tracing::error!("the pose tracker stopped: shutting down");
            break;
        }
    }
    let stats = slip_loop.statistics();
    tracing::info!("slip loop stopped: {}", LoopSummary::of(&stats));
    pose_stop.store(true, Ordering::Relaxed);

    if let Some(t) = pose_thread {
        match t.join() {
            Ok(r) => {
                r?;
            }
            Err(_) => return Err(DaemonError::Node("the pose thread panicked".into())),
        }
    }
    Ok(stats)
}

/// The slip monitor of `config` (or of the model file `model`, which takes precedence);
/// `None` without a model.
pub fn load_monitor(
    config: &GlancedConfig,
    model: Option<&Path>,
) -> Result<Option<SlipMonitor>, DaemonError> {
    let model_path = model
        .map(Path::to_path_buf)
        .or_else(|| config.slip.model.clone());
    Ok(match &model_path {
        Some(p) => {
            let model = SlipModel::load(p)?;
            tracing::info!(
                path = %p.display(),
                f_examples = model.f_slip.len(),
                tau_examples = model.tau_slip.len(),
                "slip model loaded"
            );
            Some(SlipMonitor::new(model, config.mount()))
        }
        None => {
            tracing::warn!("no slip model configured: every slip state carries NO_MODEL");
            None
        }
    })
}

/// The slip loop's settings from `config`.
pub fn slip_settings(config: &GlancedConfig) -> SlipLoopSettings {
    let period_ns = (1e9 / config.slip.rate_hz).round() as u64;
    SlipLoopSettings {
        names: ServiceNames::new(config.prefix()),
        period_ns,
        stale_after_ns: (config.slip.stale_periods * period_ns as f64) as u64,
        grasp_timeout_ns: (config.slip.grasp_timeout_ms * 1e6) as u64,
        limits: config.wrench_limits(),
        stats_interval_ns: 1_000_000_000,
        tare_on_grasp: config.slip.tare_on_grasp,
    }
}

/// The intrinsics the pose tracker uses in place of each frame's: `[camera]`'s with
/// `pose.intrinsics = "camera"`, none with `"frame"`.
pub fn pose_intrinsics(
    config: &super::config::GlanceConfig,
) -> Option<glance_ipc::CameraIntrinsics> {
    (config.pose.intrinsics == IntrinsicsSource::Camera).then(|| config.camera.intrinsics())
}
