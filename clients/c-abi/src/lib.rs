//! C ABI of glance: read slip states from C, C++ or any language with a C FFI.
//!
//! The C API is declared in `include/glance.h` (generated from this crate by cbindgen; see
//! the README). A C program attaches with `glance_slip_subscriber_new("glance", &err)`, then
//! polls with `glance_slip_subscriber_latest` in a control loop or sleeps until the next
//! state with `glance_slip_subscriber_wait`, and releases the subscriber with
//! `glance_slip_subscriber_free`.
//!
//! The rules every exported function follows:
//!
//! - no panic crosses the boundary (each body runs inside `catch_unwind`);
//! - every pointer argument is checked for NULL and alignment;
//! - failures return a negative [`GlanceError`] code, and `glance_last_error_message()`
//!   gives the details on the calling thread;
//! - a subscriber is used by one thread at a time (it is not synchronised).

mod error;
mod ffi;
mod subscriber;
mod types;

pub use error::GlanceError;
pub use ffi::{
    glance_error_message, glance_last_error_message, glance_schema_version,
    glance_slip_subscriber_free, glance_slip_subscriber_latest, glance_slip_subscriber_new,
    glance_slip_subscriber_wait, glance_version,
};
pub use subscriber::GlanceSlipSubscriber;
pub use types::{
    GLANCE_SCHEMA_VERSION, GLANCE_SLIP_MODE_ROTATION, GLANCE_SLIP_MODE_TRANSLATION,
    GLANCE_SLIP_MODE_UNKNOWN, GLANCE_SLIP_STATUS_BEYOND_BOUNDARY, GLANCE_SLIP_STATUS_NO_GRASP,
    GLANCE_SLIP_STATUS_NO_MODEL, GLANCE_SLIP_STATUS_NOT_FRESH, GLANCE_SLIP_STATUS_REJECTED_INPUT,
    GLANCE_SLIP_STATUS_STALE_GRASP, GLANCE_SLIP_STATUS_STALE_WRENCH,
    GLANCE_SLIP_STATUS_UNCERTAIN_MODEL, GlanceHeader, GlanceSlipState,
};
