use glance_ipc::{Header, LatenessHistogram, LoopStatistics, RtGrant};

use super::Tick;

/// Accumulates the statistics of a fixed-rate loop without allocating.
#[derive(Debug, Clone)]
pub struct LoopRecorder {
    stats: LoopStatistics,
    compute_sum_ns: u64,
}

impl LoopRecorder {
    /// A recorder for a loop of `period_ns` with the given real-time grant.
    pub fn new(period_ns: u64, rt: RtGrant, cpu: i32) -> Self {
        Self {
            stats: LoopStatistics {
                header: Header::default(),
                period_ns,
                ticks: 0,
                missed_ticks: 0,
                stale_ticks: 0,
                rejected_samples: 0,
                superseded_samples: 0,
                compute_max_ns: 0,
                compute_mean_ns: 0,
                rt,
                cpu,
                lateness: LatenessHistogram::default(),
            },
            compute_sum_ns: 0,
        }
    }

    /// Records one tick's wake-up.
    pub fn tick(&mut self, tick: &Tick) {
        self.stats.ticks += 1;
        self.stats.missed_ticks += tick.missed;
        self.stats.lateness.record(tick.lateness_ns());
    }

    /// Records one tick's compute time.
    pub fn compute(&mut self, ns: u64) {
        self.compute_sum_ns += ns;
        self.stats.compute_max_ns = self.stats.compute_max_ns.max(ns);
    }

    /// Counts rejected input samples.
    pub fn rejected(&mut self, n: u64) {
        self.stats.rejected_samples += n;
    }

    /// Counts samples overwritten before they were used.
    pub fn superseded(&mut self, n: u64) {
        self.stats.superseded_samples += n;
    }

    /// Counts a tick whose output was stale.
    pub fn stale(&mut self) {
        self.stats.stale_ticks += 1;
    }

    /// Copies the statistics so far into `out` with the mean compute time, allocation-free.
    pub fn write_into(&self, out: &mut LoopStatistics) {
        *out = self.stats;
        out.compute_mean_ns = self
            .compute_sum_ns
            .checked_div(self.stats.ticks)
            .unwrap_or(0);
    }

    /// The statistics so far, by value.
    pub fn statistics(&self) -> LoopStatistics {
        let mut s = LoopStatistics::default();
        self.write_into(&mut s);
        s
    }
}

/// A readable digest of [`LoopStatistics`], µs, for logs, JSON and the README table.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopSummary {
    /// Loop period, µs.
    pub period_us: f64,
    /// Ticks executed.
    pub ticks: u64,
    /// Deadlines skipped.
    pub missed_ticks: u64,
    /// Ticks with a stale wrench.
    pub stale_ticks: u64,
    /// Rejected input samples.
    pub rejected_samples: u64,
    /// Input samples superseded before use.
    pub superseded_samples: u64,
    /// Median wake-up lateness, µs (1 µs bins).
    pub lateness_median_us: f64,
    /// 99th percentile of lateness, µs.
    pub lateness_p99_us: f64,
    /// Largest lateness, µs.
    pub lateness_max_us: f64,
    /// Mean compute time per tick, µs.
    pub compute_mean_us: f64,
    /// Largest compute time of a tick, µs.
    pub compute_max_us: f64,
    /// Real-time grant: "fifo", "mlock", "pinned".
    pub rt: Vec<String>,
}

impl LoopSummary {
    /// Digest of `s`.
    pub fn of(s: &LoopStatistics) -> Self {
        let us = |ns: u64| ns as f64 / 1e3;
        let mut rt = Vec::new();
        for (flag, name) in [
            (RtGrant::FIFO, "fifo"),
            (RtGrant::LOCKED_MEMORY, "mlock"),
            (RtGrant::PINNED, "pinned"),
        ] {
            if s.rt.0 & flag != 0 {
                rt.push(name.to_string());
            }
        }
        Self {
            period_us: us(s.period_ns),
            ticks: s.ticks,
            missed_ticks: s.missed_ticks,
            stale_ticks: s.stale_ticks,
            rejected_samples: s.rejected_samples,
            superseded_samples: s.superseded_samples,
            lateness_median_us: us(s.lateness.quantile_ns(0.5).unwrap_or(0)),
            lateness_p99_us: us(s.lateness.quantile_ns(0.99).unwrap_or(0)),
            lateness_max_us: us(s.lateness.max_ns),
            compute_mean_us: us(s.compute_mean_ns),
            compute_max_us: us(s.compute_max_ns),
            rt,
        }
    }
}

impl std::fmt::Display for LoopSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ticks at {:.1} µs, lateness median {:.0} µs p99 {:.0} µs max {:.0} µs, {} missed, {} stale, {} rejected, compute mean {:.1} µs max {:.1} µs, rt [{}]",
            self.ticks,
            self.period_us,
            self.lateness_median_us,
            self.lateness_p99_us,
            self.lateness_max_us,
            self.missed_ticks,
            self.stale_ticks,
            self.rejected_samples,
            self.compute_mean_us,
            self.compute_max_us,
            self.rt.join(", ")
        )
    }
}
