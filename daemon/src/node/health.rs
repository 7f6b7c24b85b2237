//! Per-input counts of a process and the thread that publishes them as
//! [`ProcessHealth`] every [`HEALTH_PERIOD_NS`]: the liveness signal consumers use to mark a
//! process's outputs STALE, and what `glance top` shows of rejected and missed samples.
//!
//! Counters are atomics so the real-time loops update them without locks or allocation; the
//! publishing thread only reads them.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use glance_ipc::health::{HEALTH_PERIOD_NS, MAX_HEALTH_INPUTS};
use glance_ipc::{
    Header, InputHealth, ProcessHealth, ProcessKind, SCHEMA_VERSION, ServiceNames, Validate,
};
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};

use super::Publication;
use crate::rt::monotonic_ns;

const NO_SEQ: u64 = u64::MAX;

/// Counts of one input stream, updated by the one thread that receives it.
#[derive(Debug)]
pub struct InputCounter {
    received: AtomicU64,
    rejected: AtomicU64,
    gaps: AtomicU64,
    restarts: AtomicU64,
    last_seq: AtomicU64,
}

impl Default for InputCounter {
    fn default() -> Self {
        Self {
            received: AtomicU64::new(0),
            rejected: AtomicU64::new(0),
            gaps: AtomicU64::new(0),
            restarts: AtomicU64::new(0),
            last_seq: AtomicU64::new(NO_SEQ),
        }
    }
}

impl InputCounter {
    /// Validates `message`, counts it (received, rejected, sequence gaps and restarts) and
    /// returns whether it may be used.
    pub fn admit<T: Validate>(&self, message: &T) -> bool {
        let ok = message.check().is_ok();
        self.record(message.header(), ok);
        ok
    }

    /// Counts a sample with `header` that the consumer's own validation `accepted` or not
    /// (the slip loop checks wrenches against the configured sensor range).
    pub fn record(&self, header: &Header, accepted: bool) {
        self.received.fetch_add(1, Ordering::Relaxed);
        if !accepted {
            self.rejected.fetch_add(1, Ordering::Relaxed);
        }
        // A rejected sample of this schema version still arrived (a NaN reading); only
        // another version's header is meaningless.
        if accepted || header.schema_version == SCHEMA_VERSION {
            self.follow(header.seq);
        }
    }

    /// Counts a sample rejected for a reason of the consumer's own (e.g. a frame of another
    /// size than configured), after [`InputCounter::admit`] accepted it.
    pub fn reject_admitted(&self) {
        self.rejected.fetch_add(1, Ordering::Relaxed);
    }

    fn follow(&self, seq: u64) {
        let last = self.last_seq.swap(seq, Ordering::Relaxed);
        if last == NO_SEQ {
            return;
        }
        if seq > last {
            self.gaps.fetch_add(seq - last - 1, Ordering::Relaxed);
        } else {
            // The publisher started again from zero (a restarted process).
            self.restarts.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Samples received so far.
    pub fn received(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }

    /// Samples rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected.load(Ordering::Relaxed)
    }

    fn snapshot(&self, name: &str, flags: u32) -> InputHealth {
        let mut h = InputHealth {
            flags,
            received: self.received(),
            rejected: self.rejected(),
            gaps: self.gaps.load(Ordering::Relaxed),
            restarts: self.restarts.load(Ordering::Relaxed),
            ..InputHealth::default()
        };
        // Another thread may count between the two loads: keep the report consistent.
        h.rejected = h.rejected.min(h.received);
        h.set_name(name);
        h
    }
}

/// The inputs of one process, each with its counter.
#[derive(Debug)]
pub struct HealthBoard {
    kind: ProcessKind,
    started_ns: u64,
    inputs: Vec<(String, u32, Arc<InputCounter>)>,
}

impl HealthBoard {
    /// A board for `kind` with one counter per input leaf (at most [`MAX_HEALTH_INPUTS`]),
    /// each with its [`glance_ipc::InputFlags`].
    pub fn new(kind: ProcessKind, inputs: &[(&str, u32)]) -> Self {
        assert!(inputs.len() <= MAX_HEALTH_INPUTS, "too many health inputs");
        Self {
            kind,
            started_ns: monotonic_ns(),
            inputs: inputs
                .iter()
                .map(|(n, f)| (n.to_string(), *f, Arc::new(InputCounter::default())))
                .collect(),
        }
    }

