//! The contract's service settings (docs/ipc.md, "Services"). Every party opens a
//! service with the same settings, so whichever process comes first creates it right.

use core::time::Duration;

/// Event IDs used on the same-named event services.
pub mod event_ids {
    /// Data services: a new sample was sent. Snapshot services: a request was sent.
    pub const SAMPLE: usize = 1;
    /// Snapshot services: a response was sent.
    pub const RESPONSE: usize = 2;
    /// Emitted by iceoryx2 when a dead notifier (crashed publisher/server) is cleaned up.
    pub const NOTIFIER_DEAD: usize = 3;
    /// Emitted by iceoryx2 when a notifier (a new publisher/server) is created.
    pub const NOTIFIER_CREATED: usize = 4;
    /// Emitted by iceoryx2 when a notifier is dropped (orderly shutdown).
    pub const NOTIFIER_DROPPED: usize = 5;
    /// Largest event id of the contract.
    pub const MAX: usize = 15;
}

/// Settings of one publish-subscribe service and its ports.
///
/// Shared memory: a publisher preallocates (max_subscribers × (buffer + 2 borrowed))
/// plus history plus 2 loans samples of its current maximum slice length (sparse
/// files under `/dev/shm`; only written samples take memory). Keep these small for
/// the cost stream, whose full updates are 288 B × cells each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamSettings {
    /// Service name.
    pub name: &'static str,
    /// Samples kept for late joiners (delivered on the publisher's next send or
    /// `update_connections`).
    pub history_size: usize,
    /// Largest subscriber buffer the service allows.
    pub subscriber_max_buffer_size: usize,
    /// Buffer our subscribers request; older samples are overwritten when full
    /// (safe overflow) and the loss shows as a `seq` gap.
    pub subscriber_buffer_size: usize,
    /// Maximum subscribers.
    pub max_subscribers: usize,
    /// Maximum publishers (1: one producer per stream).
    pub max_publishers: usize,
    /// Initial slice length, elements, of the publisher's loans (PowerOfTwo growth above).
    pub initial_max_slice_len: usize,
}

/// `vctp/map/increments`.
pub const MAP_INCREMENTS: StreamSettings = StreamSettings {
    name: crate::services::MAP_INCREMENTS,
    history_size: 1,
    subscriber_max_buffer_size: 32,
    subscriber_buffer_size: 32,
    max_subscribers: 8,
    max_publishers: 1,
    initial_max_slice_len: 4096,
};

/// `vctp/cost/updates`.
pub const COST_UPDATES: StreamSettings = StreamSettings {
    name: crate::services::COST_UPDATES,
    history_size: 1,
    subscriber_max_buffer_size: 16,
    subscriber_buffer_size: 16,
    max_subscribers: 8,
    max_publishers: 1,
    initial_max_slice_len: 4096,
};

/// `vctp/plan/routes`.
pub const PLAN_ROUTES: StreamSettings = StreamSettings {
    name: crate::services::PLAN_ROUTES,
    history_size: 1,
    subscriber_max_buffer_size: 32,
    subscriber_buffer_size: 32,
    max_subscribers: 8,
    max_publishers: 1,
    initial_max_slice_len: 2048,
};

/// `vctp/plan/goals` (fixed-size [`crate::GoalRequest`]; many clients may publish).
pub const PLAN_GOALS: StreamSettings = StreamSettings {
    name: crate::services::PLAN_GOALS,
    history_size: 1,
    subscriber_max_buffer_size: 16,
    subscriber_buffer_size: 16,
    max_subscribers: 8,
    max_publishers: 8,
    initial_max_slice_len: 1,
};

/// `vctp/sensor/points` (`[Point]` + [`crate::PointsHeader`]; one driver).
pub const SENSOR_POINTS: StreamSettings = StreamSettings {
    name: crate::services::SENSOR_POINTS,
    history_size: 0,
    subscriber_max_buffer_size: 8,
    subscriber_buffer_size: 8,
    max_subscribers: 4,
    max_publishers: 1,
    initial_max_slice_len: 16 * 1024,
};

/// Settings of one snapshot request-response service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SnapshotSettings {
    /// Service name.
    pub name: &'static str,
    /// Maximum clients.
    pub max_clients: usize,
    /// Requests one client may have in flight.
    pub max_active_requests_per_client: usize,
    /// Initial response slice length, elements (PowerOfTwo growth above).
    pub initial_max_slice_len: usize,
}

/// `vctp/map/snapshot`.
pub const MAP_SNAPSHOT: SnapshotSettings = SnapshotSettings {
    name: crate::services::MAP_SNAPSHOT,
    max_clients: 8,
    max_active_requests_per_client: 1,
    initial_max_slice_len: 32 * 1024,
};

/// `vctp/cost/snapshot`.
pub const COST_SNAPSHOT: SnapshotSettings = SnapshotSettings {
    name: crate::services::COST_SNAPSHOT,
    max_clients: 8,
    max_active_requests_per_client: 1,
    initial_max_slice_len: 32 * 1024,
};

/// Interval at which daemons call `try_cleanup_dead_nodes` / `update_connections`.
pub const LIVENESS_INTERVAL: Duration = Duration::from_millis(500);

/// Default time a snapshot client waits for the response.
pub const SNAPSHOT_TIMEOUT: Duration = Duration::from_secs(5);
