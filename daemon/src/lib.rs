//! glance: perception algorithms for robot manipulation, and the runtime of `glanced`.
//!
//! The algorithm modules ([`gp`], [`slip`], [`rt`]) are plain Rust with no IPC, so a motion
//! controller can embed them in its own loop. [`node`] is the thin iceoryx2 shell around them.

#![warn(missing_docs)]

pub mod gp;
pub mod model;
pub mod node;
pub mod recording;
pub mod render;
pub mod rt;
pub mod slip;
pub mod special;
pub mod task;
pub mod touch;
pub mod vvs;
