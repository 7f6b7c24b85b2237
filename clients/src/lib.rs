//! Attach to a running glance and read its services; and the `glance` command-line tool.
//!
//! ```no_run
//! use std::time::Duration;
//! use glance_client::Glance;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let glance = Glance::attach("glance")?;
//! let mut slip = glance.slip()?;
//! // In a control loop: the newest slip state, without blocking or allocating.
//! if let Some(state) = slip.latest()? {
//!     if state.status.is_fresh() && state.margin < 0.2 {
//!         // ease off
//!     }
//! }
//! // In a monitor: wait for the next one.
//! let next = slip.next(Duration::from_millis(10))?;
//! # Ok(())
//! # }
//! ```

#![warn(missing_docs)]

mod attach;
pub mod cli;
mod gate_client;

pub use attach::{AttachError, Glance, ProcessWatch, Subscription};
pub use gate_client::{GateClient, GateQueryError};
