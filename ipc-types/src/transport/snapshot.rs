//! Snapshot request-response services (`vctp/map/snapshot`, `vctp/cost/snapshot`).
//!
//! Protocol: the client sends a [`SnapshotRequest`] and notifies the same-named event
//! service with [`event_ids::SAMPLE`]; the server (which also answers on its liveness
//! interval) responds with a slice `[T]` and user header `H` and notifies
//! [`event_ids::RESPONSE`]; the client waits on its listener, then receives.

use core::fmt::Debug;
use core::time::Duration;
use std::time::Instant;

use iceoryx2::port::client::Client;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, request_response};

use super::error::TransportError;
use super::node::service_name;
use super::settings::{event_ids, SnapshotSettings};
use super::stream::{drain_listener, open_event, EventSummary};
use crate::seq::SeqCounter;
use crate::snapshot::SnapshotRequest;
use crate::time::monotonic_ns;
use crate::PROTOCOL_VERSION;

/// The request-response port factory of a snapshot service.
pub type SnapshotService<T, H> =
    request_response::PortFactory<ipc::Service, SnapshotRequest, (), [T], H>;

/// Opens (or creates) a snapshot service with the contract's settings.
pub fn open_snapshot_service<T, H>(
    node: &Node<ipc::Service>,
    settings: &SnapshotSettings,
) -> Result<SnapshotService<T, H>, TransportError>
where
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    node.service_builder(&service_name(settings.name)?)
        .request_response::<SnapshotRequest, [T]>()
        .response_user_header::<H>()
        .max_servers(2)
        .max_clients(settings.max_clients)
        .max_active_requests_per_client(settings.max_active_requests_per_client)
        .max_response_buffer_size(1)
        .max_borrowed_responses_per_pending_response(1)
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
        .open_or_create()
        .map_err(|e| TransportError::service(settings.name, "request-response", e))
}

/// Serves snapshots: answers every pending request with the current state.
#[derive(Debug)]
pub struct SnapshotServer<T, H>
where
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    name: &'static str,
    service: SnapshotService<T, H>,
    server: Server<ipc::Service, SnapshotRequest, (), [T], H>,
    events: EventPorts,
}

/// A snapshot service's event service, with one side's listener and a notifier.
#[derive(Debug)]
struct EventPorts {
    _event: event::PortFactory<ipc::Service>,
    listener: Listener<ipc::Service>,
    notifier: Notifier<ipc::Service>,
}

impl EventPorts {
    /// The event service of a snapshot service `name` with this side's listener and
    /// a notifier announcing `notify` (a server answers RESPONSE, a client SAMPLE).
    fn open(
        node: &Node<ipc::Service>,
        name: &'static str,
        notify: usize,
    ) -> Result<Self, TransportError> {
        let event = open_event(node, name)?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| TransportError::port(name, "listener", e))?;
        let notifier = event
            .notifier_builder()
            .default_event_id(EventId::new(notify))
            .create()
            .map_err(|e| TransportError::port(name, "notifier", e))?;
        Ok(Self {
            _event: event,
            listener,
            notifier,
        })
    }

    /// Announces a request (client) or the answers (server).
    fn notify(&self, name: &str) -> Result<(), TransportError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| TransportError::io(name, "notify", e))
    }
}

