//! The closed set of planning outcomes (docs/design.md §6).

use serde::Serialize;

/// How a planning query ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// A checked route ends within the goal tolerance.
    Reached,
    /// The search space was exhausted; a checked route to the best state (closest to
    /// the goal, outside the tolerance) is returned.
    Partial,
    /// No route: the goal is unreachable under the hard constraints.
    NoRoute,
    /// The start pose is outside the map or not admissible.
    StartInadmissible,
    /// The goal lies outside the map.
    GoalOutsideMap,
    /// An expansion or wall-time budget ran out.
    BudgetExhausted,
    /// The query was cancelled.
    Cancelled,
}

impl Outcome {
    /// Lower-case name as used in JSON and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Reached => "reached",
            Outcome::Partial => "partial",
            Outcome::NoRoute => "no_route",
            Outcome::StartInadmissible => "start_inadmissible",
            Outcome::GoalOutsideMap => "goal_outside_map",
            Outcome::BudgetExhausted => "budget_exhausted",
            Outcome::Cancelled => "cancelled",
        }
    }
}
