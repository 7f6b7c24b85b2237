//! The glance configuration: one TOML file for every glance process.
//!
//! Each process (`glanced`, `glance-sim`, `glance-touchd`, `glance-gated`) reads the same file
//! with `--config FILE` and uses its own sections ([`Process::sections`]); the others'
//! sections are checked for structure (an unknown section or key, or a value of the wrong type,
//! is an error in every process) but not for their values, so a wrong `[gate]` threshold does
//! not stop `glanced`. `glance config check FILE` checks everything.
//!
//! Parsing is in two stages, as everywhere in glance: [`check`] turns the text into typed,
//! defaulted sections and collects every problem with its line and column ([`Diagnostic`]);
//! the processes then build their running objects from the validated values. Every key is
//! optional; [`defaults_toml`] writes the whole file with every default and one comment per
//! key (committed as `docs/glance.toml`).

mod check;
mod docs;
mod validate;

use std::path::{Path, PathBuf};

use glance_ipc::{CameraIntrinsics, ServicePrefix, WrenchLimits};
use serde::{Deserialize, Serialize};

use crate::rt::RtRequest;
use crate::slip::SensorMount;
use crate::touch::exploration::ExplorationParams;
use crate::touch::planner::Strategy;
use crate::vvs::{DepthMatch, ServoParams};

pub use check::{Checked, Diagnostic, check};
pub use docs::defaults_toml;
pub use validate::Issue;

/// Errors reading a configuration file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file has errors: TOML syntax, unknown sections or keys, wrong types, values out of
    /// range. Each names its line, column and key.
    #[error("{}", invalid_message(path, diagnostics))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Every error found, in file order.
        diagnostics: Vec<Diagnostic>,
    },
    /// Values out of range after command-line overrides (no line to point at).
    #[error("{}", values_message(origin, issues))]
    Values {
        /// Where the values came from: the file, or `command line`.
        origin: String,
        /// Every value out of range.
        issues: Vec<Issue>,
    },
}

fn invalid_message(path: &Path, diagnostics: &[Diagnostic]) -> String {
    let first = diagnostics.first().map_or(1, |d| d.line);
    let mut s = format!(
        "{}: {} error{} in the configuration (first on line {first}):",
        path.display(),
        diagnostics.len(),
        if diagnostics.len() == 1 { "" } else { "s" }
    );
    for d in diagnostics {
        s.push_str(&format!("\n  {}", d.display(path)));
    }
    s
}

fn values_message(origin: &str, issues: &[Issue]) -> String {
    let parts: Vec<String> = issues
        .iter()
        .map(|i| format!("`{}`: {}", i.key, i.message))
        .collect();
    format!("{origin}: {}", parts.join("; "))
}

/// A section of the file: its top-level table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Section {
    /// `[ipc]`: the service prefix (every process).
    Ipc,
    /// `[slip]` and `[slip.sensor]`: the slip loop (glanced).
    Slip,
    /// `[rt]`: real-time set-up of glanced's slip loop.
    Rt,
    /// `[pose]`: the robot pose tracker (glanced).
    Pose,
    /// `[camera]`: the RGB-D camera (glance-sim renders with it; glanced's tracker may use its
    /// intrinsics).
    Camera,
    /// `[sim]` and `[sim.hold]`: the simulator (glance-sim).
    Sim,
    /// `[touch]` and `[touch.exploration.*]`: touch planning (glance-touchd).
    Touch,
    /// `[gate]`: task gating (glance-gated).
    Gate,
}

impl Section {
    /// Every section, in file order.
    pub const ALL: [Section; 8] = [
        Section::Ipc,
        Section::Slip,
        Section::Rt,
        Section::Pose,
        Section::Camera,
        Section::Sim,
        Section::Touch,
        Section::Gate,
    ];

    /// The table name.
    pub fn name(self) -> &'static str {
        match self {
            Section::Ipc => "ipc",
            Section::Slip => "slip",
            Section::Rt => "rt",
            Section::Pose => "pose",
            Section::Camera => "camera",
            Section::Sim => "sim",
            Section::Touch => "touch",
            Section::Gate => "gate",
        }
    }

    /// The section called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Who reads the file; decides which sections' values are validated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Process {
    /// `glanced`: `[ipc]`, `[slip]`, `[rt]`, `[pose]`, `[camera]`.
    Glanced,
    /// `glance-sim`: `[ipc]`, `[sim]`, `[camera]`.
    Sim,
    /// `glance-touchd`: `[ipc]`, `[touch]`.
    Touchd,
    /// `glance-gated`: `[ipc]`, `[gate]`.
    Gated,
    /// `glance config check`: every section.
    All,
}

