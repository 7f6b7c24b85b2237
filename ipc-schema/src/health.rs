//! Process health: each glance process publishes, every [`HEALTH_PERIOD_NS`], what it has
//! received, rejected and missed on each input. A consumer that sees no health message for
//! [`HEALTH_STALE_NS`] treats the process as gone (its outputs as STALE), and `glance top`
//! shows the counts, so no rejected or dropped sample is silent.

use iceoryx2::prelude::ZeroCopySend;

use crate::Header;

/// Inputs a [`ProcessHealth`] reports at most.
pub const MAX_HEALTH_INPUTS: usize = 8;
/// Bytes of an input's name (NUL-padded UTF-8).
pub const HEALTH_NAME_BYTES: usize = 24;
/// Period of health messages, ns (20 Hz).
pub const HEALTH_PERIOD_NS: u64 = 50_000_000;
/// Age after which a process whose health messages stopped is taken as gone, ns: two periods.
pub const HEALTH_STALE_NS: u64 = 2 * HEALTH_PERIOD_NS;

/// The processes that publish health, with the leaf of their health service.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ProcessKind {
    /// `glanced`: slip loop and pose tracker.
    Glanced,
    /// `glance-touchd`: touch planning.
    Touchd,
    /// `glance-gated`: task gating.
    Gated,
}

impl ProcessKind {
    /// Every kind.
    pub const ALL: [ProcessKind; 3] = [Self::Glanced, Self::Touchd, Self::Gated];

    /// The process's executable name, also the leaf of its health service.
    pub fn name(self) -> &'static str {
        match self {
            Self::Glanced => "glanced",
            Self::Touchd => "glance-touchd",
            Self::Gated => "glance-gated",
        }
    }
}

/// Flags of an [`InputHealth`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct InputFlags;

impl InputFlags {
    /// The consumer uses only the newest samples of this input (the pose tracker: the newest
    /// camera frame, the joint states near it): its gaps are samples skipped by design, not
    /// lost data.
    pub const LATEST_ONLY: u32 = 1;
}

/// Counts of one input stream of a process.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::InputHealth")]
pub struct InputHealth {
    /// The input's service leaf (e.g. `ft/wrench`), NUL-padded.
    pub name: [u8; HEALTH_NAME_BYTES],
    /// [`InputFlags`].
    pub flags: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Samples received.
    pub received: u64,
    /// Samples rejected by validation (a subset of `received`).
    pub rejected: u64,
    /// Sequence numbers that never arrived: samples a full queue overwrote before they were
    /// read, not counting a publisher's restart. Lost data, unless the input is
    /// [`InputFlags::LATEST_ONLY`].
    pub gaps: u64,
    /// Times the stream's sequence restarted (a publisher came back).
    pub restarts: u64,
}

impl InputHealth {
    /// Samples lost: gaps of an input whose every sample matters, zero for a
    /// [`InputFlags::LATEST_ONLY`] one.
    pub fn lost(&self) -> u64 {
        if self.flags & InputFlags::LATEST_ONLY != 0 {
            0
        } else {
            self.gaps
        }
    }

    /// The name as text (up to the first NUL; invalid UTF-8 gives `"?"`).
    pub fn name(&self) -> &str {
        let end = self
            .name
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(self.name.len());
        std::str::from_utf8(&self.name[..end]).unwrap_or("?")
    }

    /// Sets the name, truncated to [`HEALTH_NAME_BYTES`] on a character boundary.
    pub fn set_name(&mut self, name: &str) {
        self.name = [0; HEALTH_NAME_BYTES];
        let mut end = name.len().min(HEALTH_NAME_BYTES);
        while !name.is_char_boundary(end) {
            end -= 1;
        }
        self.name[..end].copy_from_slice(&name.as_bytes()[..end]);
    }
}

/// One health report of a process.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::ProcessHealth")]
pub struct ProcessHealth {
    /// Common header.
    pub header: Header,
    /// Process id.
    pub pid: u32,
    /// Valid entries of `inputs`.
    pub n_inputs: u32,
    /// When the process started, monotonic ns.
    pub started_ns: u64,
    /// Period of these reports, ns.
    pub period_ns: u64,
    /// Per-input counts.
    pub inputs: [InputHealth; MAX_HEALTH_INPUTS],
}

impl ProcessHealth {
    /// The valid inputs.
    pub fn inputs(&self) -> &[InputHealth] {
        &self.inputs[..(self.n_inputs as usize).min(MAX_HEALTH_INPUTS)]
    }
}
