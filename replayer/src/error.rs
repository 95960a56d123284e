//! Typed errors of the replayer.

use mapper::daemon::SourceError;
use terrain::recording::RecordingError;

/// Why the replayer refused to start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum ReplayerError {
    /// The recording cannot be read or is invalid (names the file and record).
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// A configuration value is out of range.
    #[error("invalid replayer configuration: {0}")]
    Config(String),
    /// Publishing or serving failed (iceoryx2, or an increment the map refused).
    #[error(transparent)]
    Source(#[from] SourceError),
}