impl Process {
    /// The sections this process uses (and validates).
    pub fn sections(self) -> &'static [Section] {
        use Section::*;
        match self {
            Process::Glanced => &[Ipc, Slip, Rt, Pose, Camera],
            Process::Sim => &[Ipc, Sim, Camera],
            Process::Touchd => &[Ipc, Touch],
            Process::Gated => &[Ipc, Gate],
            Process::All => &Section::ALL,
        }
    }
}

/// `[ipc]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IpcSection {
    /// Service-name prefix; instances with different prefixes do not interact.
    pub prefix: String,
}

impl Default for IpcSection {
    fn default() -> Self {
        Self {
            prefix: glance_ipc::DEFAULT_PREFIX.into(),
        }
    }
}

/// `[slip.sensor]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// Largest accepted |force| per axis, N (default: ATI Mini45).
    pub force_limit: [f64; 3],
    /// Largest accepted |torque| per axis, N·m.
    pub torque_limit: [f64; 3],
    /// Rotation from sensor to hand frame, row-major.
    pub hand_from_sensor: [[f64; 3]; 3],
    /// Sensor origin in the hand frame, m.
    pub sensor_in_hand: [f64; 3],
}

impl Default for SensorSection {
    fn default() -> Self {
        let m = SensorMount::SIMULATED_HAND;
        Self {
            force_limit: WrenchLimits::ATI_MINI45.force,
            torque_limit: WrenchLimits::ATI_MINI45.torque,
            hand_from_sensor: m.hand_from_sensor,
            sensor_in_hand: m.sensor_in_hand,
        }
    }
}

/// `[slip]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlipSection {
    /// Loop rate, Hz (paper B samples the F/T sensor at 650 Hz).
    pub rate_hz: f64,
    /// Slip model file; relative paths are relative to the config file. None: no model, every
    /// state carries NO_MODEL.
    pub model: Option<PathBuf>,
    /// The wrench is stale after this many periods without a new sample.
    pub stale_periods: f64,
    /// The grasp state is stale after this long without an update, ms.
    pub grasp_timeout_ms: f64,
    /// Tare the F/T sensor at the start of each grasp (bias = mean unloaded reading).
    pub tare_on_grasp: bool,
    /// Sensor range and mount.
    pub sensor: SensorSection,
}

impl Default for SlipSection {
    fn default() -> Self {
        Self {
            rate_hz: 650.0,
            model: None,
            stale_periods: 2.0,
            grasp_timeout_ms: 1000.0,
            tare_on_grasp: true,
            sensor: SensorSection::default(),
        }
    }
}

/// Where the pose tracker takes the camera intrinsics from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntrinsicsSource {
    /// The intrinsics each RGB-D frame carries (what the camera driver reports).
    #[default]
    Frame,
    /// `[camera]`'s `fx`, `fy`, `cx`, `cy` (e.g. from your own calibration); frames of another
    /// size are rejected.
    Camera,
}

