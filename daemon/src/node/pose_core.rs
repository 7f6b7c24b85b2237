//! The pose tracker's per-frame work without IPC: joint states in, camera frames in, one
//! [`PoseEstimate`] per frame out (paper C's tracker). The live pose loop
//! ([`super::pose_loop`]) feeds it from iceoryx2; `glanced --offline` from a recording, with
//! the recording's clock, so two offline runs give identical estimates.

use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use glam::{DAffine3, DVec3};
use glance_ipc::{
    CameraIntrinsics, Header, JointState, MAX_JOINTS, Pose, PoseEstimate, PoseStatus, RgbdFrame,
};

use super::config::PoseSection;
use super::pose_loop::{PoseInputs, PoseLoopError, PoseLoopSummary};
use crate::model::{RobotModel, embedded_robot, load_urdf};
use crate::render::{PinholeCamera, RenderScene, look_at};
use crate::vvs::keypoints::{
    DatabaseError, DatabaseParams, DescriptorKind, KeypointDatabase, KeypointParams,
    sample_configurations,
};
use crate::vvs::{
    COARSE_SEARCH_FROM_GUESS, Estimate, ServoParams, StaticCameraFilter, Tracker, TrackerInput,
};

/// The keypoint database: loaded, being built (with the flag that stops the build), or none.
enum Keypoints {
    Off,
    Building(
        std::thread::JoinHandle<Option<KeypointDatabase>>,
        Arc<AtomicBool>,
    ),
    Ready(KeypointDatabase),
}

/// Joint configurations and views of a database built at start-up.
const STARTUP_DATABASE: (usize, usize) = (8, 48);

/// Joint states kept for matching frames by time: at 650 Hz, about 400 ms.
const JOINT_HISTORY: usize = 256;

fn to_pose(camera_from_base: &DAffine3) -> Pose {
    let (_, r, p) = camera_from_base.inverse().to_scale_rotation_translation();
    Pose {
        position: p.to_array(),
        orientation: [r.x, r.y, r.z, r.w],
    }
}

/// The pose tracker's state between frames: the robot, the last estimate, recent joint
/// states, the counts.
pub struct PoseCore {
    robot: RobotModel,
    scene: RenderScene,
    guess: DAffine3,
    params: ServoParams,
    intrinsics: Option<CameraIntrinsics>,
    reinit_after: u32,
    inputs: PoseInputs,
    history: VecDeque<(u64, [f64; MAX_JOINTS])>,
    q: Vec<f64>,
    home: Vec<f64>,
    tracker: Option<Tracker>,
    /// The last frame's result (its joint vectors reused frame to frame).
    result: Estimate,
    pose: DAffine3,
    /// The converged frames fused (camera fixed to the base).
    filter: StaticCameraFilter,
    /// Source stamp of the last fused frame, ns.
    last_fused_ns: Option<u64>,
    misses: u32,
    /// No frame has converged since the start or the last reset: the estimate is the guess,
    /// and the tracker searches coarse to fine.
    from_guess: bool,
    summary: PoseLoopSummary,
    seq: u64,
    size_warned: bool,
    keypoints: Keypoints,
}

impl Drop for PoseCore {
    /// Stops a keypoint database still being built and waits for its thread (one render at
    /// most), so that no build outlives the tracker.
    fn drop(&mut self) {
        if let Keypoints::Building(h, stop) = std::mem::replace(&mut self.keypoints, Keypoints::Off)
        {
            stop.store(true, Ordering::Relaxed);
            let _ = h.join(); // a panicked build has nothing left to stop
        }
    }
}

