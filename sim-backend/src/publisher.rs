//! The `glance-sim` process loop: samples the scenario at 650 Hz, reads it through the
//! simulated sensor, publishes wrench samples and grasp states over iceoryx2.

use std::io::Write;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use glam::DVec3;
use glance::model::embedded_robot;
use glance::node::{Publication, signals};
use glance::render::PinholeCamera;
use glance_ipc::qos::Qos;
use glance_ipc::{CameraPoseTruth, JointState, RgbdFrame};

use crate::camera_sim::{ArmTrajectory, CameraSim};
use glance::rt::{FixedRate, monotonic_ns};
use glance::slip::SensorMount;
use glance_ipc::{GraspState, Header, Pose, ServiceNames, ServicePrefix, WrenchSample};
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};

use crate::ft_sensor::{FtSensor, FtSensorModel};
use crate::scenario::Scenario;

/// Object id the simulated box is published with.
pub const BOX_OBJECT_ID: u32 = 1;

/// Options of one simulator run.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Service prefix.
    pub prefix: ServicePrefix,
    /// The scenario.
    pub scenario: Scenario,
    /// Stop after this long, s; `None` runs until a signal.
    pub duration_s: Option<f64>,
    /// Sensor model.
    pub sensor: FtSensorModel,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Wrench rate, Hz.
    pub rate_hz: f64,
    /// Grasp-state rate, Hz.
    pub grasp_rate_hz: f64,
    /// Sensor mount.
    pub mount: SensorMount,
    /// Make every n-th wrench sample NaN (fault injection for tests); 0 disables.
    pub nan_every: u64,
    /// Stream RGB-D frames at 30 Hz from a second thread (one more core busy).
    pub camera: bool,
    /// The camera's intrinsics (at most 640×480).
    pub camera_model: PinholeCamera,
    /// Where the camera is and the point it looks at, robot base frame, m (distinct).
    pub camera_mount: ([f64; 3], [f64; 3]),
    /// Encoder noise σ of the published joint states, rad.
    pub encoder_noise: f64,
    /// Encoder bias added to every published joint position, rad.
    pub encoder_bias: f64,
}

/// Errors of the simulator process.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// iceoryx2 failed.
    #[error("{what}: {message}")]
    Ipc {
        /// What was being done.
        what: String,
        /// The iceoryx2 error.
        message: String,
    },
}

fn ipc_err(what: impl Into<String>) -> impl FnOnce(String) -> SimError {
    let what = what.into();
    move |message| SimError::Ipc { what, message }
}

/// Totals of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimSummary {
    /// Wrench samples published.
    pub wrenches: u64,
    /// Grasp states published.
    pub grasps: u64,
    /// Joint states published.
    pub joint_states: u64,
    /// RGB-D frames published.
    pub frames: u64,
}

/// Camera frame rate, Hz (Kinect).
pub const CAMERA_RATE_HZ: f64 = 30.0;

