//! The robot pose loop: the newest camera frame in, one [`PoseEstimate`] out (paper C's
//! tracker at the camera rate). A frame that arrives while one is being processed replaces
//! the waiting one and is counted as skipped, so nothing queues up. Joint angles come from the
//! joint state nearest in time to the frame.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use glam::{DAffine3, DVec3};
use glance_ipc::{
    CameraIntrinsics, Header, JointState, MAX_JOINTS, Pose, PoseEstimate, PoseStatus, RgbdFrame,
    ServiceNames, qos,
};
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};

use super::Publication;
use super::config::PoseSection;
use super::health::InputCounter;
use crate::model::{ModelError, RobotModel, embedded_robot, load_urdf};
use crate::render::{PinholeCamera, RenderScene, look_at};
use crate::rt::monotonic_ns;
use crate::vvs::{ServoParams, Tracker, TrackerInput};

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

/// Joint states kept for matching frames by time: at 650 Hz, about 400 ms.
const JOINT_HISTORY: usize = 256;

fn ipc_err(what: &'static str) -> impl Fn(String) -> PoseLoopError {
    move |message| PoseLoopError::Ipc { what, message }
}

fn to_pose(camera_from_base: &DAffine3) -> Pose {
    let (_, r, p) = camera_from_base.inverse().to_scale_rotation_translation();
    Pose {
        position: p.to_array(),
        orientation: [r.x, r.y, r.z, r.w],
    }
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
    let robot: RobotModel = match &config.urdf {
        Some(p) => load_urdf(p, &config.package_path)?,
        None => embedded_robot(),
    };
    let mut scene = RenderScene::from_robot(&robot);
    if config.simplify_mm > 0.0 {
        scene = scene.simplified(config.simplify_mm as f32 * 1e-3).0;
    }
    let guess = look_at(
        DVec3::from_array(config.camera_eye),
        DVec3::from_array(config.camera_target),
    )
    .ok_or(PoseLoopError::BadGuess)?;
    let params = ServoParams {
        max_iterations: config.max_iterations,
        surface_points: if config.use_depth { 400 } else { 0 },
        estimate_joints: config.estimate_joints,
        ..ServoParams::default()
    };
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
    let dof = robot.dof();
    let home = robot.home();
    let mut history = std::collections::VecDeque::with_capacity(JOINT_HISTORY);
    let mut q = vec![0.0; dof];
    let mut tracker: Option<Tracker> = None;
    let mut pose = guess;
    let mut misses = 0u32;
    let mut summary = PoseLoopSummary::default();
    let mut seq = 0u64;
    let mut size_warned = false;
    tracing::info!(robot = %robot.name, dof, "pose loop running");
    while !stop.load(Ordering::Relaxed) {
        // Joint states: keep the recent ones, stamped.
        while let Ok(Some(s)) = joints.receive() {
            let j = *s;
            let n = j.n as usize;
            if !inputs.joints.admit(&j) {
                continue;
            }
            if n != dof {
                // Another robot's joint states: valid, but not for this model.
                inputs.joints.reject_admitted();
                continue;
            }
            if history.len() == JOINT_HISTORY {
                history.pop_front();
            }
            let mut p = [0.0; MAX_JOINTS];
            p[..n].copy_from_slice(&j.position[..n]);
            history.push_back((j.header.source_stamp_ns, p));
        }
        // The newest frame; older waiting ones are skipped.
        let mut newest = None;
        loop {
            match frames.receive() {
                Ok(Some(s)) => {
                    if newest.replace(s).is_some() {
                        summary.skipped += 1;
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
        let t0 = monotonic_ns();
        let f: &RgbdFrame = &frame;
        let k = f.intrinsics;
        let mut status = 0u32;
        let size_matches = intrinsics.is_none_or(|c| (c.width, c.height) == (k.width, k.height));
        if !size_matches && !size_warned {
            size_warned = true;
            tracing::warn!(
                frame = ?(k.width, k.height),
                "frames are not the size of [camera]: rejected (pose.intrinsics = \"camera\")"
            );
        }
        let valid = inputs.frames.admit(f);
        if valid && !size_matches {
            inputs.frames.reject_admitted();
        }
        let usable = valid && size_matches;
        let camera = PinholeCamera::from_intrinsics(intrinsics.as_ref().unwrap_or(&k));
        let mut estimate = None;
        if usable && camera.validate().is_ok() {
            let t = match &mut tracker {
                Some(t) if *t.camera() == camera => t,
                _ => tracker.insert(Tracker::new(robot.clone(), scene.clone(), camera, params)),
            };
            let n = (k.width * k.height) as usize;
            // Joints nearest in time to the frame.
            match history
                .iter()
                .min_by_key(|(s, _)| s.abs_diff(f.header.source_stamp_ns))
            {
                Some((_, p)) => q.copy_from_slice(&p[..dof]),
                None => {
                    q.copy_from_slice(&home);
                    status |= PoseStatus::NO_JOINTS;
                }
            }
            let input = TrackerInput {
                rgb: &f.rgb[..3 * n],
                depth: &f.depth[..n],
                depth_scale: f.depth_scale as f32,
            };
            if t.set_image(input).is_ok() {
                estimate = t.estimate(pose, &q).ok();
            }
        }
        let frame_seq = f.header.seq;
        let source = f.header.source_stamp_ns;
        drop(frame);
        let mut msg = PoseEstimate {
            frame_seq,
            camera_in_base: to_pose(&pose),
            n_joints: dof.min(MAX_JOINTS) as u32,
            ..PoseEstimate::default()
        };
        match estimate {
            None => {
                status |= PoseStatus::BAD_FRAME | PoseStatus::LOST;
                summary.bad_frames += 1;
            }
            Some(e) => {
                msg.residual_px = if e.residual_px.is_finite() {
                    e.residual_px
                } else {
                    -1.0
                };
                msg.inlier_ratio = e.inlier_ratio;
                msg.iterations = e.iterations;
                msg.edge_matches = e.matches.0 as u32;
                msg.depth_matches = e.matches.1 as u32;
                for (o, c) in msg.joint_corrections.iter_mut().zip(&e.joint_corrections) {
                    *o = *c;
                }
                if e.converged {
                    status |= PoseStatus::CONVERGED;
                    pose = e.camera_from_base;
                    msg.camera_in_base = to_pose(&pose);
                    misses = 0;
                    summary.converged += 1;
                } else {
                    status |= PoseStatus::LOST;
                    misses += 1;
                    if misses >= config.reinit_after {
                        pose = guess;
                        misses = 0;
                        status |= PoseStatus::REINITIALISED;
                        summary.reinitialised += 1;
                        tracing::warn!(
                            frame = frame_seq,
                            "pose lost: reset to the configured guess"
                        );
                    }
                }
            }
        }
        summary.frames += 1;
        msg.status = status;
        msg.frames_skipped = summary.skipped;
        let now = monotonic_ns();
        msg.compute_ns = now - t0;
        msg.header = Header::new(seq, now, source);
        // Never publish what a consumer would have to reject.
        if out
            .publish_valid(msg)
            .map_err(|e| ipc_err("publishing a pose")(e.to_string()))?
        {
            seq += 1;
        }
    }
    tracing::info!(
        frames = summary.frames,
        skipped = summary.skipped,
        converged = summary.converged,
        "pose loop stopped"
    );
    Ok(summary)
}
