//! Typed errors of the costd daemon.

use ipc_types::{HeaderError, TransportError};
use terrain::MapError;

use crate::CostError;

/// Why the daemon could not start, or why one message was refused.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The compiler could not be built or run.
    #[error(transparent)]
    Cost(#[from] CostError),
    /// A configuration value is out of range.
    #[error("invalid costd configuration: {0}")]
    Config(String),
}

/// Why an increment or snapshot could not be applied to the daemon's state. Every
/// variant leads to a resync, never to a crash.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// The header is not valid protocol v1.
    #[error(transparent)]
    Header(#[from] HeaderError),
    /// The map refused the patch (bad cells, geometry mismatch).
    #[error(transparent)]
    Map(#[from] MapError),
    /// The increment belongs to no map we have (no map yet, other `map_id`, other
    /// geometry) and does not start a new map.
    #[error("increment of map {map_id} does not fit the current map ({current}) and has no NEW_MAP flag")]
    Unrelated {
        /// The increment's map.
        map_id: u64,
        /// Description of the current map.
        current: String,
    },
    /// The compiler refused the map.
    #[error(transparent)]
    Cost(#[from] CostError),
}