/// The camera thread: renders and publishes RGB-D frames and the true camera pose at 30 Hz
/// until `done` or a stop signal.
fn camera_loop(
    prefix: ServicePrefix,
    t0: u64,
    seed: u64,
    camera: (PinholeCamera, [f64; 3], [f64; 3]),
    done: Arc<AtomicBool>,
) -> Result<u64, SimError> {
    let (model, eye, target) = camera;
    // Rendering yields to the simulator's and glanced's 650 Hz loops when they share the
    // default scheduler.
    glance::rt::lower_thread_priority(10);
    let mut cam = CameraSim::with_mount(model, DVec3::from(eye), DVec3::from(target), seed)
        .ok_or_else(|| ipc_err("camera mount")("eye and target coincide".into()))?;
    let node = NodeBuilder::new()
        .name(
            &NodeName::new("glance-sim-camera")
                .map_err(|e| ipc_err("node name")(format!("{e:?}")))?,
        )
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ipc_err("creating the camera node")(format!("{e:?}")))?;
    let names = ServiceNames::new(prefix);
    let frames = Publication::<ipc::Service, RgbdFrame>::open_with(&node, names.rgbd(), Qos::IMAGE)
        .map_err(|e| ipc_err("camera service")(e.to_string()))?;
    let truth = Publication::<ipc::Service, CameraPoseTruth>::open(&node, names.camera_truth())
        .map_err(|e| ipc_err("camera truth service")(e.to_string()))?;
    let trajectory = ArmTrajectory::for_robot(cam.robot());
    let mut q = vec![0.0; cam.robot().dof()];
    let mut timer = FixedRate::new((1e9 / CAMERA_RATE_HZ) as u64);
    let mut seq = 0u64;
    while !done.load(Ordering::Relaxed) && !signals::stop_requested() {
        let Some(tick) = timer.wait() else { continue };
        let t = tick.deadline_ns.saturating_sub(t0) as f64 * 1e-9;
        trajectory.position(t, &mut q);
        frames
            .publish_in_place(|f| {
                cam.render_into(&q, f);
                f.header = Header::new(seq, monotonic_ns(), tick.deadline_ns);
            })
            .map_err(|e| ipc_err("RGB-D frame")(e.to_string()))?;
        truth
            .publish(CameraPoseTruth {
                header: Header::new(seq, monotonic_ns(), tick.deadline_ns),
                camera_in_base: cam.camera_in_base(),
            })
            .map_err(|e| ipc_err("camera truth")(e.to_string()))?;
        seq += 1;
    }
    Ok(seq)
}

