use core::fmt::Debug;
use std::time::Duration;

use glance_ipc::{LoopStatistics, ServiceNames, ServicePrefix, ServicePrefixError, SlipState, qos};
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
pub struct Subscription<T: Debug + ZeroCopySend + 'static> {
    service: ServiceName,
    subscriber: Subscriber<ipc::Service, T, ()>,
    event: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    listener: Option<Listener<ipc::Service>>,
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
    pub fn subscribe<T: Debug + ZeroCopySend + 'static>(
        &self,
        service: ServiceName,
    ) -> Result<Subscription<T>, AttachError> {
        self.subscribe_with(service, qos::Qos::STREAM)
    }

    /// Subscribes to `service` carrying `T` with `qos`, which must match the publisher's
    /// (glance publishes camera frames with [`qos::Qos::IMAGE`]).
    pub fn subscribe_with<T: Debug + ZeroCopySend + 'static>(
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
}

impl<T: Debug + ZeroCopySend + 'static> Subscription<T> {
    /// Applies `f` to the next queued sample where it lies in shared memory; `None` when
    /// nothing is queued. Never blocks.
    pub fn poll_with<R>(&self, mut f: impl FnMut(&T) -> R) -> Result<Option<R>, AttachError> {
        self.receive_map(&mut f)
    }

    /// Applies `f` to the next queued sample in shared memory, without copying it.
    fn receive_map<R>(&self, f: &mut impl FnMut(&T) -> R) -> Result<Option<R>, AttachError> {
        self.subscriber
            .receive()
            .map(|s| s.map(|s| f(&s)))
            .map_err(|e| AttachError::Receive {
                service: self.service.to_string(),
                message: format!("{e:?}"),
            })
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

impl<T: Debug + ZeroCopySend + Copy + 'static> Subscription<T> {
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
