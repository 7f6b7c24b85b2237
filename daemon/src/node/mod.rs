//! The IPC shell: configuration, signal handling and the loops that connect the algorithms to
//! iceoryx2 services.

pub mod config;
pub mod daemon;
pub mod gated;
pub mod health;
pub mod offline;
pub mod pose_core;
pub mod pose_loop;
pub mod process;
pub mod publication;
pub mod signals;
pub mod slip_loop;
pub mod touchd;

pub use config::{
    CameraSection, ConfigError, GateSection, GlanceConfig, GlancedConfig, PoseSection, Process,
    SimSection, TouchSection,
};
pub use publication::{Publication, PublicationError};
pub use slip_loop::{SlipLoop, SlipLoopError, SlipLoopSettings};
