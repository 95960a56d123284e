//! The planner: D* Lite guidance + lattice search + speed profile, with a retained
//! route and repair after field updates (docs/design.md §6).

use crate::check::{self, Obstacles};
use crate::dstar::{DStarLite, DStarStop};
use crate::error::PlanError;
use crate::field::CostView;
use crate::guidance::{self, EdgeTable};
use crate::lattice::{self, PrimitiveParams, PrimitiveSet, SearchInputs, SearchStop, Workspace};
use crate::outcome::Outcome;
use crate::params::PlannerParams;
use crate::path_distance::PathDistance;
use crate::reach::{Reach, ReachScratch};
use crate::route::Route;
use crate::speed::{self, SpeedLimits};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};
use terrain::{GridGeometry, Heading, Policy, VehicleParams};

/// A vehicle pose in the map frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// East, m.
    pub x_m: f64,
    /// North, m.
    pub y_m: f64,
    /// Body heading, rad (0 = +x).
    pub psi_rad: f64,
}

/// The result of one planning query.
#[derive(Debug, Clone)]
pub struct PlanResult {
    /// Outcome.
    pub outcome: Outcome,
    /// The checked route (reached, or partial/budget: to the best state), with speeds.
    pub route: Option<Route>,
    /// D* Lite expansions spent by this query.
    pub grid_expansions: u64,
    /// Lattice expansions.
    pub lattice_expansions: u64,
    /// Candidates rejected by the whole-route check.
    pub rejected_candidates: u32,
    /// Heuristic-weight changes of the lattice search's flood schedule (0: finished
    /// at the first weight; `PlannerParams::flood_after_expansions`).
    pub search_phases: u8,
    /// Whether the route is a repair that rejoined the withdrawn route
    /// (`PlannerParams::repair_rejoin`, docs/design.md §6).
    pub rejoined: bool,
    /// Guidance path Π_g (cell indices), empty when there is none.
    pub guidance: Vec<usize>,
    /// Wall time of the query.
    pub elapsed: Duration,
    /// Wall time until the guidance path Π_g was known (graph set-up, reachability
    /// probe, D* Lite settlement of the start), part of `elapsed`.
    pub guidance_elapsed: Duration,
    /// Wall time of the lattice search's whole-route checks of candidate routes
    /// (fine checker), part of `elapsed`.
    pub check_elapsed: Duration,
    /// Distance from the requested start to the route's first sample, m (0 when the
    /// route begins at the exact start; up to half a cell diagonal when no admissible
    /// start connection existed and the route begins at the lattice snap); `None`
    /// without a route.
    pub start_offset_m: Option<f64>,
    /// Distance from the route's last sample to the goal position, m (≤ 0.05 m with
    /// an exact final connection, up to the goal tolerance for the fallback, more for
    /// a partial route); `None` without a route.
    pub goal_distance_m: Option<f64>,
}

/// What to do with the retained route after a field update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RetainDecision {
    /// No route is held.
    Idle,
    /// The route is still feasible (soft-cost changes only): keep it.
    Retain,
    /// The route now crosses an inadmissible pair or an obstruction: publish it as
    /// withdrawn, then call [`Planner::repair`].
    Withdraw,
}

/// Planner state kept across queries: primitives, the D* Lite graph towards the
/// current goal, the lattice workspace and the retained route.
///
/// # Example
///
/// A route across open flat ground (K = 1 at every cell and heading, nothing
/// obstructed) from a pose facing the goal, 14 m due east:
///
/// ```
/// use ipc_types::{CellCost, HeadingCost};
/// use plannerd::{Obstacles, Outcome, Planner, PlannerParams, Pose};
/// use std::sync::atomic::AtomicBool;
/// use terrain::{GridGeometry, Policy, QueryField, VehicleParams};
///
/// let geometry = GridGeometry::new(0.0, 0.0, 0.2, 100, 50).unwrap(); // 20 × 10 m
/// let flat = CellCost {
///     headings: [HeadingCost { k: 1.0, reasons: 0, ..Default::default() }; 8],
/// };
/// let field = QueryField::from_cells(geometry, vec![flat; geometry.len()]).unwrap();
/// let obstacles = Obstacles::new(geometry, vec![false; geometry.len()]);
///
/// let params = PlannerParams::default();
/// let mut planner = Planner::new(VehicleParams::default(), Policy::default(), params, 0.2)?;
/// let start = Pose { x_m: 3.0, y_m: 5.0, psi_rad: 0.0 };
/// let result = planner.plan(&field, &obstacles, start, (17.0, 5.0), &AtomicBool::new(false))?;
///
/// assert_eq!(result.outcome, Outcome::Reached);
/// let route = result.route.expect("a reached goal has a route");
/// assert!((route.length_m - 14.0).abs() < 0.05, "{} m", route.length_m);
/// let end = route.samples.last().expect("samples");
/// assert!((end.x_m - 17.0).abs() < 0.05 && (end.y_m - 5.0).abs() < 0.05);
/// assert!(planner.route().is_some()); // retained for later field updates
/// # Ok::<(), plannerd::PlanError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Planner {
    vehicle: VehicleParams,
    policy: Policy,
    params: PlannerParams,
    prims: PrimitiveSet,
    geometry: Option<GridGeometry>,
    dstar: Option<DStarLite>,
    edges: Option<EdgeTable>,
    goal_xy_m: Option<(f64, f64)>,
    ws: Workspace,
    reach: ReachScratch,
    route: Option<Route>,
    /// The last route withdrawn or cleared, for the next repair to rejoin.
    withdrawn: Option<Route>,
}

