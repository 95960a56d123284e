//! Replayer parameters.

use std::path::PathBuf;
use std::time::Duration;

/// What to play and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayerConfig {
    /// The MCAP recording.
    pub map_path: PathBuf,
    /// iceoryx2 prefix (`None` = [`ipc_types::transport::DEFAULT_PREFIX`]).
    pub prefix: Option<String>,
    /// iceoryx2 node name.
    pub node_name: String,
    /// Playback speed: 1.0 = recorded speed, 2.0 = twice as fast, 0 = as fast as
    /// possible. Must be finite and ≥ 0.
    pub rate: f64,
    /// Wait before the first increment (after the services are up).
    pub start_delay: Duration,
    /// Before playing, wait until at least this many subscribers are connected to
    /// `vctp/map/increments` (0 = do not wait), for at most `wait_timeout`.
    pub wait_subscribers: usize,
    /// Bound of the subscriber wait.
    pub wait_timeout: Duration,
    /// After the last increment, keep serving snapshots this long and then return;
    /// `None` = until shutdown.
    pub exit_after_done: Option<Duration>,
    /// Period of the WaitSet interval (shutdown-flag check).
    pub tick: Duration,
    /// Sensor range, m: with `Some(R)` each increment also waits until the vehicle
    /// (`vctp/vehicle/pose`) is within R of its patch (`mapper::daemon::gate`); nothing is
    /// published before the first pose. `None`: recorded times only.
    pub sensor_range_m: Option<f64>,
}

impl Default for ReplayerConfig {
    fn default() -> Self {
        Self {
            map_path: PathBuf::new(),
            prefix: None,
            node_name: "replayer".to_string(),
            rate: 1.0,
            start_delay: Duration::ZERO,
            wait_subscribers: 0,
            wait_timeout: Duration::from_secs(10),
            exit_after_done: None,
            tick: Duration::from_millis(100),
            sensor_range_m: None,
        }
    }
}
