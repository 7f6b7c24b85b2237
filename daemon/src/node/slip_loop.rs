//! The 650 Hz slip loop: newest wrench and grasp in, one [`SlipState`] out per tick, loop
//! statistics at 1 Hz. Allocation-free after [`SlipLoop::new`] in the steady state.

use glance_ipc::{
    GraspState, Header, LoopStatistics, ServiceNames, SlipMode, SlipState, SlipStatus,
    WrenchLimits, WrenchSample, qos,
};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::Node;
use iceoryx2::service::Service;

use std::sync::Arc;

use super::health::InputCounter;
use super::{Publication, PublicationError};
use crate::rt::{LoopRecorder, Tick, monotonic_ns};
use crate::slip::SlipMonitor;

/// Errors of the slip loop's IPC.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SlipLoopError {
    /// A service or port could not be opened or created.
    #[error("service {service}: {message}")]
    Service {
        /// The service name.
        service: String,
        /// The iceoryx2 error.
        message: String,
    },
    /// A sample could not be published.
    #[error(transparent)]
    Publish(#[from] PublicationError),
}

/// Settings of a [`SlipLoop`].
#[derive(Debug, Clone)]
pub struct SlipLoopSettings {
    /// Service names.
    pub names: ServiceNames,
    /// Loop period, ns.
    pub period_ns: u64,
    /// A wrench older than this (by arrival) is stale, ns.
    pub stale_after_ns: u64,
    /// A grasp state older than this is stale, ns.
    pub grasp_timeout_ns: u64,
    /// Accepted sensor range.
    pub limits: WrenchLimits,
    /// Interval of the statistics publication, ns.
    pub stats_interval_ns: u64,
    /// Tare the sensor when a grasp starts: the bias is the mean wrench while nothing was held.
    pub tare_on_grasp: bool,
}

/// Time constant of the running bias estimate while nothing is held, s.
const TARE_TIME_CONSTANT_S: f64 = 0.1;

/// The slip loop's algorithm without IPC: newest valid wrench and grasp in, one
/// [`SlipState`] per [`SlipCore::compute`]. Time is passed in, so the same core runs live
/// (on the monotonic clock) and offline (on a recording's stamps, deterministically).
pub struct SlipCore {
    settings: SlipLoopSettings,
    monitor: Option<SlipMonitor>,
    wrench: Option<(WrenchSample, u64)>,
    grasp: Option<(GraspState, u64)>,
    seq: u64,
    /// Running mean of the unloaded wrench (sensor bias), `[f; τ]`.
    bias: Option<[f64; 6]>,
}

/// The slip loop's ports and state.
pub struct SlipLoop<S: Service> {
    core: SlipCore,
    wrench_sub: Subscriber<S, WrenchSample, ()>,
    grasp_sub: Subscriber<S, GraspState, ()>,
    slip_pub: Publication<S, SlipState>,
    stats_pub: Publication<S, LoopStatistics>,
    stats_seq: u64,
    last_stats_ns: u64,
    recorder: LoopRecorder,
    was_stale: bool,
    receive_errors: u64,
    loans: u64,
    /// Wrench and grasp input counts.
    health: (Arc<InputCounter>, Arc<InputCounter>),
}

fn service_err(service: &impl core::fmt::Display, e: impl core::fmt::Debug) -> SlipLoopError {
    SlipLoopError::Service {
        service: service.to_string(),
        message: format!("{e:?}"),
    }
}

impl SlipCore {
    /// A core with `monitor` (none: every state says NO_MODEL).
    pub fn new(settings: SlipLoopSettings, monitor: Option<SlipMonitor>) -> Self {
        Self {
            settings,
            monitor,
            wrench: None,
            grasp: None,
            seq: 0,
            bias: None,
        }
    }

    /// Offers a wrench sample that arrived at `now`; false (and nothing kept) if invalid.
    pub fn offer_wrench(&mut self, w: &WrenchSample, now: u64) -> bool {
        if w.validate(&self.settings.limits).is_err() {
            return false;
        }
        self.track_bias(w);
        self.wrench = Some((*w, now));
        true
    }

    /// Offers a grasp state that arrived at `now`; false (and nothing kept) if invalid.
    pub fn offer_grasp(&mut self, g: &GraspState, now: u64) -> bool {
        if g.validate().is_err() {
            return false;
        }
        self.grasp = Some((*g, now));
        true
    }

    /// The settings.
    pub fn settings(&self) -> &SlipLoopSettings {
        &self.settings
    }

