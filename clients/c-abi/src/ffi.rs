//! The exported C functions. Each one checks its pointers, runs the safe core inside
//! `catch_unwind` (no panic crosses the boundary) and turns errors into codes plus a
//! thread-local message.

use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Duration;

use crate::error::{self, FfiError};
use crate::{GlanceError, GlanceSlipState, GlanceSlipSubscriber};

/// Runs `f`, turning a panic into [`FfiError::Internal`].
fn guard<T>(f: impl FnOnce() -> Result<T, FfiError>) -> Result<T, FfiError> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic".to_owned());
        Err(FfiError::Internal(what))
    })
}

/// `ptr` if it is non-NULL and aligned for `T`.
fn checked<T>(ptr: *const T, name: &'static str) -> Result<*const T, FfiError> {
    if ptr.is_null() {
        Err(FfiError::NullPointer(name))
    } else if !ptr.is_aligned() {
        Err(FfiError::Misaligned(name))
    } else {
        Ok(ptr)
    }
}

/// `ptr` if it is non-NULL and aligned for `T`.
fn checked_mut<T>(ptr: *mut T, name: &'static str) -> Result<*mut T, FfiError> {
    checked(ptr.cast_const(), name).map(<*const T>::cast_mut)
}

/// Writes `code` to `err` unless `err` is NULL or misaligned.
fn report(err: *mut GlanceError, code: GlanceError) {
    if let Ok(err) = checked_mut(err, "err") {
        // SAFETY: `err` is non-NULL and aligned (checked above); the caller guarantees it
        // points to writable memory for one `GlanceError` (contract of the calling function).
        unsafe { err.write(code) };
    }
}

/// Attaches to the glance instance with service prefix `prefix` (glance's default is
/// `"glance"`) and subscribes to its slip states (`<prefix>/slip/state`). The daemon need not
/// be running yet.
///
/// Returns the subscriber, or NULL on failure. If `err` is not NULL, `*err` is set to
/// `GLANCE_ERROR_OK` or to the failure's code; `glance_last_error_message()` has the details.
/// Release the subscriber with `glance_slip_subscriber_free()`.
///
/// # Safety
///
/// `prefix` is NULL or a NUL-terminated string valid for reads for the duration of the call;
/// `err` is NULL or points to writable memory for one `GlanceError`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn glance_slip_subscriber_new(
    prefix: *const c_char,
    err: *mut GlanceError,
) -> *mut GlanceSlipSubscriber {
    let result = guard(|| {
        let prefix = checked(prefix, "prefix")?;
        // SAFETY: `prefix` is non-NULL; the caller guarantees a NUL-terminated string that
        // stays valid and unmodified during this call.
        let prefix = unsafe { CStr::from_ptr(prefix) }.to_str()?;
        GlanceSlipSubscriber::new(prefix)
    });
    match result {
        Ok(sub) => {
            report(err, GlanceError::Ok);
            Box::into_raw(Box::new(sub))
        }
        Err(e) => {
            report(err, error::record(&e));
            core::ptr::null_mut()
        }
    }
}

/// Runs `f` on the subscriber behind `sub` and stores its state in `out`: 1 if a state was
/// written, 0 if none, a negative `GlanceError` code on failure.
///
/// # Safety
///
/// As for [`glance_slip_subscriber_latest`].
unsafe fn read_into(
    sub: *mut GlanceSlipSubscriber,
    out: *mut GlanceSlipState,
    f: impl FnOnce(&mut GlanceSlipSubscriber) -> Result<Option<GlanceSlipState>, FfiError>,
) -> i32 {
    let result = guard(|| {
        let sub = checked_mut(sub, "sub")?;
        let out = checked_mut(out, "out")?;
        // SAFETY: `sub` is non-NULL and aligned; the caller guarantees it came from
        // `glance_slip_subscriber_new`, was not freed and is not used by another thread now,
        // so this is the only reference to it.
        let sub = unsafe { &mut *sub };
        let state = f(sub)?;
        if let Some(state) = state {
            // SAFETY: `out` is non-NULL and aligned; the caller guarantees it points to
            // writable memory for one `GlanceSlipState`.
            unsafe { out.write(state) };
        }
        Ok(state.is_some())
    });
    match result {
        Ok(true) => 1,
        Ok(false) => 0,
        Err(e) => error::record(&e).code(),
    }
}

