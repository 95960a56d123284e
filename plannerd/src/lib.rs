//! plannerd core (docs/design.md §6–7): D* Lite grid guidance, the forward/reverse Ackermann
//! lattice search, the speed profile, route assessment with an independent fine
//! checker, and retained-route repair. Pure library: no IPC, no file I/O (the
//! `daemon` module is the IPC layer on top).
//!
//! Entry point: [`Planner`] — `plan(field, obstacles, start, goal, cancel)`, then per
//! field update `on_field_update(field, obstacles, recomputed_cells)` →
//! [`RetainDecision`], and on `Withdraw` publish the withdrawal and call
//! `repair(field, obstacles, current_pose, cancel)`. [`check::Obstacles`] wraps the
//! map's stamped obstruction layer; [`assess::assess`] computes the §7 metrics and
//! runs the independent fine checker.
//!
//! The planner's decisions beyond the paper (goal region, heuristic, tie-breaking,
//! exact endpoints, swept check, retention, outcomes): docs/design.md §6.1.

pub mod assess;
pub mod baseline;
pub mod bounds;
pub mod check;
pub mod cli;
pub mod daemon;
pub mod diagnose;
pub mod dstar;
pub mod edt;
pub mod error;
pub mod evidence;
pub mod field;
pub mod guidance;
pub mod lattice;
pub mod obstacles;
pub mod outcome;
pub mod params;
pub mod path_distance;
pub mod planner;
pub mod pose_watch;
pub mod progress;
pub mod reach;
pub mod route;
pub mod sim;
pub mod speed;

pub use dstar::{DStarLite, EdgeCosts};
pub use error::{AssessError, PlanError};
pub use guidance::{EdgeTable, FieldEdges};
pub use outcome::Outcome;
pub use params::PlannerParams;
pub use planner::{PlanResult, Planner, Pose, RetainDecision};
pub use route::{Route, RouteSample, RouteStep};