    /// While nothing is held, follows the sensor's unloaded reading; frozen during a grasp.
    fn track_bias(&mut self, w: &WrenchSample) {
        // Only with a grasp state that says the hand is empty: without one we cannot tell an
        // unloaded sensor from a held object.
        let empty_hand = self.grasp.is_some_and(|(g, _)| g.grasped == 0);
        if !self.settings.tare_on_grasp || !empty_hand {
            return;
        }
        let v = [
            w.force[0],
            w.force[1],
            w.force[2],
            w.torque[0],
            w.torque[1],
            w.torque[2],
        ];
        let alpha = (self.settings.period_ns as f64 * 1e-9 / TARE_TIME_CONSTANT_S).min(1.0);
        match &mut self.bias {
            None => self.bias = Some(v),
            Some(b) => {
                for i in 0..6 {
                    b[i] += alpha * (v[i] - b[i]);
                }
            }
        }
    }

    /// The current sensor bias `[f; τ]` (zero before any sample or without taring).
    pub fn bias(&self) -> [f64; 6] {
        self.bias.unwrap_or([0.0; 6])
    }

    /// The slip state for the current inputs at time `now` (the next sequence number);
    /// `rejected` marks that an input was rejected since the last state.
    pub fn compute(&mut self, now: u64, rejected: bool) -> SlipState {
        let mut status = 0;
        if rejected {
            status |= SlipStatus::REJECTED_INPUT;
        }
        let mut state = SlipState {
            header: Header::new(self.seq, now, 0),
            ..Default::default()
        };
        let wrench = match self.wrench {
            Some((w, at)) if now.saturating_sub(at) <= self.settings.stale_after_ns => Some(w),
            Some((w, _)) => {
                status |= SlipStatus::STALE_WRENCH;
                state.wrench_seq = w.header.seq;
                state.header.source_stamp_ns = w.header.source_stamp_ns;
                None
            }
            None => {
                status |= SlipStatus::STALE_WRENCH;
                None
            }
        };
        let grasp = match self.grasp {
            Some((g, at)) => {
                state.grasp_seq = g.header.seq;
                if now.saturating_sub(at) > self.settings.grasp_timeout_ns {
                    status |= SlipStatus::STALE_GRASP;
                }
                if g.grasped == 0 {
                    status |= SlipStatus::NO_GRASP;
                }
                Some(g)
            }
            None => {
                status |= SlipStatus::NO_GRASP;
                None
            }
        };
        let boundary = match (&mut self.monitor, &grasp) {
            (None, _) => {
                status |= SlipStatus::NO_MODEL;
                None
            }
            (Some(m), Some(g)) => {
                let b = m.boundary(g);
                if b.is_none() {
                    status |= SlipStatus::UNCERTAIN_MODEL;
                }
                b
            }
            (Some(_), None) => None,
        };
        if let Some(b) = &boundary {
            state.f_slip_mean = b.f_mean;
            state.f_slip_lower = b.f_lower;
            state.tau_slip_mean = b.tau_mean;
            state.tau_slip_lower = b.tau_lower;
            if b.uncertain {
                status |= SlipStatus::UNCERTAIN_MODEL;
            }
        }
        // A margin only from a fresh wrench: a stale state carries NaN, never an old number
        // that looks fresh.
        state.margin = f64::NAN;
        state.f_t = f64::NAN;
        state.tau_n = f64::NAN;
        if let (Some(w), Some(m), Some(b)) = (wrench, &self.monitor, &boundary) {
            let z = self.bias();
            let force = [w.force[0] - z[0], w.force[1] - z[1], w.force[2] - z[2]];
            let torque = [w.torque[0] - z[3], w.torque[1] - z[4], w.torque[2] - z[5]];
            let e = m.evaluate(&force, &torque, b);
            state.wrench_seq = w.header.seq;
            state.header.source_stamp_ns = w.header.source_stamp_ns;
            state.f_t = e.f_t;
            state.tau_n = e.tau_n;
            state.margin = e.margin;
            state.mode = e.mode as u32;
            if e.beyond {
                status |= SlipStatus::BEYOND_BOUNDARY;
            }
        } else {
            state.mode = SlipMode::Unknown as u32;
        }
        state.status = SlipStatus(status);
        self.seq += 1;
        state
    }
}

