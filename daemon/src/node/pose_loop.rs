//! The robot pose loop: the newest camera frame in, one [`PoseEstimate`] out (paper C's
//! tracker at the camera rate). A frame that arrives while one is being processed replaces
//! the waiting one and is counted as skipped, so nothing queues up. The per-frame work is
//! [`PoseCore`]'s (no IPC), which `glanced --offline` runs on recordings.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use glance_ipc::{CameraIntrinsics, JointState, PoseEstimate, RgbdFrame, ServiceNames, qos};
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};

use super::Publication;
use super::config::PoseSection;
use super::health::InputCounter;
use super::pose_core::PoseCore;
use crate::model::ModelError;
use crate::rt::monotonic_ns;

/// Errors of the pose loop.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PoseLoopError {
    /// The robot description could not be loaded.
    #[error("pose tracker robot: {0}")]
    Model(#[from] ModelError),
    /// iceoryx2 failed.
    #[error("pose loop, {what}: {message}")]
    Ipc {
        /// What was being done.
        what: &'static str,
        /// The error.
        message: String,
    },
    /// The configured keypoint database could not be used.
    #[error("pose.keypoint_database: {0}")]
    Keypoints(#[from] crate::vvs::keypoints::DatabaseError),
    /// The configured camera guess is degenerate.
    #[error("pose.camera_eye and pose.camera_target coincide")]
    BadGuess,
}

/// Counts of one pose loop run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PoseLoopSummary {
    /// Frames processed.
    pub frames: u64,
    /// Frames skipped (replaced while waiting).
    pub skipped: u64,
    /// Frames on which the servoing converged.
    pub converged: u64,
    /// Frames rejected as unusable.
    pub bad_frames: u64,
    /// Times the estimate was reset to the guess.
    pub reinitialised: u64,
}

fn ipc_err(what: &'static str) -> impl Fn(String) -> PoseLoopError {
    move |message| PoseLoopError::Ipc { what, message }
}

/// Counters of the pose loop's inputs (of the process's health board).
#[derive(Debug, Clone, Default)]
pub struct PoseInputs {
    /// Joint states.
    pub joints: Arc<InputCounter>,
    /// Camera frames.
    pub frames: Arc<InputCounter>,
}

/// Runs the pose loop until `stop` is set. With `intrinsics` the tracker uses those (from
/// `[camera]`) instead of each frame's, and rejects frames of another size. Every input is
/// validated and counted on `inputs`.
pub fn run_pose_loop(
    names: ServiceNames,
    config: PoseSection,
    intrinsics: Option<CameraIntrinsics>,
    inputs: PoseInputs,
    stop: Arc<AtomicBool>,
) -> Result<PoseLoopSummary, PoseLoopError> {
    // The tracker may use what the 650 Hz loop leaves: on the default scheduler (no RT
    // privileges) a busy tracker thread otherwise takes CPU time the loop needs.
    if !crate::rt::lower_thread_priority(10) {
        tracing::debug!("pose tracker thread: nice 10 refused");
    }
    let mut core = PoseCore::new(&config, intrinsics, inputs)?;
    let node = NodeBuilder::new()
        .name(&NodeName::new("glanced-pose").map_err(|e| ipc_err("node name")(format!("{e:?}")))?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ipc_err("node")(format!("{e:?}")))?;
    let frames =
        qos::open_data_with::<ipc::Service, RgbdFrame>(&node, &names.rgbd(), qos::Qos::IMAGE)
            .map_err(|e| ipc_err("camera service")(format!("{e:?}")))?
            .subscriber_builder()
            .create()
            .map_err(|e| ipc_err("camera subscriber")(format!("{e:?}")))?;
    let joints = qos::open_data::<ipc::Service, JointState>(&node, &names.joints())
        .map_err(|e| ipc_err("joint state service")(format!("{e:?}")))?
        .subscriber_builder()
        .create()
        .map_err(|e| ipc_err("joint state subscriber")(format!("{e:?}")))?;
    let out = Publication::<ipc::Service, PoseEstimate>::open(&node, names.pose())
        .map_err(|e| ipc_err("pose service")(e.to_string()))?;
    let mut clock = monotonic_ns;
    while !stop.load(Ordering::Relaxed) {
        while let Ok(Some(s)) = joints.receive() {
            core.offer_joints(&s);
        }
        // The newest frame; older waiting ones are skipped.
        let mut newest = None;
        loop {
            match frames.receive() {
                Ok(Some(s)) => {
                    if newest.replace(s).is_some() {
                        core.skip_frame();
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("camera receive: {e:?}");
                    break;
                }
            }
        }
        let Some(frame) = newest else {
            std::thread::sleep(Duration::from_millis(2));
            continue;
        };
        let msg = core.process_frame(&frame, &mut clock);
        drop(frame);
        // Never publish what a consumer would have to reject.
        out.publish_valid(msg)
            .map_err(|e| ipc_err("publishing a pose")(e.to_string()))?;
    }
    let summary = core.summary();
    tracing::info!(
        frames = summary.frames,
        skipped = summary.skipped,
        converged = summary.converged,
        "pose loop stopped"
    );
    Ok(summary)
}
