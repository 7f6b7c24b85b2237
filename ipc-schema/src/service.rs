use iceoryx2::prelude::ServiceName;

use crate::ProcessKind;

/// Prefix used when none is configured.
pub const DEFAULT_PREFIX: &str = "glance";

/// Error for a service prefix that iceoryx2 cannot use.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ServicePrefixError {
    /// The prefix is empty.
    #[error("service prefix is empty")]
    Empty,
    /// The prefix contains a character outside `[A-Za-z0-9_.-/]`, or starts or ends with `/`.
    #[error(
        "service prefix {prefix:?} may only contain letters, digits, '_', '-', '.' and inner '/'"
    )]
    BadCharacter {
        /// The rejected prefix.
        prefix: String,
    },
    /// The prefix is longer than 64 bytes.
    #[error("service prefix {prefix:?} is longer than 64 bytes")]
    TooLong {
        /// The rejected prefix.
        prefix: String,
    },
}

/// A validated service prefix; two glance instances with different prefixes never see each
/// other's services.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServicePrefix(String);

impl ServicePrefix {
    /// Validates `prefix`.
    pub fn new(prefix: &str) -> Result<Self, ServicePrefixError> {
        if prefix.is_empty() {
            return Err(ServicePrefixError::Empty);
        }
        if prefix.len() > 64 {
            return Err(ServicePrefixError::TooLong {
                prefix: prefix.into(),
            });
        }
        let ok_chars = prefix
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '/'));
        if !ok_chars || prefix.starts_with('/') || prefix.ends_with('/') || prefix.contains("//") {
            return Err(ServicePrefixError::BadCharacter {
                prefix: prefix.into(),
            });
        }
        Ok(Self(prefix.into()))
    }

    /// The prefix as written.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl Default for ServicePrefix {
    fn default() -> Self {
        Self(DEFAULT_PREFIX.into())
    }
}

impl std::fmt::Display for ServicePrefix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The leaf of each service's name: the part after the prefix.
pub mod leaf {
    /// `ft/wrench`.
    pub const WRENCH: &str = "ft/wrench";
    /// `grasp/state`.
    pub const GRASP: &str = "grasp/state";
    /// `slip/state`.
    pub const SLIP: &str = "slip/state";
    /// `slip/stats`.
    pub const SLIP_STATS: &str = "slip/stats";
    /// `joints/state`.
    pub const JOINTS: &str = "joints/state";
    /// `camera/rgbd`.
    pub const RGBD: &str = "camera/rgbd";
    /// `sim/camera_truth`.
    pub const CAMERA_TRUTH: &str = "sim/camera_truth";
    /// `pose/estimate`.
    pub const POSE: &str = "pose/estimate";
    /// `touch/cloud`.
    pub const OBJECT_CLOUD: &str = "touch/cloud";
    /// `tactile/contacts`.
    pub const TACTILE: &str = "tactile/contacts";
    /// `touch/action`.
    pub const TOUCH_ACTION: &str = "touch/action";
    /// `touch/shape`.
    pub const TOUCH_SHAPE: &str = "touch/shape";
    /// `gate/grasp`.
    pub const GATE: &str = "gate/grasp";
    /// `gate/verdicts`.
    pub const GATE_VERDICTS: &str = "gate/verdicts";
}

/// The names of all glance services under one prefix.
///
/// Each data service (publish–subscribe) has an event service of the same name, on which the
/// publisher notifies after every sample so that subscribers can sleep until data arrives.
/// iceoryx2 keys services by name *and* messaging pattern, so the two do not collide.
#[derive(Debug, Clone)]
pub struct ServiceNames {
    prefix: ServicePrefix,
}

impl ServiceNames {
    /// Service names under `prefix`.
    pub fn new(prefix: ServicePrefix) -> Self {
        Self { prefix }
    }

    /// The prefix.
    pub fn prefix(&self) -> &ServicePrefix {
        &self.prefix
    }

    fn name(&self, leaf: &str) -> ServiceName {
        let full = format!("{}/{}", self.prefix.as_str(), leaf);
        // The prefix is validated and the leaves are constants, so this cannot fail.
        ServiceName::new(&full).expect("validated prefix yields a valid service name")
    }

    /// Wrist force/torque samples, [`crate::WrenchSample`], 650 Hz.
    pub fn wrench(&self) -> ServiceName {
        self.name(leaf::WRENCH)
    }

    /// Grasp state, [`crate::GraspState`], on change and at a low rate.
    pub fn grasp(&self) -> ServiceName {
        self.name(leaf::GRASP)
    }

    /// Slip state, [`crate::SlipState`], one per slip-loop tick.
    pub fn slip(&self) -> ServiceName {
        self.name(leaf::SLIP)
    }