impl<T, H> SnapshotServer<T, H>
where
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + Copy + Default + 'static,
{
    /// Creates the server (PowerOfTwo response allocation) and its event ports.
    pub fn create(
        node: &Node<ipc::Service>,
        settings: &SnapshotSettings,
    ) -> Result<Self, TransportError> {
        let service = open_snapshot_service::<T, H>(node, settings)?;
        let server = service
            .server_builder()
            .initial_max_slice_len(settings.initial_max_slice_len.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_responses_per_request(1)
            .create()
            .map_err(|e| TransportError::port(settings.name, "server", e))?;
        let events = EventPorts::open(node, settings.name, event_ids::RESPONSE)?;
        Ok(Self {
            name: settings.name,
            service,
            server,
            events,
        })
    }

    /// The listener (request notifications) to attach to a WaitSet.
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.events.listener
    }

    /// Reads pending events without blocking.
    pub fn drain_events(&self) -> Result<EventSummary, TransportError> {
        drain_listener(&self.events.listener, self.name)
    }

    /// Answers every pending request with `header` and `len` elements `fill(k)`.
    /// Returns the number of requests answered. Requests of another
    /// `schema_version` are answered too (the response carries ours).
    pub fn serve_with<F: FnMut(usize) -> T>(
        &self,
        header: &H,
        len: usize,
        mut fill: F,
    ) -> Result<usize, TransportError> {
        let mut answered = 0;
        while let Some(request) = self
            .server
            .receive()
            .map_err(|e| TransportError::io(self.name, "receive request", e))?
        {
            let mut response = request
                .loan_slice_uninit(len)
                .map_err(|e| TransportError::io(self.name, "loan response", e))?;
            *response.user_header_mut() = *header;
            let response = response.write_from_fn(&mut fill);
            response
                .send()
                .map_err(|e| TransportError::io(self.name, "send response", e))?;
            answered += 1;
        }
        if answered > 0 {
            self.events.notify(self.name)?;
        }
        Ok(answered)
    }

    /// Whether requests are waiting.
    pub fn has_requests(&self) -> Result<bool, TransportError> {
        self.server
            .has_requests()
            .map_err(|e| TransportError::io(self.name, "has_requests", e))
    }

    /// Removes resources of dead nodes on this service.
    pub fn try_cleanup_dead_nodes(&self) -> u64 {
        self.service.try_cleanup_dead_nodes().cleanups
    }
}

/// Requests snapshots.
#[derive(Debug)]
pub struct SnapshotClient<T, H>
where
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    name: &'static str,
    _service: SnapshotService<T, H>,
    client: Client<ipc::Service, SnapshotRequest, (), [T], H>,
    events: EventPorts,
    seq: SeqCounter,
}

impl<T, H> SnapshotClient<T, H>
where
    T: Debug + ZeroCopySend + Copy + 'static,
    H: Debug + ZeroCopySend + Copy + Default + 'static,
{
    /// Creates the client and its event ports.
    pub fn create(
        node: &Node<ipc::Service>,
        settings: &SnapshotSettings,
    ) -> Result<Self, TransportError> {
        let service = open_snapshot_service::<T, H>(node, settings)?;
        let client = service
            .client_builder()
            .create()
            .map_err(|e| TransportError::port(settings.name, "client", e))?;
        let events = EventPorts::open(node, settings.name, event_ids::SAMPLE)?;
        Ok(Self {
            name: settings.name,
            _service: service,
            client,
            events,
            seq: SeqCounter::new(),
        })
    }

    /// Sends one request and waits (event-driven, bounded by `timeout`) for the
    /// response; returns its user header and a copy of its payload. The caller
    /// validates the header against the payload length (`crate::check`).
    pub fn request(&mut self, timeout: Duration) -> Result<(H, Vec<T>), TransportError> {
        self.request_with(timeout, |h, payload| (*h, payload.to_vec()))
    }

    /// [`SnapshotClient::request`] that hands the response's header and payload to
    /// `read` in place (in shared memory, no copy) and returns what `read` returns:
    /// a whole field can be converted without holding a second copy of it.
    pub fn request_with<R>(
        &mut self,
        timeout: Duration,
        read: impl FnOnce(&H, &[T]) -> R,
    ) -> Result<R, TransportError> {
        let request = SnapshotRequest {
            schema_version: PROTOCOL_VERSION,
            flags: 0,
            seq: self.seq.next_seq(),
            sent_ns: monotonic_ns(),
        };
        let pending = self
            .client
            .send_copy(request)
            .map_err(|e| TransportError::io(self.name, "send request", e))?;
        self.events.notify(self.name)?;
        let start = Instant::now();
        loop {
            if let Some(response) = pending
                .receive()
                .map_err(|e| TransportError::io(self.name, "receive response", e))?
            {
                return Ok(read(response.user_header(), response.payload()));
            }
            let elapsed = start.elapsed();
            if elapsed >= timeout {
                return Err(TransportError::Timeout {
                    service: self.name.to_string(),
                    timeout_ms: u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX),
                });
            }
            // Bounded slices: a notification lost to a server restart still ends in time.
            let slice = (timeout - elapsed).min(Duration::from_millis(50));
            self.events
                .listener
                .timed_wait(|_| {}, slice)
                .map_err(|e| TransportError::io(self.name, "listener wait", e))?;
        }
    }
}
