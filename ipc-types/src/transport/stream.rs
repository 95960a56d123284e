//! Publish-subscribe streams with their same-named event service: the publisher
//! stamps `seq`/`sent_ns`, sends, then notifies; the subscriber's listener is what a
//! WaitSet waits on.

use core::fmt::Debug;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::error::TransportError;
use super::node::service_name;
use super::settings::{event_ids, StreamSettings};
use crate::seq::SeqCounter;
use crate::time::monotonic_ns;

/// A user header with the contract's sequence and send-time fields.
pub trait Stamped {
    /// The `seq` field.
    fn seq(&self) -> u64;
    /// Sets the `seq` field.
    fn set_seq(&mut self, seq: u64);
    /// The `sent_ns` field.
    fn sent_ns(&self) -> u64;
    /// Sets the `sent_ns` field.
    fn set_sent_ns(&mut self, sent_ns: u64);
}

macro_rules! stamped {
    ($($t:ty),*) => {$(
        impl Stamped for $t {
            fn seq(&self) -> u64 { self.seq }
            fn set_seq(&mut self, seq: u64) { self.seq = seq; }
            fn sent_ns(&self) -> u64 { self.sent_ns }
            fn set_sent_ns(&mut self, sent_ns: u64) { self.sent_ns = sent_ns; }
        }
    )*};
}
stamped!(
    crate::MapIncrementHeader,
    crate::CostUpdateHeader,
    crate::RouteHeader,
    crate::GoalRequest,
    crate::VehiclePose,
    crate::PointsHeader,
    crate::StageCounters
);

/// Opens (or creates) the slice publish-subscribe service `settings.name` with
/// payload `[T]` and user header `H`, with the contract's settings.
pub fn open_stream<T, H>(
    node: &Node<ipc::Service>,
    settings: &StreamSettings,
) -> Result<publish_subscribe::PortFactory<ipc::Service, [T], H>, TransportError>
where
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    node.service_builder(&service_name(settings.name)?)
        .publish_subscribe::<[T]>()
        .user_header::<H>()
        .history_size(settings.history_size)
        .subscriber_max_buffer_size(settings.subscriber_max_buffer_size)
        .max_publishers(settings.max_publishers)
        .max_subscribers(settings.max_subscribers)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| TransportError::service(settings.name, "publish-subscribe", e))
}

/// Opens (or creates) the event service named `name` with the contract's event ids
/// (notifier dead/created/dropped events enabled).
pub fn open_event(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<event::PortFactory<ipc::Service>, TransportError> {
    node.service_builder(&service_name(name)?)
        .event()
        .event_id_max_value(event_ids::MAX)
        .max_notifiers(32)
        .max_listeners(32)
        .notifier_dead_event(EventId::new(event_ids::NOTIFIER_DEAD))
        .notifier_created_event(EventId::new(event_ids::NOTIFIER_CREATED))
        .notifier_dropped_event(EventId::new(event_ids::NOTIFIER_DROPPED))
        .open_or_create()
        .map_err(|e| TransportError::service(name, "event", e))
}

/// What a listener reported since the last drain.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EventSummary {
    /// "Sample sent" (or "request sent") notifications.
    pub samples: u64,
    /// "Response sent" notifications.
    pub responses: u64,
    /// Dead-notifier events (a crashed peer was cleaned up).
    pub dead: u64,
    /// Notifier-created events (a new peer appeared).
    pub created: u64,
    /// Notifier-dropped events (a peer shut down).
    pub dropped: u64,
}

/// Reads every pending event of `listener` without blocking.
pub fn drain_listener(
    listener: &Listener<ipc::Service>,
    service: &str,
) -> Result<EventSummary, TransportError> {
    let mut s = EventSummary::default();
    listener
        .try_wait(|e| {
            let n = e.count.max(1);
            match e.id.as_value() {
                event_ids::SAMPLE => s.samples += n,
                event_ids::RESPONSE => s.responses += n,
                event_ids::NOTIFIER_DEAD => s.dead += n,
                event_ids::NOTIFIER_CREATED => s.created += n,
                event_ids::NOTIFIER_DROPPED => s.dropped += n,
                _ => {}
            }
        })
        .map_err(|e| TransportError::io(service, "listener wait", e))?;
    Ok(s)
}

/// The producer side of one stream: publisher + notifier + sequence counter.
#[derive(Debug)]
pub struct StreamPublisher<T, H>
where
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    name: &'static str,
    service: publish_subscribe::PortFactory<ipc::Service, [T], H>,
    publisher: Publisher<ipc::Service, [T], H>,
    _event: event::PortFactory<ipc::Service>,
    notifier: Notifier<ipc::Service>,
    seq: SeqCounter,
}

