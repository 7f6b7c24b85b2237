//! The C view of glance's slip messages.
//!
//! # Why a mirror and not the `glance-ipc` types themselves
//!
//! [`GlanceHeader`] and [`GlanceSlipState`] are `#[repr(C)]` mirrors of [`glance_ipc::Header`]
//! and [`glance_ipc::SlipState`], not a cbindgen export of those types. A mirror lets the C
//! names carry the `Glance` prefix, shows the `SlipStatus` newtype to C as a plain `uint32_t`,
//! keeps cbindgen annotations out of the wire crate, and lets cbindgen read only this crate's
//! sources (no `cargo metadata` run and no dependency parsing in the build script).
//!
//! It is not a second message definition: the wire type stays `glance_ipc::SlipState` (that is
//! what the iceoryx2 service is typed with), and the mirror is checked against it at compile
//! time. `assert_same_layout!` asserts equal size and alignment and, field by field, equal
//! offset and size; the conversion in [`GlanceSlipState::from_wire`] destructures the wire type
//! without `..`, so a field added to `glance_ipc::SlipState` fails to compile here until the
//! mirror (and so the C header) has it too.

use glance_ipc::{Header, SCHEMA_VERSION, SlipMode, SlipState, SlipStatus};

/// Size of a field's type, from a projection `|s: &Struct| &s.field`; used by the layout
/// assertions only.
const fn field_size<S, F>(_projection: fn(&S) -> &F) -> usize {
    size_of::<F>()
}

/// Asserts at compile time that `$mirror` has the layout of `$wire`: same size and alignment,
/// and every listed field at the same offset with the same size. The field list must name
/// every field (the equal total size, the offsets and the exhaustive destructuring in the
/// conversions together make a missing or extra field a compile error).
macro_rules! assert_same_layout {
    ($mirror:ty, $wire:ty; $($field:ident),+ $(,)?) => {
        const _: () = {
            assert!(size_of::<$mirror>() == size_of::<$wire>(), "size differs");
            assert!(align_of::<$mirror>() == align_of::<$wire>(), "alignment differs");
            $(
                assert!(
                    core::mem::offset_of!($mirror, $field) == core::mem::offset_of!($wire, $field),
                    concat!("offset of `", stringify!($field), "` differs"),
                );
                assert!(
                    field_size(|s: &$mirror| &s.$field) == field_size(|s: &$wire| &s.$field),
                    concat!("size of `", stringify!($field), "` differs"),
                );
            )+
        };
    };
}

/// Common header of every glance message (`glance::Header`).
///
/// Stamps are nanoseconds of `CLOCK_MONOTONIC` on the publishing machine.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GlanceHeader {
    /// Sequence number, incremented by one per message by each publisher, starting at 0. A
    /// step larger than one means the reader missed messages.
    pub seq: u64,
    /// Publication time, monotonic nanoseconds.
    pub stamp_ns: u64,
    /// Measurement (or input) time, monotonic nanoseconds.
    pub source_stamp_ns: u64,
    /// Wire-format version of the publisher, `GLANCE_SCHEMA_VERSION`.
    pub schema_version: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

assert_same_layout!(GlanceHeader, Header; seq, stamp_ns, source_stamp_ns, schema_version, reserved);

impl GlanceHeader {
    /// The C view of a wire header.
    pub const fn from_wire(h: &Header) -> Self {
        let Header {
            seq,
            stamp_ns,
            source_stamp_ns,
            schema_version,
            reserved,
        } = *h;
        Self {
            seq,
            stamp_ns,
            source_stamp_ns,
            schema_version,
            reserved,
        }
    }
}