impl<S: Service> SlipLoop<S> {
    /// Opens every service of the loop on `node`.
    pub fn new(
        node: &Node<S>,
        settings: SlipLoopSettings,
        monitor: Option<SlipMonitor>,
        recorder: LoopRecorder,
    ) -> Result<Self, SlipLoopError> {
        let n = &settings.names;
        let (wn, gn, sn, tn) = (n.wrench(), n.grasp(), n.slip(), n.slip_stats());
        let wrench_sub = qos::open_data::<S, WrenchSample>(node, &wn)
            .map_err(|e| service_err(&wn, e))?
            .subscriber_builder()
            .create()
            .map_err(|e| service_err(&wn, e))?;
        let grasp_sub = qos::open_data::<S, GraspState>(node, &gn)
            .map_err(|e| service_err(&gn, e))?
            .subscriber_builder()
            .create()
            .map_err(|e| service_err(&gn, e))?;
        let slip_pub = Publication::open(node, sn)?;
        let stats_pub = Publication::open(node, tn)?;
        Ok(Self {
            core: SlipCore::new(settings, monitor),
            wrench_sub,
            grasp_sub,
            slip_pub,
            stats_pub,
            stats_seq: 0,
            last_stats_ns: monotonic_ns(),
            recorder,
            was_stale: false,
            receive_errors: 0,
            loans: 0,
            health: Default::default(),
        })
    }

    /// Counts wrench and grasp samples on these health counters (of the process's
    /// [`super::health::HealthBoard`]) instead of private ones.
    pub fn with_health(mut self, wrench: Arc<InputCounter>, grasp: Arc<InputCounter>) -> Self {
        self.health = (wrench, grasp);
        self
    }

    /// Statistics so far.
    pub fn statistics(&self) -> LoopStatistics {
        self.recorder.statistics()
    }

    /// Samples loaned from iceoryx2 so far (slip states and statistics). iceoryx2 0.10 heap-
    /// allocates one small shared-state object per loan (`Rc::new` in
    /// `port/details/chunk_mut_shared_state.rs`); this count lets the allocation test tell
    /// those apart from glance's own code, which allocates nothing per tick.
    pub fn samples_loaned(&self) -> u64 {
        self.loans
    }

    /// Receive errors so far (e.g. a dead publisher's segment that could not be read).
    pub fn receive_errors(&self) -> u64 {
        self.receive_errors
    }

    /// Takes every new sample, keeps the newest valid one, counts the rest. Returns whether a
    /// sample was rejected.
    fn ingest(&mut self, now: u64) -> bool {
        let mut rejected = false;
        let mut fresh = 0u64;
        loop {
            match self.wrench_sub.receive() {
                Ok(Some(sample)) => {
                    let ok = self.core.offer_wrench(&sample, now);
                    self.health.0.record(&sample.header, ok);
                    if ok {
                        fresh += 1;
                    } else {
                        rejected = true;
                        self.recorder.rejected(1);
                    }
                }
                Ok(None) => break,
                Err(_) => {
                    self.receive_errors += 1;
                    break;
                }
            }
        }
        self.recorder.superseded(fresh.saturating_sub(1));
        loop {
            match self.grasp_sub.receive() {
                Ok(Some(sample)) => {
                    let ok = self.core.offer_grasp(&sample, now);
                    self.health.1.record(&sample.header, ok);
                    if !ok {
                        rejected = true;
                        self.recorder.rejected(1);
                    }
                }
                Ok(None) => break,
                Err(_) => {
                    self.receive_errors += 1;
                    break;
                }
            }
        }
        rejected
    }

    /// The current sensor bias `[f; τ]` (zero before any sample or without taring).
    pub fn bias(&self) -> [f64; 6] {
        self.core.bias()
    }

    /// One tick: ingest, compute, publish, and every `stats_interval` the statistics.
    pub fn tick(&mut self, tick: &Tick) -> Result<SlipState, SlipLoopError> {
        self.recorder.tick(tick);
        let start = monotonic_ns();
        let rejected = self.ingest(start);
        let state = self.core.compute(start, rejected);
        let stale = state.status.has(SlipStatus::STALE_WRENCH);
        if stale {
            self.recorder.stale();
        }
        if stale != self.was_stale {
            // A rare transition, not the steady state: logging may allocate here.
            if stale {
                tracing::warn!(service = %self.core.settings.names.wrench(), "wrench stream stale: margins are marked STALE");
            } else {
                tracing::info!(service = %self.core.settings.names.wrench(), "wrench stream fresh again");
            }
            self.was_stale = stale;
        }
        self.loans += 1;
        self.slip_pub.publish_valid(state)?;
        let end = monotonic_ns();
        self.recorder.compute(end - start);
        if end.saturating_sub(self.last_stats_ns) >= self.core.settings.stats_interval_ns {
            self.last_stats_ns = end;
            self.publish_stats(end)?;
        }
        Ok(state)
    }

    fn publish_stats(&mut self, now: u64) -> Result<(), SlipLoopError> {
        let mut stats = LoopStatistics::default();
        self.recorder.write_into(&mut stats);
        stats.header = Header::new(self.stats_seq, now, now);
        self.loans += 1;
        self.stats_pub.publish_valid(stats)?;
        self.stats_seq += 1;
        Ok(())
    }
}
