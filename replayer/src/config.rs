//! Replayer parameters.

use mapper::daemon::PlayParams;
use std::path::PathBuf;

/// What to play and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayerConfig {
    /// The MCAP recording.
    pub map_path: PathBuf,
    /// How to play it: prefix, node name, rate, waits, sensor-range gate (the shared
    /// map-source loop's parameters, [`PlayParams`]; node name `replayer` by default).
    pub play: PlayParams,
}

impl Default for ReplayerConfig {
    fn default() -> Self {
        Self {
            map_path: PathBuf::new(),
            play: PlayParams {
                node_name: "replayer".to_string(),
                ..PlayParams::default()
            },
        }
    }
}
