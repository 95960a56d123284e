//! Shared iceoryx2 plumbing of the pipeline: node creation under a prefix, the
//! contract's service settings, stream publishers/subscribers that stamp and notify,
//! snapshot servers/clients, the goal service (plannerd's subscriber, clients'
//! publisher), a passive observer of the output streams for clients, and a typed
//! error. `docs/ipc.md` describes the protocol.

pub mod cleanup;
pub mod counters;
pub mod error;
pub mod fixed;
pub mod goals;
pub mod inventory;
pub mod node;
pub mod observer;
pub mod parent;
pub mod pose;
pub mod prefault;
pub mod settings;
pub mod snapshot;
pub mod stream;
pub mod waiting;

pub use cleanup::{remove_prefix_files, IpcCleanup};
pub use counters::{CountersPublisher, CountersSendError, CountersSubscriber, STAGE_COUNTERS};
pub use error::TransportError;
pub use fixed::{open_fixed_service, FixedMessage, FixedPublisher, FixedService, FixedSubscriber};
pub use goals::{goal_request, open_goal_service, GoalPublisher, GoalService, GoalSubscriber};
pub use inventory::{list_nodes, list_services, NodeInfo, NodeLife, ServiceInfo};
pub use node::{
    config_with_prefix, create_node, prefix_tag, service_name, unique_prefix, DEFAULT_PREFIX,
    MAX_PREFIX_LEN, PREFIX_TAG_ENV,
};
pub use observer::{CostSeen, Observed, Observer, RouteSeen};
pub use pose::{PoseBatch, PosePublisher, PoseSubscriber, VEHICLE_POSE};
pub use settings::{event_ids, SnapshotSettings, StreamSettings};
pub use snapshot::{open_snapshot_service, SnapshotClient, SnapshotServer, SnapshotService};
pub use stream::{
    drain_listener, open_event, open_stream, EventSummary, Stamped, StreamPublisher,
    StreamSubscriber,
};
pub use waiting::{
    attach_error, create_waitset, wait_once, wakeup_pair, Wake, WakeupListener, WakeupNotifier,
};

/// Increments stream: `[MapCell]` + [`crate::MapIncrementHeader`].
pub type IncrementPublisher = StreamPublisher<crate::MapCell, crate::MapIncrementHeader>;
/// Increments subscriber.
pub type IncrementSubscriber = StreamSubscriber<crate::MapCell, crate::MapIncrementHeader>;
/// Cost updates stream: `[CellCost]` + [`crate::CostUpdateHeader`].
pub type CostPublisher = StreamPublisher<crate::CellCost, crate::CostUpdateHeader>;
/// Cost updates subscriber.
pub type CostSubscriber = StreamSubscriber<crate::CellCost, crate::CostUpdateHeader>;
/// Routes stream: `[RouteSample]` + [`crate::RouteHeader`].
pub type RoutePublisher = StreamPublisher<crate::RouteSample, crate::RouteHeader>;
/// Routes subscriber.
pub type RouteSubscriber = StreamSubscriber<crate::RouteSample, crate::RouteHeader>;
/// Map snapshot server (`[MapCell]` + [`crate::MapIncrementHeader`]).
pub type MapSnapshotServer = SnapshotServer<crate::MapCell, crate::MapIncrementHeader>;
/// Map snapshot client.
pub type MapSnapshotClient = SnapshotClient<crate::MapCell, crate::MapIncrementHeader>;
/// Cost snapshot server (`[CellCost]` + [`crate::CostUpdateHeader`]).
pub type CostSnapshotServer = SnapshotServer<crate::CellCost, crate::CostUpdateHeader>;
/// Cost snapshot client.
pub type CostSnapshotClient = SnapshotClient<crate::CellCost, crate::CostUpdateHeader>;
/// Live points stream (`vctp/sensor/points`): `[Point]` + [`crate::PointsHeader`],
/// at most [`crate::MAX_POINTS_PER_SAMPLE`] points per sample.
pub type PointsPublisher = StreamPublisher<crate::Point, crate::PointsHeader>;
/// Live points subscriber (the mapper).
pub type PointsSubscriber = StreamSubscriber<crate::Point, crate::PointsHeader>;
