//! The safe Rust core behind the C handle: a slip-state subscriber and its wake-up listener.

use std::time::{Duration, Instant};

use glance_ipc::{SCHEMA_VERSION, ServiceNames, ServicePrefix, SlipState, qos};
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{
    LogLevel, Node, NodeBuilder, ServiceName, SignalHandlingMode, ipc_threadsafe,
    set_log_level_from_env_or,
};
use iceoryx2::service::port_factory::event;

use crate::GlanceSlipState;
use crate::error::FfiError;

/// Subscriber of `<prefix>/slip/state`, the object behind a `GlanceSlipSubscriber*`.
///
/// The service is opened exactly as glance's own processes open it (`glance_ipc::qos`), with
/// the wire type `glance_ipc::SlipState`, so the iceoryx2 type check guards the layout too.
/// It uses iceoryx2's thread-safe IPC flavour: a C program may create the subscriber on one
/// thread and use it on another (one thread at a time).
pub struct GlanceSlipSubscriber {
    service: ServiceName,
    subscriber: Subscriber<ipc_threadsafe::Service, SlipState, ()>,
    event: event::PortFactory<ipc_threadsafe::Service>,
    /// Created on the first blocking wait: a client that only polls costs the publisher no
    /// notification.
    listener: Option<Listener<ipc_threadsafe::Service>>,
    // Dropped last: the ports above belong to it.
    _node: Node<ipc_threadsafe::Service>,
}

impl GlanceSlipSubscriber {
    /// Attaches to the glance instance with service prefix `prefix`. The daemon need not be
    /// running yet: the service is opened or created.
    pub(crate) fn new(prefix: &str) -> Result<Self, FfiError> {
        let names = ServiceNames::new(ServicePrefix::new(prefix)?);
        // iceoryx2 logs warnings (e.g. about a missing config file) to stderr by default; a
        // library should not. `IOX2_LOG_LEVEL` still overrides this.
        set_log_level_from_env_or(LogLevel::Error);
        let node = NodeBuilder::new()
            // Never install signal handlers in the host program.
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc_threadsafe::Service>()
            .map_err(|e| FfiError::Node(format!("{e:?}")))?;
        let service = names.slip();
        let err = |message: String| FfiError::Service {
            service: service.to_string(),
            message,
        };
        let subscriber = qos::open_data::<ipc_threadsafe::Service, SlipState>(&node, &service)
            .map_err(|e| err(format!("{e:?}")))?
            .subscriber_builder()
            .create()
            .map_err(|e| err(format!("{e:?}")))?;
        let event = qos::open_event(&node, &service).map_err(|e| err(format!("{e:?}")))?;
        Ok(Self {
            service,
            subscriber,
            event,
            listener: None,
            _node: node,
        })
    }

    /// The next queued state, if any.
    fn receive(&self) -> Result<Option<GlanceSlipState>, FfiError> {
        let sample = self.subscriber.receive().map_err(|e| FfiError::Receive {
            service: self.service.to_string(),
            message: format!("{e:?}"),
        })?;
        let Some(sample) = sample else {
            return Ok(None);
        };
        let state = GlanceSlipState::from(&*sample);
        if state.header.schema_version != SCHEMA_VERSION {
            return Err(FfiError::SchemaVersion {
                service: self.service.to_string(),
                seq: state.header.seq,
                got: state.header.schema_version,
                expected: SCHEMA_VERSION,
            });
        }
        Ok(Some(state))
    }

    /// The newest state, discarding older queued ones; `None` if nothing new arrived. Never
    /// blocks.
    pub(crate) fn latest(&mut self) -> Result<Option<GlanceSlipState>, FfiError> {
        let mut newest = None;
        while let Some(s) = self.receive()? {
            newest = Some(s);
        }
        Ok(newest)
    }

    /// The next state in order, waiting up to `timeout` for one. A wake-up for a state that
    /// was already taken is absorbed by waiting again until the deadline.
    pub(crate) fn wait(&mut self, timeout: Duration) -> Result<Option<GlanceSlipState>, FfiError> {
        if let Some(s) = self.receive()? {
            return Ok(Some(s));
        }
        let deadline = Instant::now() + timeout;
        if self.listener.is_none() {
            let listener =
                self.event
                    .listener_builder()
                    .create()
                    .map_err(|e| FfiError::Service {
                        service: self.service.to_string(),
                        message: format!("{e:?}"),
                    })?;
            self.listener = Some(listener);
            // A state may have arrived before the listener existed.
            if let Some(s) = self.receive()? {
                return Ok(Some(s));
            }
        }
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return self.receive();
            }
            let Some(listener) = &self.listener else {
                return Err(FfiError::Internal("listener missing".into()));
            };
            listener.timed_wait(|_| {}, left).map_err(|e| match e {
                ListenerWaitError::InterruptSignal => {
                    FfiError::Interrupted(self.service.to_string())
                }
                e => FfiError::Wait {
                    service: self.service.to_string(),
                    message: format!("{e:?}"),
                },
            })?;
            if let Some(s) = self.receive()? {
                return Ok(Some(s));
            }
        }
    }
}

// The handle may move between threads of a C program.
const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<GlanceSlipSubscriber>();
};
