//! costd daemon parameters.

use std::time::Duration;

use terrain::{Policy, SurfaceCatalogue, VehicleParams};

use crate::Method;

/// What the daemon compiles and how it runs.
#[derive(Debug, Clone)]
pub struct CostdConfig {
    /// iceoryx2 prefix (`None` = [`ipc_types::transport::DEFAULT_PREFIX`]).
    pub prefix: Option<String>,
    /// iceoryx2 node name.
    pub node_name: String,
    /// The vehicle.
    pub vehicle: VehicleParams,
    /// The planning policy (limits and weights).
    pub policy: Policy,
    /// The cost method (Table I).
    pub method: Method,
    /// Surface catalogue (Bekker coefficients).
    pub catalogue: SurfaceCatalogue,
    /// Period of the WaitSet interval (shutdown check, resync retries, liveness).
    pub tick: Duration,
    /// How long a map snapshot request may take.
    pub snapshot_timeout: Duration,
    /// Log when no increment arrived for this long (while a publisher exists).
    pub silence_warning: Duration,
    /// Every N-th update, compare the field with a full rebuild (0 = never); a
    /// mismatch is counted and logged as an error.
    pub verify_every: u64,
    /// Test only: sleep this long after each update (to provoke overflow and gaps).
    pub slow: Duration,
}

impl Default for CostdConfig {
    fn default() -> Self {
        Self {
            prefix: None,
            node_name: "costd".to_string(),
            vehicle: VehicleParams::default(),
            policy: Policy::default(),
            method: Method::default(),
            catalogue: SurfaceCatalogue::builtin(),
            tick: Duration::from_millis(100),
            snapshot_timeout: Duration::from_secs(2),
            silence_warning: Duration::from_secs(5),
            verify_every: 0,
            slow: Duration::ZERO,
        }
    }
}
