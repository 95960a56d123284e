//! Errors of the planner daemon.

use ipc_types::{HeaderError, TransportError};

/// Why the daemon could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// An iceoryx2 node, service, port or WaitSet could not be set up or failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// Why one received message was rejected (logged and skipped; never fatal).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The header does not match the payload or the contract.
    #[error(transparent)]
    Header(#[from] HeaderError),
    /// The message does not fit the current map or field.
    #[error("{0}")]
    Mismatch(String),
    /// The map rejected an increment.
    #[error(transparent)]
    Map(#[from] terrain::MapError),
}
