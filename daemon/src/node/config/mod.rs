//! `glanced` configuration: a TOML file parsed in two stages — raw, validated values with
//! their defaults, then the settings the loops are built from.

use std::path::{Path, PathBuf};

use glance_ipc::{ServicePrefix, WrenchLimits};
use serde::{Deserialize, Serialize};

use crate::rt::RtRequest;
use crate::slip::SensorMount;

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
    /// Not valid TOML, an unknown key or a value of the wrong type; the message names the line.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What and where.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{path}: `{field}`: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key.
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// Reads the TOML file `path` into `T`: an unreadable file, bad TOML, an unknown key or a
/// wrong type is an error naming the file (and, from the TOML parser, the line).
pub(crate) fn read_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.into(),
        source,
    })?;
    toml::from_str(&text).map_err(|e| ConfigError::Parse {
        path: path.into(),
        message: e.to_string().trim_end().replace('\n', "\n  "),
    })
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

/// `[pose]`: the robot pose tracker (virtual visual servoing on the camera stream).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseSection {
    /// Run the tracker on `camera/rgbd`, publishing `pose/estimate`.
    pub enabled: bool,
    /// Robot description (default: the embedded robot); relative to the config file.
    pub urdf: Option<PathBuf>,
    /// Folders holding ROS packages, for `package://` mesh paths.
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
    /// Estimate joint-angle corrections as well.
    pub estimate_joints: bool,
    /// Frames in a row without convergence before the estimate is reset to the guess.
    pub reinit_after: u32,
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
            estimate_joints: false,
            reinit_after: 5,
        }
    }
}

/// The whole `glanced` configuration, with documented defaults for every key.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GlancedConfig {
    /// `[ipc]`.
    pub ipc: IpcSection,
    /// `[slip]`.
    pub slip: SlipSection,
    /// `[rt]`: real-time set-up of the slip loop.
    pub rt: RtRequest,
    /// `[pose]`.
    pub pose: PoseSection,
}

impl GlancedConfig {
    /// Reads and validates a config file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.into(),
            source,
        })?;
        let mut cfg = Self::parse(&text, path)?;
        if let Some(m) = &cfg.slip.model
            && m.is_relative()
        {
            let base = path.parent().unwrap_or(Path::new("."));
            cfg.slip.model = Some(base.join(m));
        }
        if let Some(u) = &cfg.pose.urdf
            && u.is_relative()
        {
            let base = path.parent().unwrap_or(Path::new("."));
            cfg.pose.urdf = Some(base.join(u));
        }
        Ok(cfg)
    }

    /// Parses and validates config text; `path` is used in messages only.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let cfg: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.into(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
        cfg.validate(path)?;
        Ok(cfg)
    }

    /// Checks every value; the error names the key.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let bad = |field: &str, message: String| {
            Err(ConfigError::Invalid {
                path: path.into(),
                field: field.into(),
                message,
            })
        };
        if let Err(e) = ServicePrefix::new(&self.ipc.prefix) {
            return bad("ipc.prefix", e.to_string());
        }
        let s = &self.slip;
        if !(s.rate_hz.is_finite() && (1.0..=10_000.0).contains(&s.rate_hz)) {
            return bad(
                "slip.rate_hz",
                format!("must be in 1..=10000 Hz, found {}", s.rate_hz),
            );
        }
        if !(s.stale_periods.is_finite() && s.stale_periods >= 1.0) {
            return bad(
                "slip.stale_periods",
                format!("must be ≥ 1, found {}", s.stale_periods),
            );
        }
        if !(s.grasp_timeout_ms.is_finite() && s.grasp_timeout_ms > 0.0) {
            return bad(
                "slip.grasp_timeout_ms",
                format!("must be > 0, found {}", s.grasp_timeout_ms),
            );
        }
        for (name, v) in [
            ("slip.sensor.force_limit", s.sensor.force_limit),
            ("slip.sensor.torque_limit", s.sensor.torque_limit),
        ] {
            if v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return bad(name, format!("every limit must be positive, found {v:?}"));
            }
        }
        let r = s.sensor.hand_from_sensor;
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| r[i][k] * r[j][k]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                if !dot.is_finite() || (dot - want).abs() > 1e-6 {
                    return bad(
                        "slip.sensor.hand_from_sensor",
                        "must be a rotation matrix (orthonormal rows)".into(),
                    );
                }
            }
        }
        if s.sensor.sensor_in_hand.iter().any(|v| !v.is_finite()) {
            return bad("slip.sensor.sensor_in_hand", "must be finite".into());
        }
        let p = &self.pose;
        if p.camera_eye
            .iter()
            .chain(&p.camera_target)
            .any(|v| !v.is_finite())
            || p.camera_eye == p.camera_target
        {
            return bad(
                "pose.camera_eye",
                "camera_eye and camera_target must be finite and distinct".into(),
            );
        }
        if !(p.simplify_mm.is_finite() && p.simplify_mm >= 0.0) {
            return bad(
                "pose.simplify_mm",
                format!("must be ≥ 0, found {}", p.simplify_mm),
            );
        }
        if !(1..=500).contains(&p.max_iterations) {
            return bad(
                "pose.max_iterations",
                format!("must be 1..=500, found {}", p.max_iterations),
            );
        }
        if p.reinit_after == 0 {
            return bad("pose.reinit_after", "must be ≥ 1".into());
        }
        if let Some(p) = self.rt.priority
            && !(1..=99).contains(&p)
        {
            return bad(
                "rt.priority",
                format!("SCHED_FIFO priority must be 1..=99, found {p}"),
            );
        }
        Ok(())
    }

    /// The validated service prefix.
    pub fn prefix(&self) -> ServicePrefix {
        ServicePrefix::new(&self.ipc.prefix).expect("validated")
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

    /// The default configuration as commented TOML, for `glanced --print-config`.
    pub fn default_toml() -> String {
        let body = toml::to_string(&Self::default()).expect("config serialises");
        format!(
            "# glanced configuration; every key is optional and shown with its default.\n{body}"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip() {
        let text = GlancedConfig::default_toml();
        let cfg = GlancedConfig::parse(&text, Path::new("d.toml")).unwrap();
        assert_eq!(cfg, GlancedConfig::default());
        assert_eq!(cfg.slip.rate_hz, 650.0);
    }

    #[test]
    fn errors_name_the_file_and_the_line_or_key() {
        let p = Path::new("glance.toml");
        let e = GlancedConfig::parse("[slip]\nrate_hz = \"fast\"\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("glance.toml") && e.contains("line 2"), "{e}");
        let e = GlancedConfig::parse("[slip]\nrat_hz = 650.0\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rat_hz") && e.contains("line 2"), "{e}");
        let e = GlancedConfig::parse("[slip]\nrate_hz = 0.0\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`slip.rate_hz`"), "{e}");
        let e = GlancedConfig::parse("[ipc]\nprefix = \"a b\"\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`ipc.prefix`"), "{e}");
        let e = GlancedConfig::parse("[rt]\npriority = 120\nlock_memory = true\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`rt.priority`"), "{e}");
        let e = GlancedConfig::parse(
            "[slip.sensor]\nhand_from_sensor = [[2.0,0,0],[0,1,0],[0,0,1]]\n",
            p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("hand_from_sensor"), "{e}");
        let e = GlancedConfig::parse(
            "[pose]\ncamera_eye = [0, 0, 0]\ncamera_target = [0, 0, 0]\n",
            p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("`pose.camera_eye`"), "{e}");
    }
}
