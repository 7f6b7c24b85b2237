//! The robot pose service: camera-to-robot estimates by virtual visual servoing.

use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, MAX_JOINTS, Pose};

/// Flags of a [`PoseEstimate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PoseStatus;

impl PoseStatus {
    /// The servoing converged on this frame.
    pub const CONVERGED: u32 = 1;
    /// The estimate was reset to the configured initial guess before this frame (divergence).
    pub const REINITIALISED: u32 = 2;
    /// Too few features matched: the pose is the last good one, not this frame's.
    pub const LOST: u32 = 4;
    /// No joint state was available: the tracker used the robot's home configuration.
    pub const NO_JOINTS: u32 = 8;
    /// The frame was unusable (wrong size or schema).
    pub const BAD_FRAME: u32 = 16;
    /// Every defined flag.
    pub const ALL: u32 = 31;
}

/// One camera frame's pose estimate.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::PoseEstimate")]
pub struct PoseEstimate {
    /// Common header: `source_stamp_ns` is the camera frame's source stamp.
    pub header: Header,
    /// Sequence number of the camera frame this estimate is for.
    pub frame_seq: u64,
    /// Camera optical frame (x right, y down, z forward) in the robot base frame.
    pub camera_in_base: Pose,
    /// [`PoseStatus`] flags.
    pub status: u32,
    /// Joints in `joint_corrections`.
    pub n_joints: u32,
    /// Estimated corrections to the measured joint angles, rad or m (zero unless joint
    /// estimation is on).
    pub joint_corrections: [f64; MAX_JOINTS],
    /// Robust RMS residual at the end, px.
    pub residual_px: f64,
    /// Matches within the robust threshold over all matches.
    pub inlier_ratio: f64,
    /// Servoing iterations run.
    pub iterations: u32,
    /// Edge matches in the last iteration.
    pub edge_matches: u32,
    /// Depth matches in the last iteration.
    pub depth_matches: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Camera frames skipped so far because one arrived while another was being processed.
    pub frames_skipped: u64,
    /// Time spent on this frame, ns.
    pub compute_ns: u64,
}