/// `[pose]`: the robot pose tracker (virtual visual servoing on the camera stream).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseSection {
    /// Run the tracker on `camera/rgbd`, publishing `pose/estimate`.
    pub enabled: bool,
    /// Robot description (default: the embedded robot); relative to the config file.
    pub urdf: Option<PathBuf>,
    /// Folders holding ROS packages, for `package://` mesh paths; relative to the config file.
    pub package_path: Vec<PathBuf>,
    /// Track with a mesh simplified to within this many millimetres (0: the full mesh).
    pub simplify_mm: f64,
    /// Initial guess of the camera position in the robot base frame, m (default: the built-in
    /// simulator's nominal mount).
    pub camera_eye: [f64; 3],
    /// Initial guess of the point the camera looks at, m.
    pub camera_target: [f64; 3],
    /// Servoing iterations at most per frame.
    pub max_iterations: u32,
    /// Use depth (3-D) features as well as edges.
    pub use_depth: bool,
    /// With depth: once converged, refine with the edge residuals weighted by this (0..=1; 1:
    /// edges at full weight, no refinement unless `depth_match` refines). Shading moves image edges inward by a fraction of a pixel; the depth
    /// points' minimum is closer to the truth.
    pub refine_edge_weight: f64,
    /// With depth: how a model surface point finds its observed point ([`DepthMatch`]): the
    /// nearest in 3-D, the one on its own pixel, or the nearest until converged and then its
    /// own pixel in the refinement (the default).
    pub depth_match: DepthMatch,
    /// Estimate joint-angle corrections as well.
    pub estimate_joints: bool,
    /// Frames in a row without convergence before the estimate is reset to the guess.
    pub reinit_after: u32,
    /// The camera is fixed to the robot base: converged frames are fused, weighted by what
    /// each says about each direction, forgetting with this time constant, s (0: every frame's
    /// own estimate).
    pub fusion_time_s: f64,
    /// Camera intrinsics of the tracker: from each frame, or from `[camera]`.
    pub intrinsics: IntrinsicsSource,
    /// Start from keypoints (paper C, III-C.3) after start-up and after a lost track: the
    /// servoing runs from the pose found by matching the image's ORB keypoints against the
    /// model's as well as from the guess, and keeps the better end.
    pub keypoints: bool,
    /// The model keypoint database (`glance vvs keypoints`); relative to the config file.
    /// None: built from the robot at start-up, in the background (a few seconds; frames are
    /// tracked without keypoints until it is ready).
    pub keypoint_database: Option<PathBuf>,
}

impl Default for PoseSection {
    fn default() -> Self {
        Self {
            enabled: false,
            urdf: None,
            package_path: Vec::new(),
            simplify_mm: 1.0,
            camera_eye: [1.5, 0.9, 1.1],
            camera_target: [0.1, 0.0, 0.55],
            max_iterations: 30,
            use_depth: true,
            refine_edge_weight: ServoParams::default().refine_edge_weight,
            depth_match: ServoParams::default().depth_match,
            estimate_joints: false,
            reinit_after: 5,
            fusion_time_s: 2.0,
            intrinsics: IntrinsicsSource::Frame,
            keypoints: true,
            keypoint_database: None,
        }
    }
}

/// `[camera]`: the RGB-D camera. glance-sim renders with these intrinsics from this mount (and
/// publishes the intrinsics in every frame); glanced's tracker uses the intrinsics when
/// `pose.intrinsics = "camera"`, but never the mount (its guess is `pose.camera_eye`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSection {
    /// Focal length in x, px.
    pub fx: f64,
    /// Focal length in y, px.
    pub fy: f64,
    /// Principal point x, px.
    pub cx: f64,
    /// Principal point y, px.
    pub cy: f64,
    /// Image width, px (at most 640).
    pub width: u32,
    /// Image height, px (at most 480).
    pub height: u32,
    /// Where the simulated camera is, robot base frame, m.
    pub eye: [f64; 3],
    /// The point the simulated camera looks at, robot base frame, m.
    pub target: [f64; 3],
}

impl Default for CameraSection {
    /// A Kinect v1 at 640×480, 1.5 m from the robot, looking at its workspace.
    fn default() -> Self {
        let k = crate::render::PinholeCamera::kinect_640x480();
        Self {
            fx: f64::from(k.fx),
            fy: f64::from(k.fy),
            cx: f64::from(k.cx),
            cy: f64::from(k.cy),
            width: k.width,
            height: k.height,
            eye: [1.5, 0.9, 1.1],
            target: [0.1, 0.0, 0.55],
        }
    }
}

impl CameraSection {
    /// The intrinsics as glance frames carry them.
    pub fn intrinsics(&self) -> CameraIntrinsics {
        CameraIntrinsics {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
            width: self.width,
            height: self.height,
        }
    }
}

/// The simulator's scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum SimScenario {
    /// Grasp, lift, transport, pour until the box rotates in the hand, release (6.2 s, repeats).
    #[default]
    Manipulate,
    /// Hold a constant wrench (`[sim.hold]`) at a fixed grasp.
    Hold,
    /// Play paper B's training actions of one kind (`[sim.training]`), each a grasp of its
    /// own, then stop: what a recording for `glance slip train --slides/--pushes` holds.
    Training,
}

