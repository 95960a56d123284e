//! The plannerd daemon: the IPC wiring around the pure planner (docs/design.md §6, §8).
//!
//! It takes goals from `vctp/plan/goals`, mirrors costd's field (cost updates, with
//! a `vctp/cost/snapshot` resync at start and after any gap) and the map's stamped
//! obstruction layer (increments, with a `vctp/map/snapshot` resync), and after every
//! cost update runs the retained-route logic, publishing route events on
//! `vctp/plan/routes`. It waits on a WaitSet (no polling), notices dead peers on its
//! liveness interval, keeps running when they die and resyncs when they return.
//! Plans and repairs run on a worker thread; a new goal or a termination signal
//! cancels the one in flight (see `run`).
//!
//! Clients (goal publishers, observers of the output streams) live in
//! `ipc_types::transport`, not here.

mod cost_queue;
mod engine;
mod error;
mod field_mirror;
mod map_mirror;
mod memory;
mod publish;
mod recheck;
mod run;

pub use error::{DaemonError, InputError};
pub use field_mirror::{FieldChange, FieldMirror};
pub use publish::wire_samples;
pub use run::{run, DaemonStats};

use crate::PlannerParams;
use std::time::Duration;
use terrain::{Policy, SurfaceCatalogue, VehicleParams};

/// Configuration of the daemon.
#[derive(Debug, Clone)]
pub struct DaemonConfig {
    /// iceoryx2 prefix (`None`: the contract default).
    pub prefix: Option<String>,
    /// Vehicle parameters.
    pub vehicle: VehicleParams,
    /// Policy (attitude limits for the checks).
    pub policy: Policy,
    /// Planner parameters.
    pub planner: PlannerParams,
    /// How long one snapshot request may take before it is retried later.
    pub snapshot_timeout: Duration,
    /// Surface catalogue for the route assessment.
    pub catalogue: SurfaceCatalogue,
    /// Test only: sleep this long after each applied cost update (`--slow-ms`).
    pub slow: Duration,
}

impl Default for DaemonConfig {
    fn default() -> Self {
        Self {
            prefix: None,
            vehicle: VehicleParams::default(),
            policy: Policy::default(),
            planner: PlannerParams::default(),
            snapshot_timeout: Duration::from_secs(1),
            catalogue: SurfaceCatalogue::builtin(),
            slow: Duration::ZERO,
        }
    }
}
