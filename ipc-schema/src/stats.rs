use iceoryx2::prelude::ZeroCopySend;

use crate::Header;

/// Width of one lateness-histogram bin, ns.
pub const HISTOGRAM_BIN_NS: u64 = 1_000;
/// Number of histogram bins; the last one collects everything at or above
/// `(HISTOGRAM_BINS − 1) · HISTOGRAM_BIN_NS`.
pub const HISTOGRAM_BINS: usize = 1_024;

/// A fixed-size histogram of tick lateness, 1 µs bins, as `cyclictest -h` reports it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("glance::LatenessHistogram")]
pub struct LatenessHistogram {
    /// Counts per bin.
    pub bins: [u64; HISTOGRAM_BINS],
    /// Number of recorded values.
    pub count: u64,
    /// Largest recorded value, ns.
    pub max_ns: u64,
    /// Sum of recorded values, ns (for the mean).
    pub sum_ns: u64,
}

impl Default for LatenessHistogram {
    fn default() -> Self {
        Self {
            bins: [0; HISTOGRAM_BINS],
            count: 0,
            max_ns: 0,
            sum_ns: 0,
        }
    }
}

impl LatenessHistogram {
    /// Records one value, ns. Never allocates.
    pub fn record(&mut self, ns: u64) {
        let bin = ((ns / HISTOGRAM_BIN_NS) as usize).min(HISTOGRAM_BINS - 1);
        self.bins[bin] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
        self.sum_ns = self.sum_ns.saturating_add(ns);
    }

    /// The `q`-quantile (0 ≤ q ≤ 1), ns, at bin resolution (upper edge of the bin, capped at
    /// the maximum). `None` when empty.
    pub fn quantile_ns(&self, q: f64) -> Option<u64> {
        if self.count == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &c) in self.bins.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return Some(((i as u64 + 1) * HISTOGRAM_BIN_NS).min(self.max_ns));
            }
        }
        Some(self.max_ns)
    }

    /// Mean, ns; 0 when empty.
    pub fn mean_ns(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum_ns as f64 / self.count as f64
        }
    }

    /// Adds the counts of `other`.
    pub fn merge(&mut self, other: &Self) {
        for (a, b) in self.bins.iter_mut().zip(other.bins.iter()) {
            *a += *b;
        }
        self.count += other.count;
        self.max_ns = self.max_ns.max(other.max_ns);
        self.sum_ns = self.sum_ns.saturating_add(other.sum_ns);
    }
}

/// What real-time set-up the loop was granted, as bit flags.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("glance::RtGrant")]
pub struct RtGrant(pub u32);

impl RtGrant {
    /// `SCHED_FIFO` was granted.
    pub const FIFO: u32 = 1;
    /// `mlockall` succeeded.
    pub const LOCKED_MEMORY: u32 = 2;
    /// The thread is pinned to one CPU.
    pub const PINNED: u32 = 4;
}

/// Statistics of a fixed-rate loop since it started, published at 1 Hz.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::LoopStatistics")]
pub struct LoopStatistics {
    /// Common header.
    pub header: Header,
    /// Loop period, ns.
    pub period_ns: u64,
    /// Ticks executed.
    pub ticks: u64,
    /// Deadlines skipped because the loop was more than one period late.
    pub missed_ticks: u64,
    /// Ticks whose output was marked stale (no fresh wrench).
    pub stale_ticks: u64,
    /// Input samples rejected by validation.
    pub rejected_samples: u64,
    /// Wrench samples that were overwritten before the loop read them (the loop reads only the
    /// newest sample of each tick).
    pub superseded_samples: u64,
    /// Largest compute time of one tick, ns.
    pub compute_max_ns: u64,
    /// Mean compute time of one tick, ns.
    pub compute_mean_ns: u64,
    /// Real-time set-up granted.
    pub rt: RtGrant,
    /// CPU the loop is pinned to, or -1.
    pub cpu: i32,
    /// Wake-up lateness after each absolute deadline.
    pub lateness: LatenessHistogram,
}