    /// The counter of input `leaf`.
    ///
    /// # Panics
    /// If the board has no such input: a programming error, the inputs are constants.
    pub fn input(&self, leaf: &str) -> Arc<InputCounter> {
        self.inputs
            .iter()
            .find(|(n, _, _)| n == leaf)
            .map(|(_, _, c)| c.clone())
            .unwrap_or_else(|| panic!("no health input {leaf}"))
    }

    /// The report as of now.
    pub fn report(&self, seq: u64) -> ProcessHealth {
        let now = monotonic_ns();
        let mut h = ProcessHealth {
            header: Header::new(seq, now, now),
            pid: std::process::id(),
            n_inputs: self.inputs.len() as u32,
            started_ns: self.started_ns,
            period_ns: HEALTH_PERIOD_NS,
            ..ProcessHealth::default()
        };
        for (o, (name, flags, c)) in h.inputs.iter_mut().zip(&self.inputs) {
            *o = c.snapshot(name, *flags);
        }
        h
    }
}

/// The thread that publishes a [`HealthBoard`]; stops and joins when dropped.
#[derive(Debug)]
pub struct HealthThread {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl HealthThread {
    /// Starts publishing `board` on its health service.
    pub fn start(names: &ServiceNames, board: Arc<HealthBoard>) -> std::io::Result<Self> {
        let service = names.health(board.kind);
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let handle = std::thread::Builder::new()
            .name("health".into())
            .spawn(move || {
                if let Err(e) = publish_health(service, &board, &flag) {
                    // Health is a monitoring aid: its loss must not take the process down.
                    tracing::error!("health reports stopped: {e}");
                }
            })?;
        Ok(Self {
            stop,
            handle: Some(handle),
        })
    }
}

impl Drop for HealthThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// Logs the `n`-th rejected sample of a stream: the first ten in full, then every
/// thousandth, so a flood of bad samples cannot flood the log too.
pub fn warn_rejected<T: Validate>(n: u64, what: &str, message: &T) {
    if (n <= 10 || n.is_multiple_of(1000))
        && let Err(e) = message.check()
    {
        tracing::warn!(rejected = n, "rejected {what}: {e}");
    }
}

fn publish_health(
    service: iceoryx2::prelude::ServiceName,
    board: &HealthBoard,
    stop: &AtomicBool,
) -> Result<(), String> {
    let name = format!("{}-health", board.kind.name());
    let node = NodeBuilder::new()
        .name(&NodeName::new(&name).map_err(|e| format!("{e:?}"))?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| format!("{e:?}"))?;
    let out = Publication::<ipc::Service, ProcessHealth>::open(&node, service)
        .map_err(|e| e.to_string())?;
    let mut seq = 0;
    while !stop.load(Ordering::Relaxed) {
        out.publish(board.report(seq)).map_err(|e| e.to_string())?;
        seq += 1;
        std::thread::sleep(Duration::from_nanos(HEALTH_PERIOD_NS));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use glance_ipc::{Header, WrenchSample};

    use super::*;

    fn wrench(seq: u64) -> WrenchSample {
        WrenchSample {
            header: Header::new(seq, 1, 1),
            ..Default::default()
        }
    }

    #[test]
    fn counts_rejects_gaps_and_restarts() {
        let c = InputCounter::default();
        assert!(c.admit(&wrench(0)));
        assert!(c.admit(&wrench(1)));
        let mut bad = wrench(2);
        bad.force[0] = f64::NAN;
        assert!(!c.admit(&bad));
        // 2 arrived and was rejected, 3 and 4 never arrived.
        assert!(c.admit(&wrench(5)));
        // Another version's header says nothing about the sequence.
        let mut alien = wrench(40);
        alien.header.schema_version = 9;
        assert!(!c.admit(&alien));
        assert!(c.admit(&wrench(6)));
        // The publisher restarted.
        assert!(c.admit(&wrench(0)));
        let h = c.snapshot("ft/wrench", 0);
        assert_eq!((h.received, h.rejected, h.gaps, h.restarts), (7, 2, 2, 1));
        assert_eq!(h.name(), "ft/wrench");
    }

    #[test]
    fn report_lists_every_input_and_validates() {
        let b = HealthBoard::new(
            ProcessKind::Touchd,
            &[("touch/cloud", 0), ("tactile/contacts", 0)],
        );
        b.input("tactile/contacts").admit(&wrench(0));
        let r = b.report(4);
        assert_eq!(r.check(), Ok(()));
        assert_eq!(r.inputs().len(), 2);
        assert_eq!(r.inputs()[1].name(), "tactile/contacts");
        assert_eq!(r.inputs()[1].received, 1);
        assert_eq!(r.pid, std::process::id());
    }
}
