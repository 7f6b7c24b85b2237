use core::fmt::Debug;
use std::cell::Cell;
use std::time::{Duration, Instant};

use glance_ipc::health::HEALTH_STALE_NS;
use glance_ipc::{
    LoopStatistics, PoseEstimate, ProcessHealth, ProcessKind, ServiceNames, ServicePrefix,
    ServicePrefixError, ShapeSummary, SlipState, TouchAction, Validate, qos,
};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{Node, NodeBuilder, ServiceName, SignalHandlingMode, ZeroCopySend, ipc};

/// Errors attaching to glance or reading from it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AttachError {
    /// The prefix is not valid.
    #[error(transparent)]
    Prefix(#[from] ServicePrefixError),
    /// The iceoryx2 node could not be created.
    #[error("iceoryx2 node: {0}")]
    Node(String),
    /// A service could not be opened.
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
}

/// A connection to one glance instance (one service prefix).
pub struct Glance {
    node: Node<ipc::Service>,
    names: ServiceNames,
}

/// A typed subscription. Its wake-up listener is attached on the first blocking
/// [`Subscription::next`]: a client that only polls with [`Subscription::latest`] costs the
/// publisher no notification syscall.
///
/// Every received sample is checked ([`Validate`]) before the caller sees it: a sample that
/// fails is counted ([`Subscription::rejected`]) and skipped. [`Subscription::is_stale`] tells
/// when the stream stopped (its publisher died or hangs); the subscription needs no re-attach
/// when the publisher comes back.
pub struct Subscription<T: Debug + ZeroCopySend + Validate + 'static> {
    service: ServiceName,
    subscriber: Subscriber<ipc::Service, T, ()>,
    event: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    listener: Option<Listener<ipc::Service>>,
    rejected: Cell<u64>,
    last_valid: Cell<Option<Instant>>,
    last_seq: Cell<Option<u64>>,
    missed: Cell<u64>,
}

impl Glance {
    /// Attaches to the instance with service prefix `prefix` (glance's default is `"glance"`).
    /// Does not need the daemon to be running; services are opened or created on demand.
    pub fn attach(prefix: &str) -> Result<Self, AttachError> {
        let prefix = ServicePrefix::new(prefix)?;
        glance::node::daemon::quiet_iceoryx2_log();
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| AttachError::Node(format!("{e:?}")))?;
        Ok(Self {
            node,
            names: ServiceNames::new(prefix),
        })
    }

    /// The service names of this instance.
    pub fn names(&self) -> &ServiceNames {
        &self.names
    }

    /// The iceoryx2 node, for users who open further ports themselves.
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// Subscribes to `service` carrying `T`, with the stream QoS.
    pub fn subscribe<T: Debug + ZeroCopySend + Validate + 'static>(
        &self,
        service: ServiceName,
    ) -> Result<Subscription<T>, AttachError> {
        self.subscribe_with(service, qos::Qos::STREAM)
    }

    /// Subscribes to `service` carrying `T` with `qos`, which must match the publisher's
    /// (glance publishes camera frames with [`qos::Qos::IMAGE`]).
    pub fn subscribe_with<T: Debug + ZeroCopySend + Validate + 'static>(
        &self,
        service: ServiceName,
        qos: qos::Qos,
    ) -> Result<Subscription<T>, AttachError> {
        let err = |e: String| AttachError::Service {
            service: service.to_string(),
            message: e,
        };
        let subscriber = qos::open_data_with::<ipc::Service, T>(&self.node, &service, qos)
            .map_err(|e| err(format!("{e:?}")))?
            .subscriber_builder()
            .create()
            .map_err(|e| err(format!("{e:?}")))?;
        let event = qos::open_event(&self.node, &service).map_err(|e| err(format!("{e:?}")))?;
        Ok(Subscription {
            service,
            subscriber,
            event,
            listener: None,
            rejected: Cell::new(0),
            last_valid: Cell::new(None),
            last_seq: Cell::new(None),
            missed: Cell::new(0),
        })
    }

    /// Slip states, one per slip-loop tick.
    pub fn slip(&self) -> Result<Subscription<SlipState>, AttachError> {
        self.subscribe(self.names.slip())
    }

    /// Slip-loop statistics, 1 Hz.
    pub fn slip_stats(&self) -> Result<Subscription<LoopStatistics>, AttachError> {
        self.subscribe(self.names.slip_stats())
    }

    /// Camera-to-robot pose estimates, one per processed camera frame (30 Hz).
    pub fn pose(&self) -> Result<Subscription<PoseEstimate>, AttachError> {
        self.subscribe(self.names.pose())
    }

    /// The next touch of touch planning, after each model update.
    pub fn touch_action(&self) -> Result<Subscription<TouchAction>, AttachError> {
        self.subscribe(self.names.touch_action())
    }

    /// The touch model's shape summary, after each model update.
    pub fn touch_shape(&self) -> Result<Subscription<ShapeSummary>, AttachError> {
        self.subscribe(self.names.touch_shape())
    }

    /// Health reports of one glance process, every 50 ms: its liveness and per-input counts.
    pub fn health(&self, process: ProcessKind) -> Result<ProcessWatch, AttachError> {
        Ok(ProcessWatch {
            process,
            reports: self.subscribe(self.names.health(process))?,
            last: None,
        })
    }
}