/// The slip boundary of the current grasp and the margin of the measured wrench to it, one per
/// slip-loop tick (`glance::SlipState`, service `<prefix>/slip/state`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GlanceSlipState {
    /// Common header; `source_stamp_ns` is the source stamp of the wrench used.
    pub header: GlanceHeader,
    /// Sequence number of the wrench sample used.
    pub wrench_seq: u64,
    /// Sequence number of the grasp state used.
    pub grasp_seq: u64,
    /// GP mean of the maximum static friction force f_slip, N.
    pub f_slip_mean: f64,
    /// Lower 2σ bound of f_slip, N: the stability boundary.
    pub f_slip_lower: f64,
    /// GP mean of the maximum static friction torque τ_slip, N·m.
    pub tau_slip_mean: f64,
    /// Lower 2σ bound of τ_slip, N·m.
    pub tau_slip_lower: f64,
    /// Measured tangential force in the y_H–z_H plane, N.
    pub f_t: f64,
    /// Measured torque about the normal x_H, absolute value, N·m.
    pub tau_n: f64,
    /// Normalised margin: 1 unloaded, 0 on the slip boundary, negative beyond it. NaN when
    /// the state is not fresh (see `status`).
    pub margin: f64,
    /// Predicted slip mode, one of the `GLANCE_SLIP_MODE_*` values.
    pub mode: u32,
    /// Status flags, `GLANCE_SLIP_STATUS_*`; 0 is a fresh, valid, in-range estimate.
    pub status: u32,
}

assert_same_layout!(GlanceSlipState, SlipState;
    header, wrench_seq, grasp_seq, f_slip_mean, f_slip_lower, tau_slip_mean, tau_slip_lower,
    f_t, tau_n, margin, mode, status);

impl GlanceSlipState {
    /// The C view of a wire slip state.
    pub const fn from_wire(s: &SlipState) -> Self {
        let SlipState {
            header,
            wrench_seq,
            grasp_seq,
            f_slip_mean,
            f_slip_lower,
            tau_slip_mean,
            tau_slip_lower,
            f_t,
            tau_n,
            margin,
            mode,
            status: SlipStatus(status),
        } = *s;
        Self {
            header: GlanceHeader::from_wire(&header),
            wrench_seq,
            grasp_seq,
            f_slip_mean,
            f_slip_lower,
            tau_slip_mean,
            tau_slip_lower,
            f_t,
            tau_n,
            margin,
            mode,
            status,
        }
    }
}

impl From<&SlipState> for GlanceSlipState {
    fn from(s: &SlipState) -> Self {
        Self::from_wire(s)
    }
}

/// Wire-format version this library (and its header) was built for; a state whose
/// `header.schema_version` differs is reported as `GLANCE_ERROR_SCHEMA_VERSION`.
pub const GLANCE_SCHEMA_VERSION: u32 = 1;

/// No prediction (no model, no grasp or stale input).
pub const GLANCE_SLIP_MODE_UNKNOWN: u32 = 0;
/// The tangential force dominates: the object would translate in the y_H–z_H plane.
pub const GLANCE_SLIP_MODE_TRANSLATION: u32 = 1;
/// The normal torque dominates: the object would rotate about x_H.
pub const GLANCE_SLIP_MODE_ROTATION: u32 = 2;

/// Status flag: no wrench sample within two loop periods; margin and wrench are not fresh.
pub const GLANCE_SLIP_STATUS_STALE_WRENCH: u32 = 1 << 0;
/// Status flag: no grasp state received yet, or nothing is grasped.
pub const GLANCE_SLIP_STATUS_NO_GRASP: u32 = 1 << 1;
/// Status flag: the daemon runs without a slip model.
pub const GLANCE_SLIP_STATUS_NO_MODEL: u32 = 1 << 2;
/// Status flag: the newest wrench sample was rejected (NaN, infinite, out of range, schema).
pub const GLANCE_SLIP_STATUS_REJECTED_INPUT: u32 = 1 << 3;
/// Status flag: the measured wrench lies beyond the boundary; slip is predicted.
pub const GLANCE_SLIP_STATUS_BEYOND_BOUNDARY: u32 = 1 << 4;
/// Status flag: the grasp features lie where the GP is uncertain.
pub const GLANCE_SLIP_STATUS_UNCERTAIN_MODEL: u32 = 1 << 5;
/// Status flag: the grasp state is older than the configured limit.
pub const GLANCE_SLIP_STATUS_STALE_GRASP: u32 = 1 << 6;
/// The flags that make a margin untrustworthy: a state is fresh when
/// `(status & GLANCE_SLIP_STATUS_NOT_FRESH) == 0`.
pub const GLANCE_SLIP_STATUS_NOT_FRESH: u32 = GLANCE_SLIP_STATUS_STALE_WRENCH
    | GLANCE_SLIP_STATUS_NO_GRASP
    | GLANCE_SLIP_STATUS_NO_MODEL
    | GLANCE_SLIP_STATUS_REJECTED_INPUT
    | GLANCE_SLIP_STATUS_STALE_GRASP;

