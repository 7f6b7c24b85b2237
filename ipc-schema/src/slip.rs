use iceoryx2::prelude::ZeroCopySend;

use crate::Header;

/// Most grasp features a [`GraspState`] can carry.
pub const MAX_GRASP_FEATURES: usize = 8;

/// One wrist force/torque sample, in the sensor frame, SI units (N, N·m).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::WrenchSample")]
pub struct WrenchSample {
    /// Common header; `source_stamp_ns` is the sensor's sampling time.
    pub header: Header,
    /// Force (x, y, z), N.
    pub force: [f64; 3],
    /// Torque (x, y, z), N·m.
    pub torque: [f64; 3],
}

/// A rigid pose: position and unit quaternion (x, y, z, w).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("glance::Pose")]
pub struct Pose {
    /// Position, m.
    pub position: [f64; 3],
    /// Orientation as a unit quaternion (x, y, z, w).
    pub orientation: [f64; 4],
}

impl Default for Pose {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            orientation: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

/// What the hand holds and how: the input features of the slip model.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::GraspState")]
pub struct GraspState {
    /// Common header.
    pub header: Header,
    /// Identifier of the grasped object; 0 when nothing is grasped.
    pub object_id: u32,
    /// 1 while an object is held, 0 otherwise.
    pub grasped: u32,
    /// Pose of the hand frame H in the object frame O (paper B, Fig. 5).
    pub hand_in_object: Pose,
    /// Commanded grip (normal) force, N.
    pub grip_force: f64,
    /// Finger joint angles or other extra features, rad; `n_extra` of them are valid.
    pub extra: [f64; MAX_GRASP_FEATURES],
    /// Number of valid entries in `extra`.
    pub n_extra: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

/// How a grasp is predicted to fail when the load grows (paper B, Section IV).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum SlipMode {
    /// No prediction (no model, no grasp or stale input).
    #[default]
    Unknown = 0,
    /// The tangential force dominates: the object would translate in the y_H–z_H plane.
    Translation = 1,
    /// The normal torque dominates: the object would rotate about x_H.
    Rotation = 2,
}

impl SlipMode {
    /// Decodes the wire value; unknown values map to [`SlipMode::Unknown`].
    pub fn from_u32(v: u32) -> Self {
        match v {
            1 => Self::Translation,
            2 => Self::Rotation,
            _ => Self::Unknown,
        }
    }

    /// Lower-case name, as printed by the CLI.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Unknown => "unknown",
            Self::Translation => "translation",
            Self::Rotation => "rotation",
        }
    }
}

/// Status flags of a [`SlipState`]. `0` means a fresh, valid, in-range estimate.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("glance::SlipStatus")]
pub struct SlipStatus(pub u32);

impl SlipStatus {
    /// No wrench sample within two loop periods: margin and wrench are not fresh.
    pub const STALE_WRENCH: u32 = 1 << 0;
    /// No grasp state received yet, or nothing is grasped.
    pub const NO_GRASP: u32 = 1 << 1;
    /// The daemon runs without a slip model.
    pub const NO_MODEL: u32 = 1 << 2;
    /// The newest wrench sample was rejected (NaN, infinite, out of range or wrong schema).
    pub const REJECTED_INPUT: u32 = 1 << 3;
    /// The measured wrench lies beyond the lower-bound boundary: slip is predicted.
    pub const BEYOND_BOUNDARY: u32 = 1 << 4;
    /// The grasp features lie where the GP is uncertain (lower bound ≤ 0 or far from data).
    pub const UNCERTAIN_MODEL: u32 = 1 << 5;
    /// The grasp state is older than the configured limit.
    pub const STALE_GRASP: u32 = 1 << 6;
    /// Every defined flag.
    pub const ALL: u32 = (1 << 7) - 1;

    /// Every flag with its name, for printing.
    pub const NAMES: [(u32, &'static str); 7] = [
        (Self::STALE_WRENCH, "STALE"),
        (Self::NO_GRASP, "NO_GRASP"),
        (Self::NO_MODEL, "NO_MODEL"),
        (Self::REJECTED_INPUT, "REJECTED_INPUT"),
        (Self::BEYOND_BOUNDARY, "BEYOND_BOUNDARY"),
        (Self::UNCERTAIN_MODEL, "UNCERTAIN_MODEL"),
        (Self::STALE_GRASP, "STALE_GRASP"),
    ];

    /// Whether `flag` is set.
    pub fn has(self, flag: u32) -> bool {
        self.0 & flag != 0
    }

    /// Whether the margin may be trusted: fresh wrench, grasp and model, input accepted.
    pub fn is_fresh(self) -> bool {
        const NOT_FRESH: u32 = SlipStatus::STALE_WRENCH
            | SlipStatus::NO_GRASP
            | SlipStatus::NO_MODEL
            | SlipStatus::REJECTED_INPUT
            | SlipStatus::STALE_GRASP;
        self.0 & NOT_FRESH == 0
    }

    /// Names of the set flags, `OK` when none is set.
    pub fn names(self) -> Vec<&'static str> {
        let v: Vec<_> = Self::NAMES
            .iter()
            .filter(|(f, _)| self.has(*f))
            .map(|(_, n)| *n)
            .collect();
        if v.is_empty() { vec!["OK"] } else { v }
    }
}

/// The slip boundary of the current grasp and the margin of the measured wrench to it
/// (paper B, Eq. 9–10), one per slip-loop tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::SlipState")]
pub struct SlipState {
    /// Common header; `source_stamp_ns` is the source stamp of the wrench used.
    pub header: Header,
    /// Sequence number of the wrench sample used.
    pub wrench_seq: u64,
    /// Sequence number of the grasp state used.
    pub grasp_seq: u64,
    /// GP mean of the maximum static friction force f_slip, N.
    pub f_slip_mean: f64,
    /// Lower 2σ bound of f_slip, N: the stability boundary.
    pub f_slip_lower: f64,
    /// GP mean of the maximum static friction torque τ_slip, N·m.
    pub tau_slip_mean: f64,
    /// Lower 2σ bound of τ_slip, N·m.
    pub tau_slip_lower: f64,
    /// Measured tangential force |f| in the y_H–z_H plane, N.
    pub f_t: f64,
    /// Measured torque about the normal x_H, absolute value, N·m.
    pub tau_n: f64,
    /// Normalised margin `1 − (f_t/f_slip_lower + τ_n/τ_slip_lower)`: 1 unloaded, 0 on the
    /// linear boundary (Eq. 10), negative beyond it.
    pub margin: f64,
    /// Predicted slip mode, a [`SlipMode`] as `u32`.
    pub mode: u32,
    /// Status flags, see [`SlipStatus`].
    pub status: SlipStatus,
}

impl SlipState {
    /// The decoded slip mode.
    pub fn slip_mode(&self) -> SlipMode {
        SlipMode::from_u32(self.mode)
    }
}
