//! The VCTP shared-memory contract: every type that crosses a process boundary,
//! the service names and the protocol version.
//!
//! `docs/ipc.md` is the normative text of this contract; every layout here is
//! pinned by a test (`tests/layout.rs`) that checks each offset and size against it.
//! All types are `#[repr(C)]`, little-endian on the wire, and carry an explicit
//! versioned iceoryx2 `type_name` so that a stage written in another language
//! (see `tests/python/`) can open the same services.
//!
//! It may depend on iceoryx2 and iceoryx2-bb-posix (for `ZeroCopySend` and the
//! [`transport`] module), thiserror, tracing and libc, and on no other workspace
//! crate: no clap and no log set-up (the stage programs' start-up is the `stage`
//! crate's; `.ci/run` checks it).

pub mod bounds;
pub mod check;
pub mod codec;
mod codes;
pub mod cost;
pub mod cost_update;
pub mod counters;
pub mod goal;
pub mod header;
pub mod increment;
pub mod points;
pub mod pose;
pub mod route;
pub mod seq;
pub mod services;
pub mod snapshot;
pub mod stats;
pub mod time;
pub mod transport;

pub use check::HeaderError;
pub use codec::DecodeError;
pub use cost::{reasons, CellCost, HeadingCost};
pub use cost_update::{cost_flags, CostUpdateHeader};
pub use counters::{counters_flags, CounterSource, StageCounters};
pub use goal::{goal_flags, GoalRequest};
pub use increment::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
pub use points::{
    point_labels, points_flags, Point, PointsError, PointsHeader, MAX_POINTS_PER_SAMPLE,
};
pub use pose::{pose_flags, Direction, PoseQuality, VehiclePose};
pub use route::{route_flags, RouteEvent, RouteHeader, RouteOutcome, RouteSample};
pub use seq::{SeqCounter, SeqEvent, SeqTracker};
pub use snapshot::SnapshotRequest;
pub use time::monotonic_ns;
pub use transport::TransportError;

/// Version of the IPC contract; carried as `schema_version` in every user header.
pub const PROTOCOL_VERSION: u32 = 1;
