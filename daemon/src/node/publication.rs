//! A data publisher with its paired event notifier: every glance publication is loan → write →
//! send → notify, so subscribers can either poll or sleep until data arrives.

use core::fmt::Debug;

use glance_ipc::Validate;
use glance_ipc::qos::{self, Qos};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::{Node, PlacementDefault, ServiceName, ZeroCopySend};
use iceoryx2::service::Service;

/// Errors of a [`Publication`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PublicationError {
    /// The service or a port could not be opened or created.
    #[error("service {service}: {message}")]
    Open {
        /// The service name.
        service: String,
        /// The iceoryx2 error.
        message: String,
    },
    /// A sample could not be loaned or sent.
    #[error("publishing on {service}: {message}")]
    Send {
        /// The service name.
        service: String,
        /// The iceoryx2 error.
        message: String,
    },
}

/// A publisher of `T` on one glance service and the notifier of its event service.
pub struct Publication<S: Service, T: Debug + ZeroCopySend + 'static> {
    service: ServiceName,
    publisher: Publisher<S, T, ()>,
    notifier: Notifier<S>,
}

impl<S: Service, T: Debug + ZeroCopySend + 'static> Publication<S, T> {
    /// Opens (or creates) `service` and its event service with glance's stream QoS.
    pub fn open(node: &Node<S>, service: ServiceName) -> Result<Self, PublicationError> {
        Self::open_with(node, service, Qos::STREAM)
    }

    /// Opens (or creates) `service` and its event service with `qos`.
    pub fn open_with(
        node: &Node<S>,
        service: ServiceName,
        qos: Qos,
    ) -> Result<Self, PublicationError> {
        let err = |e: String| PublicationError::Open {
            service: service.to_string(),
            message: e,
        };
        let publisher = qos::open_data_with::<S, T>(node, &service, qos)
            .map_err(|e| err(format!("{e:?}")))?
            .publisher_builder()
            .create()
            .map_err(|e| err(format!("{e:?}")))?;
        let notifier = qos::open_event(node, &service)
            .map_err(|e| err(format!("{e:?}")))?
            .notifier_builder()
            .create()
            .map_err(|e| err(format!("{e:?}")))?;
        Ok(Self {
            service,
            publisher,
            notifier,
        })
    }

    /// Sends `value` zero-copy and wakes sleeping subscribers. A notification without any
    /// listener is not an error.
    pub fn publish(&self, value: T) -> Result<(), PublicationError> {
        let send_err = |e: String| PublicationError::Send {
            service: self.service.to_string(),
            message: e,
        };
        self.publisher
            .loan_uninit()
            .map_err(|e| send_err(format!("{e:?}")))?
            .write_payload(value)
            .send()
            .map_err(|e| send_err(format!("{e:?}")))?;
        let _ = self.notifier.notify();
        Ok(())
    }

    /// Publishes `value` if it passes the check every consumer applies; otherwise logs why
    /// and publishes nothing (returns false), so glance never sends what a receiver would
    /// have to reject.
    pub fn publish_valid(&self, value: T) -> Result<bool, PublicationError>
    where
        T: Validate,
    {
        if let Err(e) = value.check() {
            tracing::error!(service = %self.service, "output failed its own check, not published: {e}");
            return Ok(false);
        }
        self.publish(value).map(|()| true)
    }

    /// Publishes a large message built in place in shared memory: the payload is
    /// default-initialised where it lies, `fill` writes it, then it is sent. Nothing of the
    /// size of `T` passes through the stack (a camera frame is 1.5 MB).
    pub fn publish_in_place(&self, fill: impl FnOnce(&mut T)) -> Result<(), PublicationError>
    where
        T: PlacementDefault,
    {
        let send_err = |e: String| PublicationError::Send {
            service: self.service.to_string(),
            message: e,
        };
        let mut sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| send_err(format!("{e:?}")))?;
        // SAFETY: `placement_default` initialises every field of the payload in place, so the
        // sample is initialised when `assume_init` is called.
        let mut sample = unsafe {
            T::placement_default(sample.payload_mut().as_mut_ptr());
            sample.assume_init()
        };
        fill(sample.payload_mut());
        sample.send().map_err(|e| send_err(format!("{e:?}")))?;
        let _ = self.notifier.notify();
        Ok(())
    }

    /// The service name.
    pub fn service(&self) -> &ServiceName {
        &self.service
    }
}