/// `[sim.training]`: the training scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingSection {
    /// The action played: slide (f_slip), push or rotate (τ_slip).
    pub action: crate::slip::TrainingAction,
    /// Number of actions, at grasp positions spread along the box.
    pub count: usize,
    /// Commanded grip force, N.
    pub grip_force: f64,
}

impl Default for TrainingSection {
    fn default() -> Self {
        Self {
            action: crate::slip::TrainingAction::Slide,
            count: 14,
            grip_force: 12.0,
        }
    }
}

/// `[sim.hold]`: the hold scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoldSection {
    /// Hand-frame wrench fx, fy, fz, tx, ty, tz in N and N·m.
    pub wrench: [f64; 6],
    /// Grasp position along the box, m.
    pub grasp_x: f64,
    /// Grip force, N.
    pub grip_force: f64,
}

impl Default for HoldSection {
    fn default() -> Self {
        Self {
            wrench: [0.0; 6],
            grasp_x: 0.12,
            grip_force: 12.0,
        }
    }
}

/// `[sim]`: the simulated hand, wrist sensor, arm and camera (glance-sim).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSection {
    /// Scenario to play.
    pub scenario: SimScenario,
    /// Sensor noise, bias, drift and quantisation (false: an ideal sensor).
    pub noise: bool,
    /// Seed of the sensor and camera noise.
    pub seed: u64,
    /// Wrench (and joint state) rate, Hz.
    pub wrench_rate_hz: f64,
    /// Grasp-state rate, Hz (grasp states also go out on every change).
    pub grasp_rate_hz: f64,
    /// Fault injection: make every n-th wrench sample NaN (0: never).
    pub nan_every: u64,
    /// Also stream RGB-D frames (30 Hz) and the true camera pose.
    pub camera: bool,
    /// Encoder noise σ of the published joint states, rad.
    pub encoder_noise: f64,
    /// Encoder bias of the published joint states, rad.
    pub encoder_bias: f64,
    /// The hold scenario.
    pub hold: HoldSection,
    /// The training scenario.
    pub training: TrainingSection,
}

impl Default for SimSection {
    fn default() -> Self {
        Self {
            scenario: SimScenario::Manipulate,
            noise: true,
            seed: 1,
            wrench_rate_hz: 650.0,
            grasp_rate_hz: 50.0,
            nan_every: 0,
            camera: false,
            encoder_noise: 0.0005,
            encoder_bias: 0.0,
            hold: HoldSection::default(),
            training: TrainingSection::default(),
        }
    }
}

/// `[touch]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TouchSection {
    /// How the next touch is chosen: `ordered` (maximum variance), `random`, `exhaustive`.
    pub strategy: Strategy,
    /// Seed of the random strategy.
    pub seed: u64,
    /// Register each view after a touch to the first one (ICP) and move the touch into the
    /// first view's frame; off, contacts are integrated as they come.
    pub register: bool,
    /// Reference library for category scores (`glance experiment touch` writes one).
    pub references: Option<PathBuf>,
    /// If set, after every update write `model.ply` (mesh with the variance per vertex),
    /// `visual.csv` and `tactile.csv` (the model's points, first view's frame) here.
    pub snapshot_dir: Option<PathBuf>,
    /// `[touch.exploration]`: surface, planner, descriptor and ICP parameters.
    pub exploration: ExplorationParams,
}

impl Default for TouchSection {
    fn default() -> Self {
        Self {
            strategy: Strategy::Ordered,
            seed: 1,
            register: true,
            references: None,
            snapshot_dir: None,
            exploration: ExplorationParams::default(),
        }
    }
}

/// `[gate]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GateSection {
    /// The trained gate model (`glance experiment gate` writes `gate-model.json`). Required by
    /// glance-gated, here or with `--model`.
    pub model: Option<PathBuf>,
    /// Acceptance threshold on p(task succeeds), overriding each task's trained threshold.
    pub threshold: Option<f64>,
    /// How long the server sleeps when no query is waiting (µs): the worst-case added
    /// latency of a query.
    pub idle_poll_us: u64,
}

impl Default for GateSection {
    fn default() -> Self {
        Self {
            model: None,
            threshold: None,
            idle_poll_us: 200,
        }
    }
}