/// Whether a glance process is alive, from its health reports: alive while a report arrived
/// within [`HEALTH_STALE_NS`] (two report periods). Touch planning and task gating publish
/// only on demand, so this is how a client tells a quiet process from a dead one.
pub struct ProcessWatch {
    process: ProcessKind,
    reports: Subscription<ProcessHealth>,
    last: Option<ProcessHealth>,
}

impl ProcessWatch {
    /// Takes new reports and says whether the process is alive. Never blocks or allocates.
    pub fn alive(&mut self) -> Result<bool, AttachError> {
        if let Some(h) = self.reports.latest()? {
            self.last = Some(h);
        }
        Ok(!self.reports.is_stale(Duration::from_nanos(HEALTH_STALE_NS)))
    }

    /// The newest report (possibly of a process that has since died).
    pub fn last_report(&self) -> Option<&ProcessHealth> {
        self.last.as_ref()
    }

    /// The process watched.
    pub fn process(&self) -> ProcessKind {
        self.process
    }
}

impl<T: Debug + ZeroCopySend + Validate + 'static> Subscription<T> {
    /// Applies `f` to the next queued sample where it lies in shared memory; `None` when
    /// nothing is queued. Never blocks.
    pub fn poll_with<R>(&self, mut f: impl FnMut(&T) -> R) -> Result<Option<R>, AttachError> {
        self.receive_map(&mut f)
    }

    /// Applies `f` to the next queued valid sample in shared memory, without copying it;
    /// invalid ones are counted and dropped.
    fn receive_map<R>(&self, f: &mut impl FnMut(&T) -> R) -> Result<Option<R>, AttachError> {
        loop {
            let sample = self
                .subscriber
                .receive()
                .map_err(|e| AttachError::Receive {
                    service: self.service.to_string(),
                    message: format!("{e:?}"),
                })?;
            let Some(sample) = sample else {
                return Ok(None);
            };
            if sample.check().is_ok() {
                self.last_valid.set(Some(Instant::now()));
                let seq = Validate::header(&*sample).seq;
                // A jump forward: samples the queue overwrote before this client read them
                // (a slow reader never blocks a publisher; it loses the oldest instead).
                if let Some(last) = self.last_seq.get()
                    && seq > last + 1
                {
                    self.missed.set(self.missed.get() + (seq - last - 1));
                }
                self.last_seq.set(Some(seq));
                return Ok(Some(f(&sample)));
            }
            self.rejected.set(self.rejected.get() + 1);
        }
    }

    /// Samples this client missed so far: sequence numbers skipped between the samples it
    /// took, because its queue overflowed while it read too slowly (the publisher overwrote
    /// the oldest instead of waiting). [`Subscription::latest`] takes every queued sample,
    /// so discarding older ones is not a miss, nor is a publisher's restart.
    pub fn missed(&self) -> u64 {
        self.missed.get()
    }

    /// Samples rejected by validation so far (never passed to the caller).
    pub fn rejected(&self) -> u64 {
        self.rejected.get()
    }

    /// Time since the newest valid sample was taken from the queue; `None` before the first.
    /// Only samples taken count: call [`Subscription::latest`] or `poll_with` first.
    pub fn age(&self) -> Option<Duration> {
        self.last_valid.get().map(|t| t.elapsed())
    }

    /// True when no valid sample was taken within `max_age` (or ever): the stream's data is
    /// STALE. For the slip state use two slip periods, for pose estimates 100 ms.
    pub fn is_stale(&self, max_age: Duration) -> bool {
        self.age().is_none_or(|a| a > max_age)
    }

    /// Waits up to `timeout` for the next sample and applies `f` to it where it lies in shared
    /// memory (for large messages such as camera frames). A wake-up for data already taken is
    /// absorbed by waiting again until the deadline.
    pub fn next_with<R>(
        &mut self,
        timeout: Duration,
        mut f: impl FnMut(&T) -> R,
    ) -> Result<Option<R>, AttachError> {
        if let Some(r) = self.receive_map(&mut f)? {
            return Ok(Some(r));
        }
        if self.listener.is_none() {
            let listener =
                self.event
                    .listener_builder()
                    .create()
                    .map_err(|e| AttachError::Service {
                        service: self.service.to_string(),
                        message: format!("{e:?}"),
                    })?;
            self.listener = Some(listener);
            // A sample may have arrived before the listener existed.
            if let Some(r) = self.receive_map(&mut f)? {
                return Ok(Some(r));
            }
        }
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return self.receive_map(&mut f);
            }
            let listener = self.listener.as_ref().expect("created above");
            listener
                .timed_wait(|_| {}, left)
                .map_err(|e| AttachError::Receive {
                    service: self.service.to_string(),
                    message: format!("{e:?}"),
                })?;
            if let Some(r) = self.receive_map(&mut f)? {
                return Ok(Some(r));
            }
        }
    }

    /// The service this subscription reads.
    pub fn service(&self) -> &ServiceName {
        &self.service
    }
}

impl<T: Debug + ZeroCopySend + Validate + Copy + 'static> Subscription<T> {
    /// The newest sample, discarding older queued ones; `None` if nothing new arrived.
    /// Never blocks and never allocates: safe to call every cycle of a control loop.
    pub fn latest(&mut self) -> Result<Option<T>, AttachError> {
        let mut newest = None;
        while let Some(s) = self.receive_map(&mut |t: &T| *t)? {
            newest = Some(s);
        }
        Ok(newest)
    }

    /// The next sample in order, waiting up to `timeout` for one to arrive.
    pub fn next(&mut self, timeout: Duration) -> Result<Option<T>, AttachError> {
        self.next_with(timeout, |t| *t)
    }
}
