//! Fixed-rate scheduling on absolute deadlines, real-time set-up when permitted, and loop
//! statistics. The only place in the algorithms' crate that reads the clock.

mod clock;
mod setup;
mod stats;

pub use clock::{FixedRate, Tick, monotonic_ns, sleep_until_ns};
pub use setup::{RtOutcome, RtRequest, apply_rt, lower_thread_priority};
pub use stats::{LoopRecorder, LoopSummary};