// cbindgen needs literal values; these assertions tie them to the wire crate.
const _: () = {
    assert!(GLANCE_SCHEMA_VERSION == SCHEMA_VERSION);
    assert!(GLANCE_SLIP_MODE_UNKNOWN == SlipMode::Unknown as u32);
    assert!(GLANCE_SLIP_MODE_TRANSLATION == SlipMode::Translation as u32);
    assert!(GLANCE_SLIP_MODE_ROTATION == SlipMode::Rotation as u32);
    assert!(GLANCE_SLIP_STATUS_STALE_WRENCH == SlipStatus::STALE_WRENCH);
    assert!(GLANCE_SLIP_STATUS_NO_GRASP == SlipStatus::NO_GRASP);
    assert!(GLANCE_SLIP_STATUS_NO_MODEL == SlipStatus::NO_MODEL);
    assert!(GLANCE_SLIP_STATUS_REJECTED_INPUT == SlipStatus::REJECTED_INPUT);
    assert!(GLANCE_SLIP_STATUS_BEYOND_BOUNDARY == SlipStatus::BEYOND_BOUNDARY);
    assert!(GLANCE_SLIP_STATUS_UNCERTAIN_MODEL == SlipStatus::UNCERTAIN_MODEL);
    assert!(GLANCE_SLIP_STATUS_STALE_GRASP == SlipStatus::STALE_GRASP);
    // Every flag the wire crate names is mirrored here.
    let mut all = 0;
    let mut i = 0;
    while i < SlipStatus::NAMES.len() {
        all |= SlipStatus::NAMES[i].0;
        i += 1;
    }
    assert!(all == (1 << 7) - 1, "a SlipStatus flag is not mirrored");
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversion_copies_every_field() {
        let wire = SlipState {
            header: Header::new(7, 11, 13),
            wrench_seq: 17,
            grasp_seq: 19,
            f_slip_mean: 1.5,
            f_slip_lower: 2.5,
            tau_slip_mean: 3.5,
            tau_slip_lower: 4.5,
            f_t: 5.5,
            tau_n: 6.5,
            margin: -0.25,
            mode: 2,
            status: SlipStatus(SlipStatus::BEYOND_BOUNDARY),
        };
        let c = GlanceSlipState::from(&wire);
        // Byte-equal: the mirror is a faithful copy, not a reinterpretation.
        // SAFETY: both are `repr(C)` plain-old-data of equal size (asserted at compile time),
        // with no padding (every field is 8 or 4 bytes, 4-byte ones in pairs), and `wire` and
        // `c` live for the whole block.
        let (a, b) = unsafe {
            (
                core::slice::from_raw_parts((&raw const wire).cast::<u8>(), size_of::<SlipState>()),
                core::slice::from_raw_parts(
                    (&raw const c).cast::<u8>(),
                    size_of::<GlanceSlipState>(),
                ),
            )
        };
        assert_eq!(a, b);
        assert_eq!(c.header.seq, 7);
        assert_eq!(c.header.schema_version, GLANCE_SCHEMA_VERSION);
        assert_eq!(c.status, GLANCE_SLIP_STATUS_BEYOND_BOUNDARY);
    }
}
