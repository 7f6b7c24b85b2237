//! Quality-of-service settings of every glance service, defined once so that every process
//! (daemon, simulator, clients, recorder) opens a service with compatible settings.

use core::fmt::Debug;

use iceoryx2::prelude::{Node, ServiceName, ZeroCopySend};
use iceoryx2::service::Service;
use iceoryx2::service::builder;
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::builder::request_response::{
    RequestResponseOpenError, RequestResponseOpenOrCreateError,
};
use iceoryx2::service::port_factory::{event, publish_subscribe, request_response};

/// Samples a subscriber buffers before the oldest is overwritten. A slow client loses old
/// samples (counted by sequence gaps), it never blocks a publisher.
pub const SUBSCRIBER_BUFFER: usize = 16;
/// The buffer of [`Qos::STREAM`] services whose messages are small (≤ [`SMALL_MESSAGE`]
/// bytes): about 100 ms of 650 Hz samples, so a reader stalled that long (a shared VM's
/// pause) loses nothing. A soak on the development VM lost wrench samples to a 34 ms stall
/// with a 16-sample buffer.
pub const SMALL_MESSAGE_BUFFER: usize = 64;
/// Largest message that gets [`SMALL_MESSAGE_BUFFER`], bytes.
pub const SMALL_MESSAGE: usize = 1024;
/// Samples delivered to a subscriber that attaches late, so it has the latest value at once.
pub const HISTORY: usize = 1;
/// Subscribers per service (clients, recorder, monitors).
pub const MAX_SUBSCRIBERS: usize = 32;
/// Publishers per service: one live source, room for a restarted one before the dead one is
/// cleaned up.
pub const MAX_PUBLISHERS: usize = 4;
/// Nodes per service.
pub const MAX_NODES: usize = 64;

/// Sizing of a publish–subscribe service. The publisher's shared-memory segment holds about
/// `subscribers × buffer + history` samples, so large payloads (images) get a smaller one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Samples a subscriber buffers before the oldest is overwritten.
    pub buffer: usize,
    /// Samples a late subscriber receives at once.
    pub history: usize,
    /// Subscribers per service.
    pub subscribers: usize,
    /// Publishers per service.
    pub publishers: usize,
}

impl Qos {
    /// Small messages at high rate (wrench, slip state, joint states, statistics).
    pub const STREAM: Self = Self {
        buffer: SUBSCRIBER_BUFFER,
        history: HISTORY,
        subscribers: MAX_SUBSCRIBERS,
        publishers: MAX_PUBLISHERS,
    };
    /// Camera frames (~1.5 MB): a consumer that falls behind should see the newest frame,
    /// not a queue of old ones.
    pub const IMAGE: Self = Self {
        buffer: 2,
        history: 1,
        subscribers: 8,
        publishers: 2,
    };
}

impl Qos {
    /// The subscriber buffer of a service carrying `T`: [`SMALL_MESSAGE_BUFFER`] for small
    /// messages on [`Qos::STREAM`], else `buffer`. A function of the type, so every process
    /// that opens the service asks for the same size.
    pub fn buffer_for<T>(&self) -> usize {
        if *self == Self::STREAM && core::mem::size_of::<T>() <= SMALL_MESSAGE {
            SMALL_MESSAGE_BUFFER
        } else {
            self.buffer
        }
    }
}

/// Opens (or creates) the publish–subscribe service `name` carrying `T`, with [`Qos::STREAM`].
pub fn open_data<S: Service, T: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &ServiceName,
) -> Result<publish_subscribe::PortFactory<S, T, ()>, PublishSubscribeOpenOrCreateError> {
    open_data_with(node, name, Qos::STREAM)
}

/// The builder of every glance publish–subscribe service, so that creating and opening use
/// the same settings.
fn data_builder<S: Service, T: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &ServiceName,
    qos: Qos,
) -> builder::publish_subscribe::Builder<T, (), S> {
    node.service_builder(name)
        .publish_subscribe::<T>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(qos.buffer_for::<T>())
        .history_size(qos.history)
        .max_subscribers(qos.subscribers)
        .max_publishers(qos.publishers)
        .max_nodes(MAX_NODES)
}

