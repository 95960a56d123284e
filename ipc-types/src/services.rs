//! Service names of the pipeline (docs/design.md §8). Each publish-subscribe service has a
//! same-named event service whose notifier fires after every send.

/// Map increments: replayer (or a live mapper) → costd.
pub const MAP_INCREMENTS: &str = "vctp/map/increments";
/// Cost updates: costd → plannerd.
pub const COST_UPDATES: &str = "vctp/cost/updates";
/// Routes and route events: plannerd → any client.
pub const PLAN_ROUTES: &str = "vctp/plan/routes";
/// Goals (start pose + goal): any client → plannerd.
pub const PLAN_GOALS: &str = "vctp/plan/goals";
/// The vehicle's pose: a localiser (or `vctp sim-vehicle`) → plannerd, clients.
pub const VEHICLE_POSE: &str = "vctp/vehicle/pose";
/// Live point clouds: a sensor driver → the mapper (`mapper --points`).
pub const SENSOR_POINTS: &str = "vctp/sensor/points";
/// Every stage's own counters (docs/ipc.md §4.10): each stage → `vctp status`, monitors.
pub const STAGE_COUNTERS: &str = "vctp/stage/counters";
/// Request-response: the whole current map, served by the map publisher.
pub const MAP_SNAPSHOT: &str = "vctp/map/snapshot";
/// Request-response: the whole current cost field, served by costd.
pub const COST_SNAPSHOT: &str = "vctp/cost/snapshot";

/// MCAP topic of recorded increments.
pub const MCAP_INCREMENT_TOPIC: &str = "/vctp/map/increments";
/// MCAP schema name of recorded increments.
pub const MCAP_INCREMENT_SCHEMA: &str = "vctp.MapIncrement.v1";
/// MCAP metadata record carrying the scenario's start, goal, family and variant.
pub const MCAP_SCENARIO_METADATA: &str = "vctp.scenario";
