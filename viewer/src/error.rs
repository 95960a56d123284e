//! Errors of the view stage; each names what was wrong.

use std::path::PathBuf;

/// Why the view stage failed.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// iceoryx2 (node, services, ports, waits).
    #[error(transparent)]
    Transport(#[from] ipc_types::transport::TransportError),
    /// The WebSocket server could not start (address in use, not local, …).
    #[error("cannot serve the Foxglove WebSocket on {address}: {reason}")]
    Listen {
        /// The address asked for.
        address: String,
        /// Why.
        reason: String,
    },
    /// The MCAP recording could not be created or finished.
    #[error("cannot record {}: {reason}", path.display())]
    Record {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The Foxglove SDK refused a channel or a message.
    #[error("Foxglove {what}: {reason}")]
    Foxglove {
        /// What was being set up or sent.
        what: String,
        /// Why.
        reason: String,
    },
}
