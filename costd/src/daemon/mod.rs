//! The costd daemon (docs/design.md §8): subscribes to `vctp/map/increments`, keeps a
//! [`terrain::TerrainMap`] and the [`crate::QueryField`] up to date with selective
//! updates, publishes each update's recomputed rectangle on `vctp/cost/updates`, and
//! serves `vctp/cost/snapshot`.
//!
//! Waits on a WaitSet (increments listener, snapshot-request listener, an interval
//! for liveness and retries); never busy-polls. Sequence gaps, late joins, publisher
//! restarts, unrelated increments and invalid headers lead to a resync from
//! `vctp/map/snapshot` followed by one header-only `RESYNC | SNAPSHOT_DUE` update; bad
//! shared-memory input is logged, never a panic. A dead publisher is noticed by the
//! liveness interval (`try_cleanup_dead_nodes` → notifier-dead event); the daemon
//! keeps serving and resyncs when a new publisher appears.

mod config;
mod error;
mod run;
mod state;
#[cfg(test)]
mod tests;

pub use config::CostdConfig;
pub use error::{DaemonError, StateError};
pub use run::{run, CostdSummary};
pub use state::{rect_cell, Applied, CostState};
