//! plannerd core (docs/design.md §6–7): D* Lite grid guidance, the forward/reverse Ackermann
//! lattice search, the speed profile, route assessment with an independent fine
//! checker, and retained-route repair. Pure library: no IPC, no file I/O (the
//! `daemon` module is the IPC layer on top).
//!
//! Entry point: [`Planner`] — `plan(field, obstacles, start, goal, cancel)`, then per
//! field update `on_field_update(field, obstacles, recomputed_cells)` →
//! [`RetainDecision`], and on `Withdraw` publish the withdrawal and call
//! `repair(field, obstacles, current_pose, cancel)`. [`Obstacles`] wraps the
//! map's stamped obstruction layer; [`assess()`] computes the §7 metrics and
//! runs the independent fine checker. The decisions beyond the paper (goal region,
//! heuristic, tie-breaking, endpoints, swept check, retention): docs/design.md §6.1.
//!
//! It may depend on the terrain model and the contract (`stage`, clap only in [`cli`],
//! [`sim`]); never on costd or `mapper` (`.ci/run` checks it): the field is a [`CostView`].

// Public modules: the runtime layers only (`cli`, `daemon`, `sim`, as costd's `cli`
// and `daemon`). Everything else is private; the list below is what the other
// crates, the tests and the tools use.
mod assess;
mod baseline;
mod bounds;
mod check;
pub mod cli;
pub mod daemon;
mod diagnose;
mod dstar;
mod edt;
mod error;
mod evidence;
mod explain;
mod field;
mod guidance;
mod lattice;
mod obstacles;
mod outcome;
mod params;
mod path_distance;
mod planner;
mod pose_watch;
mod progress;
mod reach;
mod route;
pub mod sim;
mod speed;
#[cfg(test)]
mod test_map;

pub use assess::{assess, AssessInputs, Assessment, Metrics};
pub use baseline::astar_cost;
pub use bounds::{primitive_work, MAX_SWEPT_ENTRIES, MAX_SWEPT_VISITS};
pub use check::{
    connector_accepted, fine_check, primitive_clear, primitive_k_integral, Obstacles, Violations,
};
pub use diagnose::{diagnose_start, NearbyStart, StartDiagnosis, MAX_START_PROBES};
pub use dstar::{DStarLite, EdgeCosts, CANCEL_CHECK_EVERY};
pub use error::{AssessError, PlanError};
pub use evidence::{judge as judge_support, EvidencePolicy, SupportEvidence};
pub use explain::{explain, flags_in_words, Cause, Explanation, FrontierMix, NearestPoint, Region};
pub use field::{AttitudeLimits, CompactField, CostView, FieldStore, RectWrite};
pub use guidance::{goal_cells, EdgeTable, FieldEdges};
pub use lattice::search::EXACT_GOAL_M;
pub use lattice::{Connector, Direction, Piece, Primitive, PrimitiveParams, PrimitiveSet, Shape};
pub use outcome::Outcome;
pub use params::PlannerParams;
pub use planner::{PlanResult, Planner, Pose, RetainDecision};
pub use reach::{Reach, ReachScratch};
pub use route::{Route, RouteSample, RouteStep};
pub use speed::{profile as speed_profile, SpeedLimits};
