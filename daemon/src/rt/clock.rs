/// Nanoseconds of `CLOCK_MONOTONIC`.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until the absolute `CLOCK_MONOTONIC` time `deadline_ns` (`clock_nanosleep` with
/// `TIMER_ABSTIME`, so that sleeping never accumulates drift). Returns early on a signal, so
/// the caller can check its stop flag.
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with TIMER_ABSTIME.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        );
    }
}

/// One wake-up of a [`FixedRate`] loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// The deadline this tick was scheduled for, monotonic ns.
    pub deadline_ns: u64,
    /// When the loop actually woke, monotonic ns.
    pub woke_ns: u64,
    /// Deadlines skipped before this one because the loop overran.
    pub missed: u64,
}

impl Tick {
    /// Wake-up lateness, ns.
    pub fn lateness_ns(&self) -> u64 {
        self.woke_ns.saturating_sub(self.deadline_ns)
    }
}

/// A loop timer on absolute deadlines `t0 + k·period`. When a tick overruns by more than a
/// period, the missed deadlines are skipped (and counted) instead of firing in a burst.
#[derive(Debug, Clone)]
pub struct FixedRate {
    period_ns: u64,
    next_ns: u64,
}

impl FixedRate {
    /// A timer whose first deadline is one period from now.
    pub fn new(period_ns: u64) -> Self {
        assert!(period_ns > 0, "period must be positive");
        Self {
            period_ns,
            next_ns: monotonic_ns() + period_ns,
        }
    }

    /// The period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Sleeps until the next deadline and returns the tick, or `None` if a signal interrupted
    /// the sleep before the deadline (call again to keep waiting).
    pub fn wait(&mut self) -> Option<Tick> {
        let deadline = self.next_ns;
        sleep_until_ns(deadline);
        let woke = monotonic_ns();
        if woke < deadline {
            return None;
        }
        let late_periods = (woke - deadline) / self.period_ns;
        self.next_ns = deadline + (late_periods + 1) * self.period_ns;
        Some(Tick {
            deadline_ns: deadline,
            woke_ns: woke,
            missed: late_periods,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_advance_by_whole_periods() {
        let mut r = FixedRate::new(2_000_000);
        let first = loop {
            if let Some(t) = r.wait() {
                break t;
            }
        };
        // Overrun by three periods: the next tick reports the skipped deadlines.
        sleep_until_ns(first.deadline_ns + 7_000_000);
        let t = loop {
            if let Some(t) = r.wait() {
                break t;
            }
        };
        // The deadline after the first tick's wake-up (the first tick may itself have been
        // late on a loaded machine, skipping deadlines of its own).
        let expected = first.deadline_ns + (first.missed + 1) * 2_000_000;
        assert_eq!(t.deadline_ns, expected);
        let overrun = (first.deadline_ns + 7_000_000).saturating_sub(expected);
        assert!(t.missed >= overrun / 2_000_000, "missed {}", t.missed);
        assert_eq!(t.missed, (t.woke_ns - t.deadline_ns) / 2_000_000);
        let next = loop {
            if let Some(t) = r.wait() {
                break t;
            }
        };
        assert_eq!((next.deadline_ns - first.deadline_ns) % 2_000_000, 0);
        assert!(next.deadline_ns > t.woke_ns - 2_000_000);
    }
}
