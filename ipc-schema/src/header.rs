use iceoryx2::prelude::{PlacementDefault, ZeroCopySend};

/// Version of the wire format. A receiver rejects (and counts) any message whose header carries
/// another version, because the layout of the payload may differ.
pub const SCHEMA_VERSION: u32 = 1;

/// Common header of every glance message.
///
/// Stamps are nanoseconds of `CLOCK_MONOTONIC` on the publishing machine. `source_stamp_ns` is the
/// time the underlying measurement was taken (for a derived message: the stamp of the input it
/// was computed from), `stamp_ns` the time the message was published.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, PlacementDefault)]
#[type_name("glance::Header")]
pub struct Header {
    /// Sequence number, incremented by one per message by each publisher, starting at 0.
    pub seq: u64,
    /// Publication time, monotonic nanoseconds.
    pub stamp_ns: u64,
    /// Measurement (or input) time, monotonic nanoseconds.
    pub source_stamp_ns: u64,
    /// [`SCHEMA_VERSION`] of the publisher.
    pub schema_version: u32,
    /// Reserved, zero. Keeps the header 8-byte aligned for C clients.
    pub reserved: u32,
}

impl Header {
    /// A header of the current schema version.
    pub const fn new(seq: u64, stamp_ns: u64, source_stamp_ns: u64) -> Self {
        Self {
            seq,
            stamp_ns,
            source_stamp_ns,
            schema_version: SCHEMA_VERSION,
            reserved: 0,
        }
    }
}
