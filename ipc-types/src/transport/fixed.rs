//! Publish-subscribe services with a fixed-size payload and no user header (the
//! header fields live in the payload): `vctp/plan/goals` ([`crate::GoalRequest`]) and
//! `vctp/vehicle/pose` ([`crate::VehiclePose`]). Each publisher notifies the
//! same-named event service after sending (docs/ipc.md §5.1).

use core::fmt::Debug;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::settings::event_ids;
use super::stream::Stamped;
use super::{open_event, service_name, EventSummary, StreamSettings, TransportError};
use crate::{monotonic_ns, SeqCounter};

/// A fixed-size message type with its service settings.
pub trait FixedMessage: Debug + ZeroCopySend + Stamped + Copy + 'static {
    /// The service and its contract settings.
    const SETTINGS: StreamSettings;
    /// Sets `schema_version` to [`crate::PROTOCOL_VERSION`].
    fn set_version(&mut self);
}

impl FixedMessage for crate::GoalRequest {
    const SETTINGS: StreamSettings = super::settings::PLAN_GOALS;
    fn set_version(&mut self) {
        self.schema_version = crate::PROTOCOL_VERSION;
    }
}

impl FixedMessage for crate::VehiclePose {
    const SETTINGS: StreamSettings = super::pose::VEHICLE_POSE;
    fn set_version(&mut self) {
        self.schema_version = crate::PROTOCOL_VERSION;
    }
}

/// The service of a fixed-size message `T`.
pub type FixedService<T> = publish_subscribe::PortFactory<ipc::Service, T, ()>;

fn err<T: FixedMessage>(port: &'static str, e: impl Debug) -> TransportError {
    TransportError::port(T::SETTINGS.name, port, e)
}

/// Opens (or creates) the service of `T` with its contract settings.
pub fn open_fixed_service<T: FixedMessage>(
    node: &Node<ipc::Service>,
) -> Result<FixedService<T>, TransportError> {
    let s = T::SETTINGS;
    node.service_builder(&service_name(s.name)?)
        .publish_subscribe::<T>()
        .history_size(s.history_size)
        .subscriber_max_buffer_size(s.subscriber_max_buffer_size)
        .max_publishers(s.max_publishers)
        .max_subscribers(s.max_subscribers)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| TransportError::service(s.name, "publish-subscribe", e))
}

/// A consumer's side: subscriber (requesting the service's history) + listener.
#[derive(Debug)]
pub struct FixedSubscriber<T: FixedMessage> {
    service: FixedService<T>,
    subscriber: Subscriber<ipc::Service, T, ()>,
    _event: event::PortFactory<ipc::Service>,
    listener: Listener<ipc::Service>,
}

impl<T: FixedMessage> FixedSubscriber<T> {
    /// Creates the subscriber and its listener.
    pub fn create(node: &Node<ipc::Service>) -> Result<Self, TransportError> {
        let service = open_fixed_service::<T>(node)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(T::SETTINGS.subscriber_buffer_size)
            .create()
            .map_err(|e| err::<T>("subscriber", e))?;
        let ev = open_event(node, T::SETTINGS.name)?;
        let listener = ev
            .listener_builder()
            .create()
            .map_err(|e| err::<T>("listener", e))?;
        Ok(Self {
            service,
            subscriber,
            _event: ev,
            listener,
        })
    }

    /// The listener to attach to a WaitSet.
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Every message received since the last call, oldest first (drains events too).
    pub fn take_all(&self) -> Result<Vec<T>, TransportError> {
        self.take_all_with_events().map(|(v, _)| v)
    }

    /// Like [`Self::take_all`], also returning the listener's events (a dead or a
    /// new publisher shows there).
    pub fn take_all_with_events(&self) -> Result<(Vec<T>, EventSummary), TransportError> {
        let events = super::drain_listener(&self.listener, T::SETTINGS.name)?;
        let mut out = Vec::new();
        while let Some(s) = self
            .subscriber
            .receive()
            .map_err(|e| err::<T>("receive", e))?
        {
            out.push(*s.payload());
        }
        Ok((out, events))
    }

    /// Number of publishers connected.
    pub fn publisher_count(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }
}

/// A producer's side: publisher + notifier; stamps `schema_version`, `seq` and
/// `sent_ns`.
#[derive(Debug)]
pub struct FixedPublisher<T: FixedMessage> {
    service: FixedService<T>,
    publisher: Publisher<ipc::Service, T, ()>,
    _event: event::PortFactory<ipc::Service>,
    notifier: Notifier<ipc::Service>,
    seq: SeqCounter,
}

impl<T: FixedMessage> FixedPublisher<T> {
    /// Creates the publisher and its notifier.
    pub fn create(node: &Node<ipc::Service>) -> Result<Self, TransportError> {
        let service = open_fixed_service::<T>(node)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(|e| err::<T>("publisher", e))?;
        let ev = open_event(node, T::SETTINGS.name)?;
        let notifier = ev
            .notifier_builder()
            .default_event_id(EventId::new(event_ids::SAMPLE))
            .create()
            .map_err(|e| err::<T>("notifier", e))?;
        Ok(Self {
            service,
            publisher,
            _event: ev,
            notifier,
            seq: SeqCounter::new(),
        })
    }

    /// Sends `msg` (its `schema_version`, `seq` and `sent_ns` are set here) and
    /// notifies. Returns the `seq` used.
    pub fn send(&mut self, mut msg: T) -> Result<u64, TransportError> {
        msg.set_version();
        msg.set_seq(self.seq.next_seq());
        msg.set_sent_ns(monotonic_ns());
        self.publisher
            .send_copy(msg)
            .map_err(|e| err::<T>("send", e))?;
        self.notifier.notify().map_err(|e| err::<T>("notify", e))?;
        Ok(msg.seq())
    }

    /// Number of subscribers connected.
    pub fn subscriber_count(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// Delivers history to subscribers that joined after the send.
    pub fn update_connections(&self) -> Result<(), TransportError> {
        self.publisher
            .update_connections()
            .map_err(|e| err::<T>("update_connections", e))
    }

    /// Removes the resources of dead nodes on this service; returns how many.
    pub fn cleanup_dead_nodes(&self) -> u64 {
        self.service.try_cleanup_dead_nodes().cleanups
    }
}
