//! The glance wire format.
//!
//! Every message exchanged between glance processes is a fixed-size `#[repr(C)]` type with an
//! explicit iceoryx2 `#[type_name]`, so a publisher and a subscriber built from different
//! compilers (or a C client) agree on the layout. This crate holds no algorithms: only the
//! message types, their validation and the service names.
//!
//! Every message starts with a [`Header`] (sequence number, monotonic stamps, schema version).

#![warn(missing_docs)]

mod camera;
mod checks;
mod gate;
mod header;
pub mod health;
mod pose;
pub mod qos;
mod service;
mod slip;
mod stats;
mod touch;
mod validate;

pub use camera::{
    CameraIntrinsics, CameraPoseTruth, JointState, MAX_IMAGE_HEIGHT, MAX_IMAGE_WIDTH, MAX_JOINTS,
    RgbdFrame,
};
pub use gate::{
    GRASP_FEATURE_LAYOUT, GRASP_FEATURES, GateStage, GateTask, GateVerdict, GraspQuery,
    GraspVerdict, PLANNED_FEATURES, PLANNED_GROUPS,
};
pub use header::{Header, SCHEMA_VERSION};
pub use health::{InputFlags, InputHealth, ProcessHealth, ProcessKind};
pub use pose::{PoseEstimate, PoseStatus};
pub use service::{DEFAULT_PREFIX, ServiceNames, ServicePrefix, ServicePrefixError, leaf};
pub use slip::{
    GraspState, MAX_GRASP_FEATURES, Pose, SlipMode, SlipState, SlipStatus, WrenchSample,
};
pub use stats::{HISTOGRAM_BIN_NS, HISTOGRAM_BINS, LatenessHistogram, LoopStatistics, RtGrant};
pub use touch::{
    MAX_CATEGORIES, MAX_CLOUD_POINTS, MAX_TACTILE_CELLS, ObjectCloud, ShapeStatus, ShapeSummary,
    TactileCell, TactileContacts, TouchAction, TouchActionStatus, TouchStrategy, ZERNIKE_NORMS,
};
pub use validate::{InvalidSample, Validate, WrenchLimits};
