//! Typed errors of the replayer.

use ipc_types::TransportError;
use mapper::recording::RecordingError;

/// Why the replayer refused to start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum ReplayerError {
    /// The recording cannot be read or is invalid (names the file and record).
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// A configuration value is out of range.
    #[error("invalid replayer configuration: {0}")]
    Config(String),
    /// iceoryx2 failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The published map refused an increment (cannot happen after validation).
    #[error("increment {index} refused by the published map: {cause}")]
    Apply {
        /// Increment index.
        index: usize,
        /// The map's refusal.
        cause: mapper::MapError,
    },
}