/// The whole configuration file, with documented defaults for every key.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GlanceConfig {
    /// `[ipc]`.
    pub ipc: IpcSection,
    /// `[slip]`.
    pub slip: SlipSection,
    /// `[rt]`: real-time set-up of glanced's slip loop.
    pub rt: RtRequest,
    /// `[pose]`.
    pub pose: PoseSection,
    /// `[camera]`.
    pub camera: CameraSection,
    /// `[sim]`.
    pub sim: SimSection,
    /// `[touch]`.
    pub touch: TouchSection,
    /// `[gate]`.
    pub gate: GateSection,
}

/// `glanced`'s configuration: the whole file (the name predates the shared file).
pub type GlancedConfig = GlanceConfig;

impl GlanceConfig {
    /// Reads `path` and validates every section (what `glance config check` accepts).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::load_for(path, Process::All)
    }

    /// Reads `path` for `process`: the whole file must be well-formed (no unknown sections or
    /// keys, no wrong types); the values of `process`'s own sections must be valid. Relative
    /// paths in the file are made relative to the file's folder.
    pub fn load_for(path: &Path, process: Process) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.into(),
            source,
        })?;
        let checked = check(&text, path.parent().unwrap_or(Path::new(".")), process);
        if checked.diagnostics.is_empty() {
            Ok(checked.config)
        } else {
            Err(ConfigError::Invalid {
                path: path.into(),
                diagnostics: checked.diagnostics,
            })
        }
    }

    /// Parses config text and validates every section; `path` names the file in messages and
    /// its folder is the base of relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let checked = check(text, path.parent().unwrap_or(Path::new(".")), Process::All);
        if checked.diagnostics.is_empty() {
            Ok(checked.config)
        } else {
            Err(ConfigError::Invalid {
                path: path.into(),
                diagnostics: checked.diagnostics,
            })
        }
    }

    /// Checks the values of `process`'s sections again, after command-line overrides;
    /// `origin` names where they came from in the message.
    pub fn validate_for(&self, process: Process, origin: &Path) -> Result<(), ConfigError> {
        let issues = self.issues(process.sections());
        if issues.is_empty() {
            Ok(())
        } else {
            Err(ConfigError::Values {
                origin: origin.display().to_string(),
                issues,
            })
        }
    }

    /// Checks every value (of every section).
    pub fn validate(&self, origin: &Path) -> Result<(), ConfigError> {
        self.validate_for(Process::All, origin)
    }

    /// The validated service prefix (the default prefix if `ipc.prefix` is invalid, which
    /// validation reports).
    pub fn prefix(&self) -> ServicePrefix {
        ServicePrefix::new(&self.ipc.prefix).unwrap_or_default()
    }

    /// The sensor's accepted range.
    pub fn wrench_limits(&self) -> WrenchLimits {
        WrenchLimits {
            force: self.slip.sensor.force_limit,
            torque: self.slip.sensor.torque_limit,
        }
    }

    /// The sensor mount.
    pub fn mount(&self) -> SensorMount {
        SensorMount {
            hand_from_sensor: self.slip.sensor.hand_from_sensor,
            sensor_in_hand: self.slip.sensor.sensor_in_hand,
        }
    }

    /// The slip loop's real-time request: `rt.priority = 0` asks for no `SCHED_FIFO`.
    pub fn rt_request(&self) -> RtRequest {
        RtRequest {
            priority: self.rt.priority.filter(|p| *p != 0),
            ..self.rt.clone()
        }
    }

    /// The documented defaults as TOML (`--print-config`, `glance config defaults`).
    pub fn default_toml() -> String {
        defaults_toml()
    }

    /// Makes the relative paths of the file relative to `base` (the file's folder).
    fn resolve_paths(&mut self, base: &Path) {
        let fix = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        };
        self.slip.model.iter_mut().for_each(fix);
        self.pose.urdf.iter_mut().for_each(fix);
        self.pose.package_path.iter_mut().for_each(fix);
        self.pose.keypoint_database.iter_mut().for_each(fix);
        self.touch.references.iter_mut().for_each(fix);
        self.touch.snapshot_dir.iter_mut().for_each(fix);
        self.gate.model.iter_mut().for_each(fix);
    }
}

#[cfg(test)]
mod tests;
