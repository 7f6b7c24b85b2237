//! The glance wire format.
//!
//! Every message exchanged between glance processes is a fixed-size `#[repr(C)]` type with an
//! explicit iceoryx2 `#[type_name]`, so a publisher and a subscriber built from different
//! compilers (or a C client) agree on the layout. This crate holds no algorithms: only the
//! message types, their validation and the service names.
//!
//! Every message starts with a [`Header`] (sequence number, monotonic stamps, schema version).

#![warn(missing_docs)]

mod header;
pub mod qos;
mod service;
mod slip;
mod stats;
mod validate;

pub use header::{Header, SCHEMA_VERSION};
pub use service::{ServiceNames, ServicePrefix, ServicePrefixError, DEFAULT_PREFIX};
pub use slip::{GraspState, Pose, SlipMode, SlipState, SlipStatus, WrenchSample, MAX_GRASP_FEATURES};
pub use stats::{LatenessHistogram, LoopStatistics, RtGrant, HISTOGRAM_BINS, HISTOGRAM_BIN_NS};
pub use validate::{InvalidSample, WrenchLimits};