/// Runs the simulator until `stop()` returns true or the duration has passed. Ground-truth
/// events (scenario phases, slip of the object) are printed to stdout as JSON lines, for
/// evaluation only.
pub fn run(options: &SimOptions, stop: impl Fn() -> bool) -> Result<SimSummary, SimError> {
    glance::node::daemon::quiet_iceoryx2_log();
    let node = NodeBuilder::new()
        .name(&NodeName::new("glance-sim").map_err(|e| ipc_err("node name")(format!("{e:?}")))?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ipc_err("creating node")(format!("{e:?}")))?;
    // A previous simulator may have been killed: remove what its dead node left behind, so
    // the services accept this one's publishers.
    let cleanup = node.try_cleanup_dead_nodes();
    if cleanup.cleanups > 0 {
        tracing::info!(
            cleaned = cleanup.cleanups,
            "removed resources of dead nodes"
        );
    }
    let names = ServiceNames::new(options.prefix.clone());
    let (wn, gn) = (names.wrench(), names.grasp());
    let wrench_pub = Publication::<ipc::Service, WrenchSample>::open(&node, wn)
        .map_err(|e| ipc_err("wrench service")(e.to_string()))?;
    let grasp_pub = Publication::<ipc::Service, GraspState>::open(&node, gn)
        .map_err(|e| ipc_err("grasp service")(e.to_string()))?;
    let joints_pub = Publication::<ipc::Service, JointState>::open(&node, names.joints())
        .map_err(|e| ipc_err("joint state service")(e.to_string()))?;
    let robot = embedded_robot();
    let trajectory = ArmTrajectory::for_robot(&robot);
    let mut encoder = FtSensor::new(FtSensorModel::IDEAL, options.seed ^ 0xe7c0);
    let mut scenario = options.scenario.clone();
    let mut sensor = FtSensor::new(options.sensor, options.seed);
    let period_ns = (1e9 / options.rate_hz).round() as u64;
    let grasp_every = (options.rate_hz / options.grasp_rate_hz).round().max(1.0) as u64;
    let mut timer = FixedRate::new(period_ns);
    let t0 = monotonic_ns();
    let done = Arc::new(AtomicBool::new(false));
    let camera_thread = options.camera.then(|| {
        let (prefix, done, seed) = (options.prefix.clone(), done.clone(), options.seed);
        let camera = (
            options.camera_model,
            options.camera_mount.0,
            options.camera_mount.1,
        );
        std::thread::spawn(move || camera_loop(prefix, t0, seed, camera, done))
    });
    let mut summary = SimSummary::default();
    let mut joints = JointState {
        n: robot.dof() as u32,
        ..Default::default()
    };
    let mut last_grasp: Option<(f64, f64)> = None;
    let mut slipped = false;
    let mut phase = "";
    let dt = period_ns as f64 * 1e-9;
    tracing::info!(prefix = %options.prefix, rate_hz = options.rate_hz, "simulator publishing");
    while !stop() {
        let Some(tick) = timer.wait() else { continue };
        let t = (tick.deadline_ns - t0) as f64 * 1e-9;
        if options.duration_s.is_some_and(|d| t >= d) || scenario.end_s().is_some_and(|e| t >= e) {
            break;
        }
        let frame = scenario.frame(t);
        if frame.phase != phase {
            phase = frame.phase;
            tracing::info!(t = format!("{t:.3}"), phase, "scenario phase");
            println!(
                "{{\"event\":\"phase\",\"phase\":\"{phase}\",\"t\":{t:.6},\"stamp_ns\":{}}}",
                tick.deadline_ns
            );
            let _ = std::io::stdout().flush();
        }
        if frame.slipped && !slipped {
            println!(
                "{{\"event\":\"slip\",\"t\":{t:.6},\"stamp_ns\":{}}}",
                tick.deadline_ns
            );
            let _ = std::io::stdout().flush();
        }
        slipped = frame.slipped;
        let (fs, ts) = options.mount.to_sensor(&frame.force, &frame.torque);
        let (mut force, torque) = sensor.read(fs, ts, dt);
        if options.nan_every > 0 && summary.wrenches % options.nan_every == options.nan_every - 1 {
            force[0] = f64::NAN;
        }
        let sample = WrenchSample {
            header: Header::new(summary.wrenches, monotonic_ns(), tick.deadline_ns),
            force,
            torque,
        };
        wrench_pub
            .publish(sample)
            .map_err(|e| ipc_err("wrench sample")(e.to_string()))?;
        summary.wrenches += 1;
        let n = robot.dof();
        trajectory.position(t, &mut joints.position[..n]);
        trajectory.velocity(t, &mut joints.velocity[..n]);
        for p in &mut joints.position[..n] {
            *p += options.encoder_bias + options.encoder_noise * encoder.gaussian();
        }
        joints.header = Header::new(summary.joint_states, monotonic_ns(), tick.deadline_ns);
        joints_pub
            .publish(joints)
            .map_err(|e| ipc_err("joint state")(e.to_string()))?;
        summary.joint_states += 1;
        if frame.grasp != last_grasp || summary.wrenches % grasp_every == 1 {
            last_grasp = frame.grasp;
            let (x, f_n) = frame.grasp.unwrap_or((0.0, 0.0));
            let g = GraspState {
                header: Header::new(summary.grasps, monotonic_ns(), tick.deadline_ns),
                object_id: if frame.grasp.is_some() {
                    BOX_OBJECT_ID
                } else {
                    0
                },
                grasped: frame.grasp.is_some() as u32,
                hand_in_object: Pose {
                    position: [x, 0.0, 0.0],
                    orientation: [0.0, 0.0, 0.0, 1.0],
                },
                grip_force: f_n,
                ..Default::default()
            };
            grasp_pub
                .publish(g)
                .map_err(|e| ipc_err("grasp state")(e.to_string()))?;
            summary.grasps += 1;
        }
    }
    done.store(true, Ordering::SeqCst);
    if let Some(h) = camera_thread {
        summary.frames = h
            .join()
            .map_err(|_| ipc_err("camera thread")("panicked".into()))??;
    }
    tracing::info!(
        wrenches = summary.wrenches,
        grasps = summary.grasps,
        joint_states = summary.joint_states,
        frames = summary.frames,
        "simulator stopped"
    );
    Ok(summary)
}
