//! The replayer: validate the recording, then play it with the shared map-source
//! loop ([`mapper::daemon::play`]).

use std::path::Path;
use std::sync::atomic::AtomicBool;

use mapper::daemon::play;
use terrain::recording::{read_recording, validate, Recording};
use tracing::info;

use crate::config::ReplayerConfig;
use crate::error::ReplayerError;

/// What a run did (the shared playback summary).
pub type ReplaySummary = mapper::daemon::PlaySummary;

/// Reads the recording in `path` and validates it completely (every increment
/// applied to a scratch map); every error names the file and the increment.
pub fn load(path: &Path) -> Result<Recording, ReplayerError> {
    let recording = read_recording(path)?;
    validate(&recording).map_err(|e| e.in_file(path))?;
    Ok(recording)
}

/// Plays `config.map_path` (see the crate docs). Returns when every increment is
/// published and `exit_after_done` has passed, or when `shutdown` is set or a
/// SIGINT/SIGTERM arrives. Nothing is published if the recording is invalid.
pub fn run(config: ReplayerConfig, shutdown: &AtomicBool) -> Result<ReplaySummary, ReplayerError> {
    let params = &config.play;
    mapper::daemon::check_params(params).map_err(|e| match e {
        mapper::daemon::SourceError::Params(p) => ReplayerError::Config(p),
        other => ReplayerError::Source(other),
    })?;
    let recording = load(&config.map_path)?;
    info!(
        path = %config.map_path.display(),
        increments = recording.increments.len(),
        "recording validated"
    );
    let summary = play(params, &recording.increments, shutdown)?;
    info!(?summary, "replayer done");
    Ok(summary)
}
