//! The IPC shell: configuration, signal handling and the loops that connect the algorithms to
//! iceoryx2 services.

pub mod config;
pub mod daemon;
pub mod gate_config;
pub mod gated;
pub mod offline;
pub mod pose_loop;
pub mod process;
pub mod publication;
pub mod signals;
pub mod slip_loop;
pub mod touch_config;
pub mod touchd;

pub use config::{ConfigError, GlancedConfig, PoseSection};
pub use gate_config::{GateSection, GatedConfig};
pub use publication::{Publication, PublicationError};
pub use slip_loop::{SlipLoop, SlipLoopError, SlipLoopSettings};
pub use touch_config::{TouchSection, TouchdConfig};
