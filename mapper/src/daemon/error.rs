//! Typed errors of a map source.

use ipc_types::TransportError;

/// Why a map source could not publish or serve.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The published map refused an increment (the producer's increments must
    /// apply in order; a validated recording always does).
    #[error("increment {index} refused by the published map: {cause}")]
    Apply {
        /// Increment index.
        index: usize,
        /// The map's refusal.
        cause: terrain::MapError,
    },
    /// A playback parameter is out of range.
    #[error("invalid playback parameters: {0}")]
    Params(String),
}