impl Planner {
    /// A planner for a vehicle, policy and grid resolution (the primitives are built
    /// for `resolution_m` and rebuilt by [`Planner::plan`] for a field of another
    /// resolution).
    pub fn new(
        vehicle: VehicleParams,
        policy: Policy,
        params: PlannerParams,
        resolution_m: f64,
    ) -> Result<Self, PlanError> {
        let prims = Self::primitives(&vehicle, &params, resolution_m)?;
        Ok(Self {
            vehicle,
            policy,
            params,
            prims,
            geometry: None,
            dstar: None,
            edges: None,
            goal_xy_m: None,
            ws: Workspace::default(),
            reach: ReachScratch::default(),
            route: None,
            withdrawn: None,
        })
    }

    fn primitives(
        vehicle: &VehicleParams,
        params: &PlannerParams,
        resolution_m: f64,
    ) -> Result<PrimitiveSet, PlanError> {
        vehicle
            .validate()
            .map_err(|e| PlanError::Primitives(e.to_string()))?;
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(PlanError::Primitives(format!(
                "resolution_m {resolution_m}"
            )));
        }
        if !(vehicle.turning_radius_m.is_finite() && vehicle.turning_radius_m > 0.0) {
            return Err(PlanError::Primitives(format!(
                "turning_radius_m {}",
                vehicle.turning_radius_m
            )));
        }
        crate::bounds::check_primitive_work(vehicle, params, resolution_m)?;
        PrimitiveSet::new(PrimitiveParams {
            resolution_m,
            turning_radius_m: vehicle.turning_radius_m,
            straight_spacing_m: params.straight_spacing_m,
            arc_spacing_m: params.arc_spacing_m,
            half_length_m: 0.5 * vehicle.body_length_m + vehicle.d_safe_m,
            half_width_m: 0.5 * vehicle.body_width_m + vehicle.d_safe_m,
        })
        .ok_or_else(|| PlanError::Primitives("no lattice connection for a turn".into()))
    }

    /// The precomputed primitives.
    pub fn primitive_set(&self) -> &PrimitiveSet {
        &self.prims
    }
    /// Parameters.
    pub fn params(&self) -> &PlannerParams {
        &self.params
    }
    /// Whether repairs rejoin the withdrawn route ([`PlannerParams::repair_rejoin`]).
    pub fn set_repair_rejoin(&mut self, on: bool) {
        self.params.repair_rejoin = on;
    }

    /// Sets the wall-time budget of the following queries (e.g. what is left of a
    /// caller's budget after its own set-up).
    pub fn set_time_budget(&mut self, budget: Duration) {
        self.params.time_budget = budget;
    }
    /// Vehicle.
    pub fn vehicle(&self) -> &VehicleParams {
        &self.vehicle
    }
    /// Policy.
    pub fn policy(&self) -> &Policy {
        &self.policy
    }
    /// The retained route, if any.
    pub fn route(&self) -> Option<&Route> {
        self.route.as_ref()
    }
    /// The current goal, if any.
    pub fn goal(&self) -> Option<(f64, f64)> {
        self.goal_xy_m
    }
    /// Heap bytes of the planning state (D* Lite graph, edge table, lattice
    /// workspace, which grow with the map; the primitives, fixed; not the route).
    pub fn heap_bytes(&self) -> usize {
        self.dstar.as_ref().map_or(0, DStarLite::heap_bytes)
            + self.edges.as_ref().map_or(0, EdgeTable::heap_bytes)
            + self.ws.heap_bytes()
            + self.prims.heap_bytes()
            + self.reach.heap_bytes()
    }
    /// Drops the retained route (e.g. when the goal is cancelled).
    pub fn clear_route(&mut self) {
        // Kept for a repair towards the same goal to rejoin (PlannerParams::repair_rejoin).
        self.withdrawn = self.route.take();
    }

    fn check_grids<F: CostView + ?Sized>(
        field: &F,
        obstacles: &Obstacles,
    ) -> Result<(), PlanError> {
        if field.geometry() != obstacles.geometry() {
            return Err(PlanError::GeometryMismatch {
                field: field.geometry().describe(),
                obstacles: obstacles.geometry().describe(),
            });
        }
        Ok(())
    }

    /// Plans from `start` to `goal_xy_m` (replacing the goal and the retained route).
    /// The D* Lite graph is reused when the goal cell and grid are unchanged.
    pub fn plan<F: CostView + ?Sized>(
        &mut self,
        field: &F,
        obstacles: &Obstacles,
        start: Pose,
        goal_xy_m: (f64, f64),
        cancel: &AtomicBool,
    ) -> Result<PlanResult, PlanError> {
        self.withdrawn = None;
        self.plan_rejoining(field, obstacles, start, goal_xy_m, None, cancel)
    }

    /// [`Planner::plan`], whose search may also end by rejoining `rejoin` (a
    /// withdrawn route towards the same goal on the same grid).
    fn plan_rejoining<F: CostView + ?Sized>(
        &mut self,
        field: &F,
        obstacles: &Obstacles,
        start: Pose,
        goal_xy_m: (f64, f64),
        rejoin: Option<&Route>,
        cancel: &AtomicBool,
    ) -> Result<PlanResult, PlanError> {
        Self::check_grids(field, obstacles)?;
        let started = Instant::now();
        let geo = *field.geometry();
        let resolution_m = f64::from(geo.resolution_m);
        if self.prims.params().resolution_m != resolution_m {
            // Primitives end on lattice poses of the resolution they were built for.
            self.prims = Self::primitives(&self.vehicle, &self.params, resolution_m)?;
        }
        let rejoin =
            rejoin.filter(|_| self.geometry == Some(geo) && self.goal_xy_m == Some(goal_xy_m));
        if self.geometry != Some(geo) {
            self.dstar = None;
            self.edges = None;
            self.geometry = Some(geo);
        }
        let same_goal = self.goal_xy_m == Some(goal_xy_m);
        self.goal_xy_m = Some(goal_xy_m);
        self.route = None;
        let mut res = PlanResult {
            outcome: Outcome::NoRoute,
            route: None,
            grid_expansions: 0,
            lattice_expansions: 0,
            rejected_candidates: 0,
            search_phases: 0,
            rejoined: false,
            guidance: Vec::new(),
            elapsed: Duration::ZERO,
            guidance_elapsed: Duration::ZERO,
            check_elapsed: Duration::ZERO,
            start_offset_m: None,
            goal_distance_m: None,
        };
        let done = |mut r: PlanResult, o: Outcome| {
            r.outcome = o;
            r.elapsed = started.elapsed();
            Ok(r)
        };
        let Some((gi, gj)) = geo.cell_at(goal_xy_m.0, goal_xy_m.1) else {
            self.dstar = None;
            self.edges = None;
            return done(res, Outcome::GoalOutsideMap);
        };
        let goal_cell = geo.index(gi, gj);
        // Non-finite coordinates fall outside the map in `cell_at`; a non-finite
        // heading has no heading bin: both are an inadmissible start.
        let Some((si, sj)) = geo
            .cell_at(start.x_m, start.y_m)
            .filter(|_| start.psi_rad.is_finite())
        else {
            return done(res, Outcome::StartInadmissible);
        };
        let start_cell = geo.index(si, sj);
        let start_heading = Heading::nearest(start.psi_rad);
        if field.k(start_cell, start_heading).is_none() {
            return done(res, Outcome::StartInadmissible);
        }
        // The graph is reused only with its edge table (both kept current by
        // `on_field_update`) for the same goal; the table alone is reused for a new
        // goal on the same map; otherwise both are built from `field`.
        // D* Lite's heuristic is measured from behind the start, where the reverse
        // start connections end (`lattice::search::seed_focus`: 39 % fewer grid
        // expansions for the first plan at 250k cells), for new and kept graphs alike.
        let focus = lattice::search::seed_focus(&geo, start_cell, start_heading, &self.params);
        let mut reused = false;
        let (mut dstar, edges) = match (self.dstar.take(), self.edges.take()) {
            (Some(mut d), Some(e)) if same_goal && d.goal() == goal_cell && e.fits(field) => {
                d.set_start(focus);
                reused = true;
                (d, e)
            }
            (_, Some(e)) if e.fits(field) => {
                let goals = guidance::goal_cells(&geo, goal_xy_m, self.params.goal_tolerance_m);
                (DStarLite::new(&geo, &goals, focus, &e.priced(field)), e)
            }
            _ => {
                let e = EdgeTable::from_field(field, self.params.reverse_multiplier)
                    .with_scaled_heuristic(self.params.scaled_guidance_heuristic);
                let goals = guidance::goal_cells(&geo, goal_xy_m, self.params.goal_tolerance_m);
                (DStarLite::new(&geo, &goals, focus, &e.priced(field)), e)
            }
        };
        let e0 = dstar.expansions();
        let budget = e0.saturating_add(self.params.coarse_expansions);
        let priced = edges.priced(field);
        let cancellable = guidance::Cancellable {
            edges: &priced,
            cancel,
        };
        if reused && self.params.reach_probe_cells > 0 {
            // A kept graph after field updates: a cut-off goal would cost D* Lite a
            // raise of everything it had settled (crate::reach). The probe runs only
            // once settling the start has cost as many expansions as the probe may
            // visit cells per side: most repairs settle sooner and pay nothing, a
            // cut-off goal pays that many expansions and the probe. D* Lite resumes
            // where it stopped, so its expansions and answers are unchanged.
            let probe_at = e0.saturating_add(self.params.reach_probe_cells as u64);
            if probe_at < budget
                && dstar.cost_to_go(start_cell, &cancellable, probe_at) == Err(DStarStop::Budget)
            {
                let goals = guidance::goal_cells(&geo, goal_xy_m, self.params.goal_tolerance_m);
                let reach = self.reach.probe(
                    &geo,
                    &priced,
                    start_cell,
                    &goals,
                    self.params.reach_probe_cells,
                );
                tracing::debug!(?reach, "reachability probe");
                if reach == Reach::CutOff {
                    res.grid_expansions = dstar.expansions() - e0;
                    self.dstar = Some(dstar);
                    self.edges = Some(edges);
                    return done(res, Outcome::NoRoute);
                }
            }
        }
        let guide =
            guidance::guidance_path_from(&mut dstar, start_cell, &cancellable, budget, geo.len());
        let path = match guide {
            Err(DStarStop::Cancelled) => {
                // The graph may be half-updated: drop it, the next query rebuilds it
                // (the edge table is not touched by a search and stays).
                res.grid_expansions = dstar.expansions() - e0;
                self.edges = Some(edges);
                return done(res, Outcome::Cancelled);
            }
            Err(DStarStop::Budget) => {
                res.grid_expansions = dstar.expansions() - e0;
                self.dstar = Some(dstar);
                self.edges = Some(edges);
                return done(res, Outcome::BudgetExhausted);
            }
            Ok(None) => {
                res.grid_expansions = dstar.expansions() - e0;
                self.dstar = Some(dstar);
                self.edges = Some(edges);
                return done(res, Outcome::NoRoute);
            }
            Ok(Some(p)) => p,
        };
        res.guidance_elapsed = started.elapsed();
        let dist = PathDistance::new(&geo, &path);
        let inputs = SearchInputs {
            field,
            obstacles,
            prims: &self.prims,
            edges: &priced,
            guidance_distance_m: &dist,
            vehicle: &self.vehicle,
            policy: &self.policy,
            params: &self.params,
            cancel,
            started,
            start,
            rejoin,
        };
        let sr = lattice::search(
            &inputs,
            &mut dstar,
            &mut self.ws,
            start_cell,
            start_heading,
            goal_xy_m,
            budget,
        );
        res.grid_expansions = dstar.expansions() - e0;
        res.lattice_expansions = sr.expansions;
        res.rejected_candidates = sr.rejected_candidates;
        res.search_phases = sr.phases;
        res.rejoined = sr.rejoined;
        res.check_elapsed = sr.check_elapsed;
        res.guidance = path;
        self.dstar = Some(dstar);
        self.edges = Some(edges);
        let mut route = sr.route;
        if let Some(r) = route.as_mut() {
            speed::apply(r, &SpeedLimits::from_vehicle(&self.vehicle));
        }
        let outcome = match sr.stop {
            SearchStop::Reached => Outcome::Reached,
            SearchStop::Exhausted if route.is_some() => Outcome::Partial,
            SearchStop::Exhausted => Outcome::NoRoute,
            SearchStop::Budget | SearchStop::Time => Outcome::BudgetExhausted,
            SearchStop::Cancelled => Outcome::Cancelled,
        };
        if matches!(outcome, Outcome::Reached | Outcome::Partial) {
            self.route = route.clone();
        }
        res.start_offset_m = route
            .as_ref()
            .and_then(Route::start_pose)
            .map(|(x, y, _)| (x - start.x_m).hypot(y - start.y_m));
        res.goal_distance_m = route
            .as_ref()
            .and_then(Route::end_pose)
            .map(|(x, y, _)| (x - goal_xy_m.0).hypot(y - goal_xy_m.1));
        res.route = route;
        done(res, outcome)
    }

    /// Whether `route` is still feasible on `field` by the same acceptance as at plan
    /// time: every primitive and connection passes the search's checks (K samples admissible, swept
    /// rectangle clear) and the independent fine checker finds no violation (soft-cost
    /// changes do not matter).
    pub fn route_feasible<F: CostView + ?Sized>(
        &self,
        route: &Route,
        field: &F,
        obstacles: &Obstacles,
    ) -> bool {
        let geo = field.geometry();
        let coarse = route.steps.iter().all(|st| {
            let Some(p) = self.prims.from_heading(st.start).get(usize::from(st.prim)) else {
                return false;
            };
            let (i, j) = geo.cell_of(st.cell as usize);
            let (i, j) = (i64::from(i), i64::from(j));
            check::primitive_k_integral(field, p, i, j).is_some()
                && check::primitive_clear(obstacles, p, i, j)
        }) && route
            .head
            .iter()
            .chain(route.tail.iter())
            .all(|c| check::connector_accepted(field, obstacles, &self.prims, c).is_some());
        coarse
            && check::fine_check(
                route,
                &self.prims,
                field,
                obstacles,
                &self.vehicle,
                &self.policy,
                self.params.check_spacing_m,
                self.params.check_angle_rad,
            )
            .is_clear()
    }

    /// Applies a field update: the D* Lite graph updates the edges touching
    /// `changed_cells` (costd's recomputed cells), and the retained route is judged.
    pub fn on_field_update<F: CostView + ?Sized>(
        &mut self,
        field: &F,
        obstacles: &Obstacles,
        changed_cells: &[u32],
    ) -> Result<RetainDecision, PlanError> {
        if !self.update_graph(field, obstacles, changed_cells)? {
            return Ok(RetainDecision::Idle);
        }
        let Some(route) = self.route.as_ref() else {
            return Ok(RetainDecision::Idle);
        };
        if self.route_feasible(route, field, obstacles) {
            Ok(RetainDecision::Retain)
        } else {
            self.clear_route();
            Ok(RetainDecision::Withdraw)
        }
    }

    /// The graph half of [`Planner::on_field_update`] (D* Lite edges touching
    /// `changed_cells`), leaving the judgement of the retained route to the caller
    /// (plannerd judges only the part ahead of the vehicle, `crate::progress`).
    /// Whether a route is still held.
    pub fn update_graph<F: CostView + ?Sized>(
        &mut self,
        field: &F,
        obstacles: &Obstacles,
        changed_cells: &[u32],
    ) -> Result<bool, PlanError> {
        Self::check_grids(field, obstacles)?;
        if self.geometry != Some(*field.geometry()) {
            self.dstar = None;
            self.edges = None;
            self.route = None;
            self.withdrawn = None;
            return Ok(false);
        }
        match self.edges.as_mut() {
            Some(e) if e.fits(field) => {
                e.update(field, changed_cells);
                // A K below the graph's heuristic scale would make its heuristic
                // inconsistent: the next query builds a new graph on the table.
                match self.dstar.as_mut() {
                    Some(d) if e.min_multiplier() >= d.heuristic_scale() => {
                        d.update_cells(changed_cells, &e.priced(field));
                    }
                    _ => self.dstar = None,
                }
            }
            _ => {
                self.dstar = None;
                self.edges = None;
            }
        }
        Ok(self.route.is_some())
    }

    /// Replans from the current pose towards the held goal with the updated D* Lite
    /// graph. The result's outcome is `Reached` for a continuation; anything else
    /// means no continuation is issued (the retained route stays withdrawn).
    pub fn repair<F: CostView + ?Sized>(
        &mut self,
        field: &F,
        obstacles: &Obstacles,
        current: Pose,
        cancel: &AtomicBool,
    ) -> Result<Option<PlanResult>, PlanError> {
        let Some(goal) = self.goal_xy_m else {
            return Ok(None);
        };
        let old = self.withdrawn.take().filter(|_| self.params.repair_rejoin);
        let r = self.plan_rejoining(field, obstacles, current, goal, old.as_ref(), cancel)?;
        if r.outcome != Outcome::Reached {
            self.route = None;
        }
        Ok(Some(r))
    }
}