impl<T, H> StreamPublisher<T, H>
where
    T: Debug + ZeroCopySend + Copy + 'static,
    H: Debug + ZeroCopySend + Stamped + Copy + Default + 'static,
{
    /// Opens the stream and its event service and creates the publisher
    /// (PowerOfTwo allocation, initial slice length from `settings`).
    pub fn create(
        node: &Node<ipc::Service>,
        settings: &StreamSettings,
    ) -> Result<Self, TransportError> {
        let service = open_stream::<T, H>(node, settings)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(settings.initial_max_slice_len.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| TransportError::port(settings.name, "publisher", e))?;
        let event = open_event(node, settings.name)?;
        let notifier = event
            .notifier_builder()
            .default_event_id(EventId::new(event_ids::SAMPLE))
            .create()
            .map_err(|e| TransportError::port(settings.name, "notifier", e))?;
        Ok(Self {
            name: settings.name,
            service,
            publisher,
            _event: event,
            notifier,
            seq: SeqCounter::new(),
        })
    }

    fn io(&self, op: &'static str, e: impl Debug) -> TransportError {
        TransportError::io(self.name, op, e)
    }

    /// Loans `len` elements, fills element k with `fill(k)`, sets the header's `seq`
    /// (next of this publisher) and `sent_ns` (just before sending), sends and
    /// notifies. Returns the `seq` used.
    pub fn publish_with<F: FnMut(usize) -> T>(
        &mut self,
        header: H,
        len: usize,
        fill: F,
    ) -> Result<u64, TransportError> {
        let mut sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| self.io("loan", e))?;
        *sample.user_header_mut() = header;
        self.send_stamped(sample.write_from_fn(fill))
    }

    /// Like [`StreamPublisher::publish_with`], copying `payload` once into the loan
    /// (one `memcpy`: an element-wise fill of a 3 MB payload took ≈ 3 ms, issue 25).
    pub fn publish_slice(&mut self, header: H, payload: &[T]) -> Result<u64, TransportError> {
        let mut sample = self
            .publisher
            .loan_slice_uninit(payload.len())
            .map_err(|e| self.io("loan", e))?;
        *sample.user_header_mut() = header;
        self.send_stamped(sample.write_from_slice(payload))
    }

    /// Stamps `seq` and `sent_ns` (just before sending), sends and notifies.
    fn send_stamped(
        &mut self,
        mut sample: SampleMut<ipc::Service, [T], H>,
    ) -> Result<u64, TransportError> {
        let seq = self.seq.next_seq();
        let h = sample.user_header_mut();
        h.set_seq(seq);
        h.set_sent_ns(monotonic_ns());
        sample.send().map_err(|e| self.io("send", e))?;
        self.notifier.notify().map_err(|e| self.io("notify", e))?;
        Ok(seq)
    }

    /// Delivers history to late joiners and drops dead connections; call on an
    /// interval when idle.
    pub fn update_connections(&self) -> Result<(), TransportError> {
        self.publisher
            .update_connections()
            .map_err(|e| self.io("update_connections", e))
    }

    /// Number of subscribers currently registered on the service.
    pub fn subscriber_count(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// The last `seq` sent (0 before the first).
    pub fn last_seq(&self) -> u64 {
        self.seq.last()
    }

    /// The service, e.g. for `try_cleanup_dead_nodes`.
    pub fn service(&self) -> &publish_subscribe::PortFactory<ipc::Service, [T], H> {
        &self.service
    }
}

/// The consumer side of one stream: subscriber + listener.
#[derive(Debug)]
pub struct StreamSubscriber<T, H>
where
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    name: &'static str,
    service: publish_subscribe::PortFactory<ipc::Service, [T], H>,
    subscriber: Subscriber<ipc::Service, [T], H>,
    _event: event::PortFactory<ipc::Service>,
    listener: Listener<ipc::Service>,
}

impl<T, H> StreamSubscriber<T, H>
where
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    /// Opens the stream and its event service; creates the subscriber (buffer from
    /// `settings`, requesting the service's history) and the listener.
    pub fn create(
        node: &Node<ipc::Service>,
        settings: &StreamSettings,
    ) -> Result<Self, TransportError> {
        let service = open_stream::<T, H>(node, settings)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(settings.subscriber_buffer_size)
            .create()
            .map_err(|e| TransportError::port(settings.name, "subscriber", e))?;
        let event = open_event(node, settings.name)?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| TransportError::port(settings.name, "listener", e))?;
        Ok(Self {
            name: settings.name,
            service,
            subscriber,
            _event: event,
            listener,
        })
    }

    /// The listener to attach to a WaitSet.
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Reads all pending events without blocking.
    pub fn drain_events(&self) -> Result<EventSummary, TransportError> {
        drain_listener(&self.listener, self.name)
    }

    /// The next received sample, if any (never blocks).
    #[allow(clippy::type_complexity)]
    pub fn receive(&self) -> Result<Option<Sample<ipc::Service, [T], H>>, TransportError> {
        self.subscriber
            .receive()
            .map_err(|e| TransportError::io(self.name, "receive", e))
    }

    /// Removes resources of dead nodes on this service; returns how many were
    /// cleaned up (a cleaned-up notifier emits the dead event to listeners).
    pub fn try_cleanup_dead_nodes(&self) -> u64 {
        self.service.try_cleanup_dead_nodes().cleanups
    }

    /// Number of publishers currently connected to the service.
    pub fn publisher_count(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    /// The service name.
    pub fn name(&self) -> &'static str {
        self.name
    }
}
