//! Error codes (the C view) and the detailed errors behind them (the last-error message).

use std::cell::RefCell;
use std::ffi::{CString, c_char};

use glance_ipc::ServicePrefixError;

/// Result codes of the glance C API. Functions that return an `int32_t` return 0 or a
/// positive value on success and one of these negative codes on failure;
/// `glance_last_error_message()` then has the details.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlanceError {
    /// Success.
    Ok = 0,
    /// A pointer argument is NULL.
    NullPointer = -1,
    /// A pointer argument is not suitably aligned for its type.
    Misaligned = -2,
    /// The prefix is not valid UTF-8.
    InvalidUtf8 = -3,
    /// The prefix is not a valid glance service prefix.
    InvalidPrefix = -4,
    /// The iceoryx2 node could not be created.
    Node = -5,
    /// The slip service (or its event service) could not be opened, or a port not created.
    Service = -6,
    /// Receiving a sample failed.
    Receive = -7,
    /// Waiting for a sample failed.
    Wait = -8,
    /// A signal interrupted the wait; the caller may retry or shut down.
    Interrupted = -9,
    /// A sample carries a wire-format version other than `GLANCE_SCHEMA_VERSION`.
    SchemaVersion = -10,
    /// An internal error (a Rust panic, caught at the API boundary).
    Internal = -11,
}

impl GlanceError {
    /// Every code, for [`GlanceError::from_code`].
    const ALL: [Self; 12] = [
        Self::Ok,
        Self::NullPointer,
        Self::Misaligned,
        Self::InvalidUtf8,
        Self::InvalidPrefix,
        Self::Node,
        Self::Service,
        Self::Receive,
        Self::Wait,
        Self::Interrupted,
        Self::SchemaVersion,
        Self::Internal,
    ];

    /// The code as returned by the C functions.
    pub const fn code(self) -> i32 {
        self as i32
    }

    /// The error with code `code`, if there is one.
    pub fn from_code(code: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.code() == code)
    }

    /// A short static description, NUL-terminated for C.
    pub const fn message(self) -> &'static core::ffi::CStr {
        match self {
            Self::Ok => c"success",
            Self::NullPointer => c"a pointer argument is NULL",
            Self::Misaligned => c"a pointer argument is misaligned",
            Self::InvalidUtf8 => c"the prefix is not valid UTF-8",
            Self::InvalidPrefix => c"the prefix is not a valid glance service prefix",
            Self::Node => c"the iceoryx2 node could not be created",
            Self::Service => c"the slip service could not be opened",
            Self::Receive => c"receiving a slip state failed",
            Self::Wait => c"waiting for a slip state failed",
            Self::Interrupted => c"a signal interrupted the wait",
            Self::SchemaVersion => c"the publisher speaks another wire-format version",
            Self::Internal => c"internal error",
        }
    }
}

/// A failed call, with the details the code alone does not carry.
#[derive(Debug, thiserror::Error)]
pub(crate) enum FfiError {
    /// A pointer argument is NULL.
    #[error("argument `{0}` is NULL")]
    NullPointer(&'static str),
    /// A pointer argument is misaligned.
    #[error("argument `{0}` is not aligned for its type")]
    Misaligned(&'static str),
    /// The prefix is not valid UTF-8.
    #[error("prefix is not valid UTF-8: {0}")]
    InvalidUtf8(#[from] core::str::Utf8Error),
    /// The prefix is not valid.
    #[error(transparent)]
    InvalidPrefix(#[from] ServicePrefixError),
    /// The iceoryx2 node could not be created.
    #[error("iceoryx2 node: {0}")]
    Node(String),
    /// A service or port could not be opened or created.
    #[error("service {service}: {message}")]
    Service {
        /// The service.
        service: String,
        /// The iceoryx2 error.
        message: String,
    },
    /// Receiving failed.
    #[error("receiving from {service}: {message}")]
    Receive {
        /// The service.
        service: String,
        /// The iceoryx2 error.
        message: String,
    },
    /// Waiting failed.
    #[error("waiting on {service}: {message}")]
    Wait {
        /// The service.
        service: String,
        /// The iceoryx2 error.
        message: String,
    },
    /// A signal interrupted the wait.
    #[error("waiting on {0}: interrupted by a signal")]
    Interrupted(String),
    /// A sample of another wire-format version.
    #[error("{service}: sample seq {seq} has schema version {got}, this library reads {expected}")]
    SchemaVersion {
        /// The service.
        service: String,
        /// The sample's sequence number.
        seq: u64,
        /// The sample's schema version.
        got: u32,
        /// [`glance_ipc::SCHEMA_VERSION`].
        expected: u32,
    },
    /// A panic caught at the boundary.
    #[error("internal error: {0}")]
    Internal(String),
}

impl FfiError {
    /// The C code of this error.
    pub(crate) fn code(&self) -> GlanceError {
        match self {
            Self::NullPointer(_) => GlanceError::NullPointer,
            Self::Misaligned(_) => GlanceError::Misaligned,
            Self::InvalidUtf8(_) => GlanceError::InvalidUtf8,
            Self::InvalidPrefix(_) => GlanceError::InvalidPrefix,
            Self::Node(_) => GlanceError::Node,
            Self::Service { .. } => GlanceError::Service,
            Self::Receive { .. } => GlanceError::Receive,
            Self::Wait { .. } => GlanceError::Wait,
            Self::Interrupted(_) => GlanceError::Interrupted,
            Self::SchemaVersion { .. } => GlanceError::SchemaVersion,
            Self::Internal(_) => GlanceError::Internal,
        }
    }
}

thread_local! {
    /// The message of the last failed call on this thread.
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Records `e` as this thread's last error and returns its code.
pub(crate) fn record(e: &FfiError) -> GlanceError {
    let text = e.to_string().replace('\0', "\\0");
    // No interior NUL is left, so this cannot fail; an empty message is the fallback.
    let c = CString::new(text).unwrap_or_default();
    // `try_with`: during thread teardown the slot may be gone; the code is still returned.
    let _ = LAST_ERROR.try_with(|last| {
        if let Ok(mut last) = last.try_borrow_mut() {
            *last = c;
        }
    });
    e.code()
}

/// Pointer to this thread's last error message; valid until the next failing call on it.
pub(crate) fn last_message_ptr() -> *const c_char {
    // Never panics: an unavailable slot reads as "no error".
    LAST_ERROR
        .try_with(|last| last.try_borrow().map(|m| m.as_ptr()).ok())
        .ok()
        .flatten()
        .unwrap_or(c"".as_ptr())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_have_messages() {
        for e in GlanceError::ALL {
            assert_eq!(GlanceError::from_code(e.code()), Some(e));
            assert!(!e.message().is_empty());
        }
        assert_eq!(GlanceError::from_code(1), None);
        assert_eq!(GlanceError::from_code(-1000), None);
    }
}
