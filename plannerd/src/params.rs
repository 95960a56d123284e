//! Planner parameters (docs/design.md §6) with the paper's defaults and units.

use std::time::Duration;

/// Parameters of guidance, lattice search and speed profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerParams {
    /// Reverse travel multiplier m(reverse) (1.25).
    pub reverse_multiplier: f64,
    /// Gear change penalty L_g, cost metres (2 m).
    pub gear_change_penalty_m: f64,
    /// Guidance weight w_g per metre of endpoint distance from Π_g (0.25).
    pub guidance_weight: f64,
    /// Goal tolerance on position, m (1 m): the fallback when no exact final
    /// connection to the goal is admissible (the paper's evaluation tolerance).
    pub goal_tolerance_m: f64,
    /// Distance from the goal within which the search tries an exact final
    /// connection (arc + straight to the goal position) from each expanded state, m
    /// (4 m).
    pub analytic_radius_m: f64,
    /// Largest turn of the final connection's arc, rad (90°).
    pub analytic_max_turn_rad: f64,
    /// Longest reach of a start connection (exact start pose → lattice state along
    /// the start heading), m (4 m).
    pub start_connect_m: f64,
    /// Once a route within the goal tolerance is found, further vehicle-state
    /// expansions spent looking for an exact final connection before the tolerance
    /// route is returned (20,000).
    pub exact_goal_expansions: u64,
    /// K sample spacing on straights, m (0.10).
    pub straight_spacing_m: f64,
    /// K sample spacing on arcs, m (0.05).
    pub arc_spacing_m: f64,
    /// Fine checker spacing, m (0.0125).
    pub check_spacing_m: f64,
    /// Fine checker angular spacing, rad (0.5°).
    pub check_angle_rad: f64,
    /// Coarse (D* Lite) expansion budget per plan (2,000,000).
    pub coarse_expansions: u64,
    /// Vehicle-state expansion budget per plan (750,000).
    pub lattice_expansions: u64,
    /// Wall-time budget per plan (45 s).
    pub time_budget: Duration,
    /// Heuristic weight ε on the D* Lite cost-to-go (1.0 = plain A*) of the first
    /// phase of the lattice search (docs/design.md §6).
    pub heuristic_weight: f64,
    /// Vehicle-state expansions after which a search that has not reached the goal
    /// re-keys its open list with [`Self::flood_heuristic_weight`] (4,000; ours,
    /// docs/design.md §6: the paper's scenarios need fewer, a search that floods a
    /// heuristic depression on a large map turns greedy).
    pub flood_after_expansions: u64,
    /// Heuristic weight ε of that second phase (1.75; 1 disables the phases).
    pub flood_heuristic_weight: f64,
    /// Expansions of the second phase after which the search starts again from the
    /// start at [`Self::heuristic_weight`] within its remaining budget (20,000: a
    /// greedy search caught in a trap falls back to the plain search).
    pub flood_expansions: u64,
    /// Repairs rejoin the withdrawn route (true): the repair's lattice search from
    /// the current pose also ends at the first state of the withdrawn route beyond
    /// its last blocked step whose continuation (the old route from there, with the
    /// current field) passes the whole-route check; the rest of the old route is
    /// reused. False: a repair is a fresh plan from the pose on the retained D* Lite
    /// graph (identical to a fresh planner's route — the paper's graph-reuse
    /// property, kept for the experiments). docs/design.md §6.
    pub repair_rejoin: bool,
    /// Scale D* Lite's octile heuristic by the field's smallest admissible K (true)
    /// instead of 1 (false). Both are consistent, so both settle the same exact
    /// cost-to-go and give the same routes; the scaled one expands far fewer cells
    /// (docs/decisions.md). `false` exists for the equivalence test.
    pub scaled_guidance_heuristic: bool,
    /// Cells per side of the reachability probe on a kept D* Lite graph
    /// (`crate::reach`: a goal cut off by an update is reported as `NoRoute` from a
    /// flood of the small side instead of D* Lite raising its whole settled region;
    /// exact, only faster), and the D* Lite expansions settling the start may take
    /// before the probe runs (a query settled sooner is not probed) (16,384; 0
    /// disables the probe).
    pub reach_probe_cells: usize,
    /// Connections a reached route's shortcuts may try (`lattice::shortcut`: a final
    /// connection to the goal from its earliest state, then a start connection to its
    /// farthest state, each kept only if checked and cheaper in J), half each (64;
    /// 0 disables them).
    pub shortcut_checks: u32,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            reverse_multiplier: 1.25,
            gear_change_penalty_m: 2.0,
            guidance_weight: 0.25,
            goal_tolerance_m: 1.0,
            analytic_radius_m: 4.0,
            analytic_max_turn_rad: std::f64::consts::FRAC_PI_2,
            start_connect_m: 4.0,
            exact_goal_expansions: 20_000,
            straight_spacing_m: 0.10,
            arc_spacing_m: 0.05,
            check_spacing_m: 0.0125,
            check_angle_rad: 0.5_f64.to_radians(),
            coarse_expansions: 2_000_000,
            lattice_expansions: 750_000,
            time_budget: Duration::from_secs(45),
            heuristic_weight: 1.0,
            flood_after_expansions: 4_000,
            flood_heuristic_weight: 1.75,
            flood_expansions: 20_000,
            scaled_guidance_heuristic: true,
            repair_rejoin: true,
            reach_probe_cells: 16_384,
            shortcut_checks: 64,
        }
    }
}