    /// Statistics of the slip loop, [`crate::LoopStatistics`], 1 Hz.
    pub fn slip_stats(&self) -> ServiceName {
        self.name(leaf::SLIP_STATS)
    }

    /// Joint states of the arm and hand, [`crate::JointState`], 650 Hz.
    pub fn joints(&self) -> ServiceName {
        self.name(leaf::JOINTS)
    }

    /// RGB-D frames, [`crate::RgbdFrame`], 30 Hz.
    pub fn rgbd(&self) -> ServiceName {
        self.name(leaf::RGBD)
    }

    /// The simulator's true camera pose, [`crate::CameraPoseTruth`], for evaluation only.
    pub fn camera_truth(&self) -> ServiceName {
        self.name(leaf::CAMERA_TRUTH)
    }

    /// Camera-to-robot pose estimates, [`crate::PoseEstimate`], one per processed frame.
    pub fn pose(&self) -> ServiceName {
        self.name(leaf::POSE)
    }

    /// Segmented object point clouds, [`crate::ObjectCloud`], one per view.
    pub fn object_cloud(&self) -> ServiceName {
        self.name(leaf::OBJECT_CLOUD)
    }

    /// Tactile contacts of each touch, [`crate::TactileContacts`].
    pub fn tactile(&self) -> ServiceName {
        self.name(leaf::TACTILE)
    }

    /// The next touch, [`crate::TouchAction`], after each model update.
    pub fn touch_action(&self) -> ServiceName {
        self.name(leaf::TOUCH_ACTION)
    }

    /// The object model's summary, [`crate::ShapeSummary`], after each model update.
    pub fn touch_shape(&self) -> ServiceName {
        self.name(leaf::TOUCH_SHAPE)
    }

    /// Task gating, request–response: [`crate::GraspQuery`] → [`crate::GraspVerdict`].
    pub fn gate(&self) -> ServiceName {
        self.name(leaf::GATE)
    }

    /// Every verdict of task gating, [`crate::GraspVerdict`], published beside the
    /// request–response service so that recorders and monitors see them.
    pub fn gate_verdicts(&self) -> ServiceName {
        self.name(leaf::GATE_VERDICTS)
    }

    /// Health reports of one process, [`crate::ProcessHealth`], every
    /// [`crate::health::HEALTH_PERIOD_NS`].
    pub fn health(&self, process: crate::ProcessKind) -> ServiceName {
        self.name(&format!("health/{}", process.name()))
    }

    /// Every service name with the message type it carries, for tools that list services.
    pub fn all(&self) -> Vec<(ServiceName, &'static str)> {
        vec![
            (self.wrench(), "glance::WrenchSample"),
            (self.grasp(), "glance::GraspState"),
            (self.slip(), "glance::SlipState"),
            (self.slip_stats(), "glance::LoopStatistics"),
            (self.joints(), "glance::JointState"),
            (self.rgbd(), "glance::RgbdFrame"),
            (self.camera_truth(), "glance::CameraPoseTruth"),
            (self.pose(), "glance::PoseEstimate"),
            (self.object_cloud(), "glance::ObjectCloud"),
            (self.tactile(), "glance::TactileContacts"),
            (self.touch_action(), "glance::TouchAction"),
            (self.touch_shape(), "glance::ShapeSummary"),
            (self.gate(), "glance::GraspQuery -> glance::GraspVerdict"),
            (self.gate_verdicts(), "glance::GraspVerdict"),
            (self.health(ProcessKind::Glanced), "glance::ProcessHealth"),
            (self.health(ProcessKind::Touchd), "glance::ProcessHealth"),
            (self.health(ProcessKind::Gated), "glance::ProcessHealth"),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefix_rules() {
        assert!(ServicePrefix::new("glance").is_ok());
        assert!(ServicePrefix::new("lab/arm-2").is_ok());
        assert_eq!(ServicePrefix::new(""), Err(ServicePrefixError::Empty));
        assert!(matches!(
            ServicePrefix::new("a b"),
            Err(ServicePrefixError::BadCharacter { .. })
        ));
        assert!(matches!(
            ServicePrefix::new("/a"),
            Err(ServicePrefixError::BadCharacter { .. })
        ));
        assert!(matches!(
            ServicePrefix::new(&"x".repeat(65)),
            Err(ServicePrefixError::TooLong { .. })
        ));
    }

    #[test]
    fn names_are_under_the_prefix() {
        let names = ServiceNames::new(ServicePrefix::new("inst-a").unwrap());
        assert_eq!(names.slip().as_str(), "inst-a/slip/state");
        assert_eq!(names.wrench().as_str(), "inst-a/ft/wrench");
    }
}
