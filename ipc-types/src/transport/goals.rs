//! `vctp/plan/goals`: a fixed-size [`GoalRequest`] payload without user header
//! (docs/ipc.md), any number of client publishers, plannerd subscribes. Each
//! publisher notifies the same-named event service after sending.

use super::settings::event_ids;
use super::{open_event, service_name, StreamSettings, TransportError};
use crate::{monotonic_ns, GoalRequest, SeqCounter, PROTOCOL_VERSION};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

/// A goal request for `goal_id` from `start` (x_m, y_m, psi_rad) to `goal` (x_m,
/// y_m), no flags; [`GoalPublisher::send`] fills in the version and stamps.
pub fn goal_request(goal_id: u64, start: (f64, f64, f64), goal: (f64, f64)) -> GoalRequest {
    GoalRequest {
        goal_id,
        start_x_m: start.0,
        start_y_m: start.1,
        start_psi_rad: start.2,
        goal_x_m: goal.0,
        goal_y_m: goal.1,
        ..GoalRequest::default()
    }
}

/// The goal service with its contract settings.
pub type GoalService = publish_subscribe::PortFactory<ipc::Service, GoalRequest, ()>;

fn err(port: &'static str, e: impl core::fmt::Debug) -> TransportError {
    TransportError::Port {
        service: crate::services::PLAN_GOALS.to_string(),
        port,
        reason: super::error::reason(e),
    }
}

/// Opens (or creates) `vctp/plan/goals`.
pub fn open_goal_service(node: &Node<ipc::Service>) -> Result<GoalService, TransportError> {
    let s: &StreamSettings = &super::settings::PLAN_GOALS;
    node.service_builder(&service_name(s.name)?)
        .publish_subscribe::<GoalRequest>()
        .history_size(s.history_size)
        .subscriber_max_buffer_size(s.subscriber_max_buffer_size)
        .max_publishers(s.max_publishers)
        .max_subscribers(s.max_subscribers)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| TransportError::Service {
            service: s.name.to_string(),
            pattern: "publish-subscribe",
            reason: super::error::reason(e),
        })
}

/// plannerd's side: subscriber + listener.
#[derive(Debug)]
pub struct GoalSubscriber {
    _service: GoalService,
    subscriber: Subscriber<ipc::Service, GoalRequest, ()>,
    _event: event::PortFactory<ipc::Service>,
    listener: Listener<ipc::Service>,
}

impl GoalSubscriber {
    /// Creates the subscriber (requesting the service's history) and its listener.
    pub fn create(node: &Node<ipc::Service>) -> Result<Self, TransportError> {
        let s = &super::settings::PLAN_GOALS;
        let service = open_goal_service(node)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(s.subscriber_buffer_size)
            .create()
            .map_err(|e| err("subscriber", e))?;
        let ev = open_event(node, s.name)?;
        let listener = ev
            .listener_builder()
            .create()
            .map_err(|e| err("listener", e))?;
        Ok(Self {
            _service: service,
            subscriber,
            _event: ev,
            listener,
        })
    }

    /// The listener to attach to a WaitSet.
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Every goal received since the last call, oldest first (drains events too).
    pub fn take_all(&self) -> Result<Vec<GoalRequest>, TransportError> {
        super::drain_listener(&self.listener, crate::services::PLAN_GOALS)?;
        let mut out = Vec::new();
        while let Some(s) = self.subscriber.receive().map_err(|e| err("receive", e))? {
            out.push(*s.payload());
        }
        Ok(out)
    }
}

/// A client's side: publisher + notifier; stamps `seq` and `sent_ns`.
#[derive(Debug)]
pub struct GoalPublisher {
    _service: GoalService,
    publisher: Publisher<ipc::Service, GoalRequest, ()>,
    _event: event::PortFactory<ipc::Service>,
    notifier: Notifier<ipc::Service>,
    seq: SeqCounter,
}

impl GoalPublisher {
    /// Creates the publisher and its notifier.
    pub fn create(node: &Node<ipc::Service>) -> Result<Self, TransportError> {
        let s = &super::settings::PLAN_GOALS;
        let service = open_goal_service(node)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(|e| err("publisher", e))?;
        let ev = open_event(node, s.name)?;
        let notifier = ev
            .notifier_builder()
            .default_event_id(EventId::new(event_ids::SAMPLE))
            .create()
            .map_err(|e| err("notifier", e))?;
        Ok(Self {
            _service: service,
            publisher,
            _event: ev,
            notifier,
            seq: SeqCounter::new(),
        })
    }

    /// Sends `goal` (its `schema_version`, `seq` and `sent_ns` are set here) and
    /// notifies. Returns the `seq` used.
    pub fn send(&mut self, mut goal: GoalRequest) -> Result<u64, TransportError> {
        goal.schema_version = PROTOCOL_VERSION;
        goal.seq = self.seq.next_seq();
        goal.sent_ns = monotonic_ns();
        self.publisher.send_copy(goal).map_err(|e| err("send", e))?;
        self.notifier.notify().map_err(|e| err("notify", e))?;
        Ok(goal.seq)
    }

    /// Number of subscribers connected (plannerd is one).
    pub fn subscriber_count(&self) -> usize {
        self._service.dynamic_config().number_of_subscribers()
    }

    /// Delivers history to subscribers that joined after the send.
    pub fn update_connections(&self) -> Result<(), TransportError> {
        self.publisher
            .update_connections()
            .map_err(|e| err("update_connections", e))
    }
}