impl PoseCore {
    /// The tracker `config` describes (robot, camera guess, servoing). With `intrinsics` it
    /// uses those instead of each frame's and rejects frames of another size. Inputs are
    /// validated and counted on `inputs`.
    pub fn new(
        config: &PoseSection,
        intrinsics: Option<CameraIntrinsics>,
        inputs: PoseInputs,
    ) -> Result<Self, PoseLoopError> {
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
            refine_edge_weight: config.refine_edge_weight,
            depth_match: config.depth_match,
            estimate_joints: config.estimate_joints,
            ..ServoParams::default()
        };
        let keypoints = match (&config.keypoint_database, config.keypoints) {
            (_, false) => Keypoints::Off,
            (Some(p), true) => {
                let db = KeypointDatabase::load_for(p, &robot)?;
                let detector = DescriptorKind::of(&KeypointParams::default().orb);
                if db.descriptor != detector {
                    return Err(DatabaseError::Format {
                        path: p.display().to_string(),
                        message: format!(
                            "descriptors {:?}, the tracker's detector computes {detector:?} \
                             (rebuild it with `glance vvs keypoints`)",
                            db.descriptor
                        ),
                    }
                    .into());
                }
                Keypoints::Ready(db)
            }
            (None, true) => {
                // The database's renders need a camera, not this one: the keypoints are
                // stored in the links' frames with their metric size.
                let camera = intrinsics.as_ref().map_or_else(
                    PinholeCamera::kinect_640x480,
                    PinholeCamera::from_intrinsics,
                );
                let (robot, scene) = (robot.clone(), scene.clone());
                let stop = Arc::new(AtomicBool::new(false));
                let stop_build = Arc::clone(&stop);
                let spawned = std::thread::Builder::new()
                    .name("glance-keypoints".into())
                    .spawn(move || {
                        let t0 = std::time::Instant::now();
                        let (configs, views) = STARTUP_DATABASE;
                        let params = DatabaseParams {
                            views,
                            ..DatabaseParams::default()
                        };
                        let q = sample_configurations(&robot, configs, params.seed);
                        // Stopped when the tracker is dropped: a glanced that shuts down
                        // within seconds of starting does not wait for the build.
                        let db = KeypointDatabase::build_until(
                            &robot,
                            &scene,
                            &camera,
                            &q,
                            &params,
                            |_, _| {
                                if stop_build.load(Ordering::Relaxed) {
                                    ControlFlow::Break(())
                                } else {
                                    ControlFlow::Continue(())
                                }
                            },
                        )?;
                        tracing::info!(
                            keypoints = db.keypoints.len(),
                            seconds = t0.elapsed().as_secs_f64(),
                            "keypoint database built"
                        );
                        Some(db)
                    });
                match spawned {
                    Ok(h) => Keypoints::Building(h, stop),
                    Err(e) => {
                        tracing::warn!(error = %e, "no keypoint database: thread not started");
                        Keypoints::Off
                    }
                }
            }
        };
        tracing::info!(robot = %robot.name, dof = robot.dof(), "pose tracker ready");
        let dof = robot.dof();
        Ok(Self {
            q: vec![0.0; robot.dof()],
            home: robot.home(),
            robot,
            scene,
            guess,
            params,
            intrinsics,
            reinit_after: config.reinit_after,
            inputs,
            history: VecDeque::with_capacity(JOINT_HISTORY),
            tracker: None,
            result: Estimate::with_joints(dof),
            pose: guess,
            filter: StaticCameraFilter::new(config.fusion_time_s),
            last_fused_ns: None,
            misses: 0,
            from_guess: true,
            summary: PoseLoopSummary::default(),
            seq: 0,
            size_warned: false,
            keypoints,
        })
    }

    /// Waits for the keypoint database being built at start-up, so that every frame sees
    /// the same database (offline runs: two runs over one recording give identical estimates).
    pub fn wait_for_keypoints(&mut self) {
        if let Keypoints::Building(h, _) = std::mem::replace(&mut self.keypoints, Keypoints::Off) {
            match h.join() {
                Ok(Some(db)) => self.keypoints = Keypoints::Ready(db),
                Ok(None) => {} // stopped: only on drop
                Err(_) => tracing::warn!("keypoint database: its build panicked; none used"),
            }
        }
    }

    /// The tracked robot.
    pub fn robot(&self) -> &RobotModel {
        &self.robot
    }

    /// The counts so far.
    pub fn summary(&self) -> PoseLoopSummary {
        self.summary
    }

    /// A joint state: kept (stamped) for matching frames if valid and of this robot.
    pub fn offer_joints(&mut self, j: &JointState) -> bool {
        let n = j.n as usize;
        if !self.inputs.joints.admit(j) {
            return false;
        }
        if n != self.robot.dof() {
            // Another robot's joint states: valid, but not for this model.
            self.inputs.joints.reject_admitted();
            return false;
        }
        if self.history.len() == JOINT_HISTORY {
            self.history.pop_front();
        }
        let mut p = [0.0; MAX_JOINTS];
        p[..n].copy_from_slice(&j.position[..n]);
        self.history.push_back((j.header.source_stamp_ns, p));
        true
    }

    /// Counts a frame that was replaced by a newer one before it could be processed.
    pub fn skip_frame(&mut self) {
        self.summary.skipped += 1;
    }

    /// Tracks one frame from the last estimate, with the joint state nearest to it in time;
    /// `clock` gives the publish stamps (and the compute time, their difference). An unusable
    /// frame gives an estimate flagged `BAD_FRAME | LOST` at the last pose.
    pub fn process_frame(
        &mut self,
        f: &RgbdFrame,
        clock: &mut impl FnMut() -> u64,
    ) -> PoseEstimate {
        let t0 = clock();
        let k = f.intrinsics;
        let dof = self.robot.dof();
        let mut status = 0u32;
        let size_matches = self
            .intrinsics
            .is_none_or(|c| (c.width, c.height) == (k.width, k.height));
        if !size_matches && !self.size_warned {
            self.size_warned = true;
            tracing::warn!(
                frame = ?(k.width, k.height),
                "frames are not the size of [camera]: rejected (pose.intrinsics = \"camera\")"
            );
        }
        let valid = self.inputs.frames.admit(f);
        if valid && !size_matches {
            self.inputs.frames.reject_admitted();
        }
        let usable = valid && size_matches;
        let camera = PinholeCamera::from_intrinsics(self.intrinsics.as_ref().unwrap_or(&k));
        let mut estimated = false;
        if usable && camera.validate().is_ok() {
            if let Keypoints::Building(h, _) = &self.keypoints
                && h.is_finished()
            {
                self.wait_for_keypoints();
            }
            let t = match &mut self.tracker {
                Some(t) if *t.camera() == camera => t,
                _ => self.tracker.insert(Tracker::new(
                    self.robot.clone(),
                    self.scene.clone(),
                    camera,
                    self.params,
                )),
            };
            if let Keypoints::Ready(db) = &self.keypoints
                && !t.has_keypoints()
                && let Err(e) = t.set_keypoints(db.clone(), KeypointParams::default())
            {
                tracing::warn!(error = %e, "keypoints not used");
                self.keypoints = Keypoints::Off;
            }
            let coarse = if self.from_guess {
                COARSE_SEARCH_FROM_GUESS
            } else {
                1.0
            };
            if t.params().coarse_search != coarse {
                t.set_params(ServoParams {
                    coarse_search: coarse,
                    ..self.params
                });
            }
            // Joints nearest in time to the frame.
            match self
                .history
                .iter()
                .min_by_key(|(s, _)| s.abs_diff(f.header.source_stamp_ns))
            {
                Some((_, p)) => self.q.copy_from_slice(&p[..dof]),
                None => {
                    self.q.copy_from_slice(&self.home);
                    status |= PoseStatus::NO_JOINTS;
                }
            }
            let input = TrackerInput {
                rgb: f.rgb_image(),
                depth: f.depth_image(),
                depth_scale: f.depth_scale as f32,
            };
            estimated = t.set_image(input).is_ok()
                && if self.from_guess {
                    // From the guess (start-up, a lost track), and from the keypoints' pose if
                    // they agree on one (paper C, III-C.3: keypoints for large errors).
                    match t.estimate_from_guess(self.pose, &self.q, &mut self.result) {
                        Ok(Some((k, chosen))) => {
                            tracing::debug!(inliers = k.inliers, chosen, "keypoint start");
                            true
                        }
                        Ok(None) => true,
                        Err(_) => false,
                    }
                } else {
                    t.estimate_into(self.pose, &self.q, &mut self.result)
                        .is_ok()
                };
        }
        let estimate = estimated.then_some(&self.result);
        let frame_seq = f.header.seq;
        let mut msg = PoseEstimate {
            frame_seq,
            camera_in_base: to_pose(&self.pose),
            n_joints: dof.min(MAX_JOINTS) as u32,
            ..PoseEstimate::default()
        };
        match estimate {
            None => {
                status |= PoseStatus::BAD_FRAME | PoseStatus::LOST;
                self.summary.bad_frames += 1;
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
                    let stamp = f.header.source_stamp_ns;
                    let dt = self
                        .last_fused_ns
                        .map_or(0.0, |t| stamp.saturating_sub(t) as f64 * 1e-9);
                    self.last_fused_ns = Some(stamp);
                    self.pose = self.filter.update(e, dt);
                    self.from_guess = false;
                    msg.camera_in_base = to_pose(&self.pose);
                    self.misses = 0;
                    self.summary.converged += 1;
                } else {
                    status |= PoseStatus::LOST;
                    self.misses += 1;
                    if self.misses >= self.reinit_after {
                        self.pose = self.guess;
                        self.filter.reset();
                        self.from_guess = true;
                        self.last_fused_ns = None;
                        self.misses = 0;
                        status |= PoseStatus::REINITIALISED;
                        self.summary.reinitialised += 1;
                        tracing::warn!(
                            frame = frame_seq,
                            "pose lost: reset to the configured guess"
                        );
                    }
                }
            }
        }
        self.summary.frames += 1;
        msg.status = status;
        msg.frames_skipped = self.summary.skipped;
        let now = clock();
        msg.compute_ns = now.saturating_sub(t0);
        msg.header = Header::new(self.seq, now, f.header.source_stamp_ns);
        self.seq += 1;
        msg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn core(intrinsics: Option<CameraIntrinsics>) -> (PoseCore, PoseInputs) {
        let inputs = PoseInputs::default();
        let config = PoseSection {
            keypoints: false,
            ..PoseSection::default()
        };
        let c = PoseCore::new(&config, intrinsics, inputs.clone()).unwrap();
        (c, inputs)
    }

    /// A tracker dropped while its start-up database is built stops the build: the drop
    /// returns after one render at most, not after the 384 renders (about 1.5 s here), and
    /// no thread is left rendering.
    #[test]
    fn dropping_the_tracker_stops_its_keypoint_database_build() {
        let c = PoseCore::new(&PoseSection::default(), None, PoseInputs::default()).unwrap();
        assert!(matches!(c.keypoints, Keypoints::Building(..)));
        let t0 = std::time::Instant::now();
        drop(c);
        let waited = t0.elapsed();
        assert!(
            waited < std::time::Duration::from_millis(500),
            "the drop waited {waited:?}"
        );
    }

    #[test]
    fn joint_states_of_another_robot_or_invalid_ones_are_counted_as_rejected() {
        let (mut c, inputs) = core(None);
        let dof = c.robot().dof();
        let mut j = JointState {
            header: Header::new(0, 0, 0),
            n: dof as u32,
            ..Default::default()
        };
        assert!(c.offer_joints(&j));
        j.n = dof as u32 + 1;
        assert!(!c.offer_joints(&j), "another robot's joints");
        j.n = dof as u32;
        j.position[0] = f64::NAN;
        assert!(!c.offer_joints(&j), "NaN");
        assert_eq!((inputs.joints.received(), inputs.joints.rejected()), (3, 2));
    }

    #[test]
    fn an_unusable_frame_gives_a_flagged_estimate_at_the_last_pose_stamped_by_the_clock() {
        let k = crate::node::config::CameraSection::default().intrinsics();
        let (mut c, inputs) = core(Some(k));
        let mut f = RgbdFrame::boxed_zeroed();
        f.header = Header::new(7, 100, 123);
        f.intrinsics = CameraIntrinsics {
            width: k.width / 2,
            height: k.height / 2,
            ..k
        };
        f.depth_scale = 0.001;
        let mut t = 1000;
        let mut clock = || {
            t += 10;
            t
        };
        let e = c.process_frame(&f, &mut clock);
        assert_eq!(e.status, PoseStatus::BAD_FRAME | PoseStatus::LOST);
        assert_eq!(e.frame_seq, 7);
        assert_eq!(e.header.source_stamp_ns, 123);
        assert_eq!((e.header.stamp_ns, e.compute_ns), (1020, 10));
        assert_eq!(e.camera_in_base, to_pose(&c.guess));
        glance_ipc::Validate::check(&e).expect("a flagged estimate is still a valid message");
        assert_eq!((inputs.frames.received(), inputs.frames.rejected()), (1, 1));
        let s = c.summary();
        assert_eq!((s.frames, s.bad_frames, s.converged), (1, 1, 0));
        // The next one is numbered on.
        assert_eq!(c.process_frame(&f, &mut clock).header.seq, 1);
    }
}