/// The newest slip state, discarding older queued ones. Never blocks and does not allocate
/// on success: safe to call every cycle of a control loop.
///
/// Returns 1 and writes `*out` if a state arrived since the last call, 0 (and leaves `*out`
/// alone) if none did, or a negative `GlanceError` code.
///
/// # Safety
///
/// `sub` is NULL or a subscriber from `glance_slip_subscriber_new` that was not freed and is
/// not in use by another thread during the call; `out` is NULL or points to writable memory
/// for one `GlanceSlipState`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn glance_slip_subscriber_latest(
    sub: *mut GlanceSlipSubscriber,
    out: *mut GlanceSlipState,
) -> i32 {
    // SAFETY: the caller upholds this function's contract, which is `read_into`'s.
    unsafe { read_into(sub, out, GlanceSlipSubscriber::latest) }
}

/// The next slip state in order (no state is skipped unless the subscriber's buffer of 64
/// overflowed, which shows as a sequence gap), waiting up to `timeout_ms` milliseconds for
/// one to arrive. The thread sleeps on the service's event listener while it waits.
///
/// Returns 1 and writes `*out` if a state was received, 0 on timeout (`*out` untouched), or a
/// negative `GlanceError` code (`GLANCE_ERROR_INTERRUPTED` when a signal ended the wait).
///
/// # Safety
///
/// As for `glance_slip_subscriber_latest`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn glance_slip_subscriber_wait(
    sub: *mut GlanceSlipSubscriber,
    timeout_ms: u32,
    out: *mut GlanceSlipState,
) -> i32 {
    let timeout = Duration::from_millis(u64::from(timeout_ms));
    // SAFETY: the caller upholds this function's contract, which is `read_into`'s.
    unsafe { read_into(sub, out, |s| s.wait(timeout)) }
}

/// Releases a subscriber and its shared-memory ports. NULL is ignored.
///
/// # Safety
///
/// `sub` is NULL or a subscriber from `glance_slip_subscriber_new` that was not freed yet and
/// is not in use by another thread; it must not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn glance_slip_subscriber_free(sub: *mut GlanceSlipSubscriber) {
    if sub.is_null() || !sub.is_aligned() {
        return;
    }
    // SAFETY: `sub` came from `Box::into_raw` in `glance_slip_subscriber_new` and is freed
    // once (caller's contract), so rebuilding the box takes back sole ownership.
    let sub = unsafe { Box::from_raw(sub) };
    // Dropping releases iceoryx2 resources; a panic in there must not unwind into C.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(sub)));
}

/// A static, NUL-terminated description of the result code `code` (for example
/// `GLANCE_ERROR_SERVICE`); unknown codes give `"unknown error code"`. Never NULL; do not
/// free.
#[unsafe(no_mangle)]
pub extern "C" fn glance_error_message(code: i32) -> *const c_char {
    GlanceError::from_code(code)
        .map_or(c"unknown error code", GlanceError::message)
        .as_ptr()
}

/// The detailed message of the last failed call on the calling thread (naming the service,
/// argument or iceoryx2 error), or `""` if none failed yet. Never NULL; valid until the next
/// failing call on the same thread; do not free.
#[unsafe(no_mangle)]
pub extern "C" fn glance_last_error_message() -> *const c_char {
    error::last_message_ptr()
}

/// The version of this library, for example `"0.1.0"`. Static; do not free.
#[unsafe(no_mangle)]
pub extern "C" fn glance_version() -> *const c_char {
    VERSION.as_ptr()
}

/// The wire-format version this library reads. Compare with `GLANCE_SCHEMA_VERSION` from the
/// header to detect a header and a library from different releases.
#[unsafe(no_mangle)]
pub extern "C" fn glance_schema_version() -> u32 {
    glance_ipc::SCHEMA_VERSION
}

/// The crate version, NUL-terminated.
const VERSION: &CStr =
    match CStr::from_bytes_with_nul(concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes()) {
        Ok(v) => v,
        Err(_) => panic!("the package version contains a NUL byte"),
    };

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_is_the_package_version() {
        // SAFETY: `glance_version` returns a static NUL-terminated string.
        let v = unsafe { CStr::from_ptr(glance_version()) };
        assert_eq!(v.to_str(), Ok(env!("CARGO_PKG_VERSION")));
    }
}