/// Opens (or creates) the publish–subscribe service `name` carrying `T` with `qos`.
pub fn open_data_with<S: Service, T: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &ServiceName,
    qos: Qos,
) -> Result<publish_subscribe::PortFactory<S, T, ()>, PublishSubscribeOpenOrCreateError> {
    data_builder::<S, T>(node, name, qos).open_or_create()
}

/// Opens the publish–subscribe service `name` carrying `T` with `qos` if it exists, without
/// creating it (for observers such as `glance top`).
pub fn open_existing_data_with<S: Service, T: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &ServiceName,
    qos: Qos,
) -> Result<publish_subscribe::PortFactory<S, T, ()>, PublishSubscribeOpenError> {
    data_builder::<S, T>(node, name, qos).open()
}

fn event_builder<S: Service>(node: &Node<S>, name: &ServiceName) -> builder::event::Builder<S> {
    node.service_builder(name)
        .event()
        .max_notifiers(MAX_PUBLISHERS * 2)
        .max_listeners(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
}

/// Opens (or creates) the event service paired with the data service `name`; publishers
/// notify on it after each sample.
pub fn open_event<S: Service>(
    node: &Node<S>,
    name: &ServiceName,
) -> Result<event::PortFactory<S>, EventOpenOrCreateError> {
    event_builder(node, name).open_or_create()
}

/// Opens the event service paired with the data service `name` if it exists, without
/// creating it.
pub fn open_existing_event<S: Service>(
    node: &Node<S>,
    name: &ServiceName,
) -> Result<event::PortFactory<S>, EventOpenError> {
    event_builder(node, name).open()
}

/// Gate queries a client may have in flight at once.
pub const MAX_ACTIVE_REQUESTS: usize = 4;
/// Clients of a request–response service.
pub const MAX_CLIENTS: usize = 32;
/// Servers of a request–response service: one live, room for a restarted one.
pub const MAX_SERVERS: usize = 2;

/// Opens (or creates) the request–response service `name` (the task gate). A client that
/// sends more than [`MAX_ACTIVE_REQUESTS`] queries without reading the answers gets an error
/// on send; it never blocks the server.
pub fn open_request_response<
    S: Service,
    Req: Debug + ZeroCopySend + 'static,
    Resp: Debug + ZeroCopySend + 'static,
>(
    node: &Node<S>,
    name: &ServiceName,
) -> Result<request_response::PortFactory<S, Req, (), Resp, ()>, RequestResponseOpenOrCreateError> {
    request_response_builder::<S, Req, Resp>(node, name).open_or_create()
}

/// Opens the request–response service `name` if it exists, without creating it.
pub fn open_existing_request_response<
    S: Service,
    Req: Debug + ZeroCopySend + 'static,
    Resp: Debug + ZeroCopySend + 'static,
>(
    node: &Node<S>,
    name: &ServiceName,
) -> Result<request_response::PortFactory<S, Req, (), Resp, ()>, RequestResponseOpenError> {
    request_response_builder::<S, Req, Resp>(node, name).open()
}

fn request_response_builder<
    S: Service,
    Req: Debug + ZeroCopySend + 'static,
    Resp: Debug + ZeroCopySend + 'static,
>(
    node: &Node<S>,
    name: &ServiceName,
) -> builder::request_response::Builder<Req, (), Resp, (), S> {
    node.service_builder(name)
        .request_response::<Req, Resp>()
        .max_active_requests_per_client(MAX_ACTIVE_REQUESTS)
        .max_response_buffer_size(MAX_ACTIVE_REQUESTS)
        .max_clients(MAX_CLIENTS)
        .max_servers(MAX_SERVERS)
        .max_nodes(MAX_NODES)
}
