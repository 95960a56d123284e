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
//! Decisions (beyond docs/design.md §6–7):
//! - D* Lite searches from a goal *region* (every cell centre within the goal
//!   tolerance has cost-to-go 0; guidance only). Its
//!   heuristic is octile distance × the field's smallest admissible K (every edge
//!   costs at least length × that K, m ≥ 1, so it is consistent; a later change below
//!   it rebuilds the graph); [`EdgeTable`] keeps only K per cell and heading.
//!   After a field update, rhs of every vertex with an edge touching a changed cell
//!   is re-derived from its successors (no old edge costs needed).
//! - The distance to Π_g of the w_g term is answered on demand
//!   ([`path_distance::PathDistance`], same values as a full distance transform).
//! - The lattice search is A* with the settled D* Lite cost-to-go as heuristic. That
//!   heuristic prices edges by mean endpoint K at the cheapest direction; it is close
//!   to, not a proven lower bound on, the lattice cost, so the search does not claim
//!   optimality; it keeps a closed set without re-opening. Ties are broken by state
//!   index, so equal inputs give bit-identical routes (retained vs fresh graphs).
//! - Exact endpoints ([`lattice::connect`], [`lattice::search`]): the route begins
//!   at the requested start pose (a checked Dubins start connection into the lattice;
//!   the snapped cell centre only when none is admissible) and ends at the goal
//!   position (a checked arc + straight final connection); the goal tolerance is the
//!   fallback. [`PlanResult`] reports `start_offset_m` and `goal_distance_m`.
//! - Swept check: the rectangle (body + d_safe) at every K sample, grown by the
//!   largest displacement of any rectangle point between adjacent samples
//!   (ds + ρ·Δψ, ρ = the rectangle's half-diagonal), so the continuous sweep lies in
//!   the union checked. Obstructions are cell centres, as in costd's clearance.
//! - After a field update the retained route is kept only if it passes the plan-time
//!   acceptance again: the search's K-sample and swept checks and the fine checker.
//!   The fine checker also verifies the segment chain (joins; start at the requested
//!   pose, exactly after a start connection, within the snap otherwise) and u_i ≤ 1
//!   from sampled curvature and route speeds.
//! - Primitives are rebuilt whenever a field's resolution differs from theirs; a
//!   non-finite start (position or heading) is `StartInadmissible`, a non-finite goal
//!   `GoalOutsideMap`.
//! - Outcomes: `Partial` when the open list runs empty and a state closer to the goal
//!   than the start was reached; `BudgetExhausted` for expansion or wall-time budgets
//!   (the route to the best state is attached but not retained); a start within
//!   5 cm of the goal is `Reached` with a one-sample route.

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
pub mod explain;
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
