//! replayer: plays an MCAP recording of map increments onto `vctp/map/increments`
//! (docs/design.md §8, `docs/ipc.md`) and serves `vctp/map/snapshot` from the map it published.
//!
//! [`run`] first reads and validates the whole recording (every increment applied to
//! a scratch map) and refuses a bad file before publishing anything. It then
//! publishes each increment at its recorded time (scaled by [`ReplayerConfig::rate`],
//! or as fast as possible), copying the cells once into a loaned slice; `seq` and
//! `sent_ns` are set by the publisher, `map_id`, geometry, flags and `stamp_ns` are
//! the recorded ones. Between increments, and after the last one until shutdown, it
//! answers snapshot requests and runs the liveness interval (dead-node cleanup,
//! `update_connections` for late joiners). Everything waits on a WaitSet. The
//! publish/serve/playback code is `mapper::daemon`, shared with the mapper process.
//!
//! It may depend on the contract, the terrain model, `mapper` (its `daemon` module)
//! and `stage` (the program's flags); nothing depends on it but `vctp` and the tests.

pub mod cli;
mod config;
mod error;
mod run;

pub use config::ReplayerConfig;
pub use error::ReplayerError;
pub use run::{load, run, ReplaySummary};
// The map source lives in `mapper::daemon` (shared with the mapper process).
pub use mapper::daemon::{due_offset, map_snapshot_header, MapSource};
