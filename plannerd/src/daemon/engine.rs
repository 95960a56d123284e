//! The planning side of the daemon: holds the goal and the [`Planner`], and turns
//! each field change into the route events of docs/design.md §6 (planned / retained /
//! withdrawn → repaired or no continuation), and with a vehicle pose the progress
//! rules of docs/design.md "Vehicle progress" (only the remaining route is judged,
//! repairs start at the pose, off-route replans, arrival).

use crate::check::Obstacles;
use crate::field::CostView;
use crate::outcome::Outcome;
use crate::planner::{PlanResult, Planner, Pose, RetainDecision};
use crate::progress::{self, ProgressParams};
use crate::{PlanError, PlannerParams, Route};
use ipc_types::{GoalRequest, RouteEvent, RouteOutcome};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};
use terrain::{Policy, VehicleParams};

/// One message to publish on `vctp/plan/routes`.
#[derive(Debug, Clone)]
pub(super) struct Emission {
    /// Event.
    pub event: RouteEvent,
    /// Outcome of the planning run behind it.
    pub outcome: RouteOutcome,
    /// The route (empty for withdrawn / no continuation / failed).
    pub route: Option<Route>,
    /// Wall time spent (planning, or the feasibility check), ns.
    pub plan_ns: u64,
    /// D* Lite expansions.
    pub expansions_grid: u64,
    /// Lattice expansions.
    pub expansions_lattice: u64,
    /// Why a search ended short of the goal (`Partial`, `NoRoute`,
    /// `BudgetExhausted`): its route flags go into the header.
    pub explanation: Option<crate::explain::Explanation>,
}

impl Emission {
    /// A message without a route (arrived, withdrawn, failed, no continuation) after
    /// `plan_ns` of checking and no search.
    fn bare(event: RouteEvent, outcome: RouteOutcome, plan_ns: u64) -> Self {
        Self {
            event,
            outcome,
            route: None,
            plan_ns,
            expansions_grid: 0,
            expansions_lattice: 0,
            explanation: None,
        }
    }
}

/// The active goal.
#[derive(Debug, Clone, Copy)]
struct Goal {
    id: u64,
    start: Pose,
    goal_xy_m: (f64, f64),
}

/// A planning run that is due: executed by [`Engine::run_job`], off the event loop.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Job {
    /// A fresh plan for the held goal; the field changed in `changed` cells since
    /// the graph was last brought up to date.
    Plan {
        /// Cells changed since the last update of the planner's graph.
        changed: Vec<u32>,
    },
    /// A repair (replan from the current pose `from`: the vehicle's, else the
    /// goal's start) after a withdrawal or while stranded.
    Repair {
        /// Start pose of the repair.
        from: Pose,
    },
}

/// What the progress rules did, for plannerd's counters (docs/ipc.md §8.2).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct ProgressCounts {
    /// Replans because the pose was off the held route.
    pub pose_replans: u64,
    /// Cost updates that blocked only the route behind the vehicle.
    pub behind_blocks: u64,
}

/// Goal + planner + the retained route's state.
#[derive(Debug)]
pub(super) struct Engine {
    vehicle: VehicleParams,
    policy: Policy,
    params: PlannerParams,
    planner: Option<Planner>,
    goal: Option<Goal>,
    /// A goal arrived (or the field was reset) and a fresh plan is due.
    plan_due: bool,
    /// The last repair failed: no route is held; later updates retry the repair.
    stranded: bool,
    /// The planning run that is due (taken by [`Engine::take_job`]).
    job: Option<Job>,
    /// The vehicle's current pose (`None`: no fresh pose; plan from the goal's start).
    pose: Option<Pose>,
    /// Arc length of the held route the vehicle has reached, m.
    progress_s_m: f64,
    progress_params: ProgressParams,
    counts: ProgressCounts,
    /// What the held route is known to pass (for the bounded check).
    verified: Verified,
    /// Cells whose obstruction changed since the last judgement (sorted, unique).
    obstruction_changed: Vec<u32>,
    recheck: RecheckCounts,
}

/// Maps the planner's outcome to the wire code.
pub(crate) fn wire_outcome(o: Outcome) -> RouteOutcome {
    match o {
        Outcome::Reached => RouteOutcome::Reached,
        Outcome::Partial => RouteOutcome::Partial,
        Outcome::NoRoute => RouteOutcome::NoRoute,
        Outcome::StartInadmissible => RouteOutcome::StartInadmissible,
        Outcome::GoalOutsideMap => RouteOutcome::GoalOutsideMap,
        Outcome::BudgetExhausted => RouteOutcome::BudgetExhausted,
        Outcome::Cancelled => RouteOutcome::Cancelled,
    }
}

/// Why a goal request is refused before it reaches the engine (wrong schema
/// version, unknown flags), in words; `None` for an acceptable request.
pub(crate) fn goal_problem(g: &GoalRequest) -> Option<String> {
    if g.schema_version != ipc_types::PROTOCOL_VERSION {
        return Some(format!(
            "goal with schema_version {} rejected (expected {})",
            g.schema_version,
            ipc_types::PROTOCOL_VERSION
        ));
    }
    if g.flags & !ipc_types::goal_flags::ALL != 0 {
        return Some(format!("goal with unknown flags {:#x} rejected", g.flags));
    }
    None
}

/// Whether [`Engine::set_goal`] would change the active goal `active` with `g`
/// (a new or re-sent goal with finite coordinates, or a cancel of the active one):
/// the event loop then cancels a running plan. `g` has passed [`goal_problem`].
pub(crate) fn supersedes(active: Option<u64>, g: &GoalRequest) -> bool {
    if g.flags & ipc_types::goal_flags::CANCEL != 0 {
        return active == Some(g.goal_id);
    }
    goal_finite(g)
}

fn goal_finite(g: &GoalRequest) -> bool {
    [
        g.start_x_m,
        g.start_y_m,
        g.start_psi_rad,
        g.goal_x_m,
        g.goal_y_m,
    ]
    .iter()
    .all(|v| v.is_finite())
}

fn ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

fn from_result(event: RouteEvent, r: PlanResult) -> Emission {
    Emission {
        event,
        outcome: wire_outcome(r.outcome),
        route: r.route,
        plan_ns: ns(r.elapsed),
        expansions_grid: r.grid_expansions,
        expansions_lattice: r.lattice_expansions,
        explanation: None,
    }
}

/// What is known about the held route on the current inputs, so that a cost
/// update needs only the bounded check of [`super::recheck`] (which assumes the
/// route passed the full check before the update). Forgotten whenever the route
/// changes and on FULL / RESET updates and resyncs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Verified {
    /// The whole route (with its requested start): `None` unknown, else whether it
    /// passed the full check.
    whole: Option<bool>,
    /// The remaining route from this arc length on passed the full check, m.
    from_s_m: Option<f64>,
}

/// How the retained route was judged (plannerd's counters).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct RecheckCounts {
    /// Judgements by the bounded check.
    pub bounded: u64,
    /// Judgements by the full check (first after a plan, FULL / RESET, resync).
    pub full: u64,
    /// Route segments re-checked by the bounded checks, total.
    pub segments_checked: u64,
    /// Route segments the bounded checks skipped, total.
    pub segments_skipped: u64,
}

/// The inputs of one judgement.
struct JudgeInputs<'a, F: ?Sized> {
    vehicle: &'a VehicleParams,
    field: &'a F,
    obstacles: &'a Obstacles,
    /// Cells (sorted) in which the field or the obstruction layer changed.
    region: &'a [u32],
    pose: Option<Pose>,
    from_s_m: f64,
    pp: &'a ProgressParams,
}

/// Judges the held route after a field update: with a current `pose`, only the
/// part ahead of the vehicle (projected from `from_s_m` on) must stay feasible (a
/// block behind it is counted, once, not withdrawn); without one, the whole route.
/// A route (or remaining route) known to have passed the full check is judged by
/// the bounded check on the changed cells only. Clears the route on `Withdraw`.
fn judge<F: CostView + ?Sized>(
    planner: &mut Planner,
    inp: &JudgeInputs<'_, F>,
    verified: &mut Verified,
    counts: &mut ProgressCounts,
    rc: &mut RecheckCounts,
) -> RetainDecision {
    let Some(route) = planner.route() else {
        return RetainDecision::Idle;
    };
    let mut check = |r: &Route, known: bool| -> bool {
        if known {
            let (ok, st) = super::recheck::route_feasible_after(
                planner,
                inp.vehicle,
                r,
                inp.field,
                inp.obstacles,
                inp.region,
            );
            rc.bounded += 1;
            rc.segments_checked += st.checked as u64;
            rc.segments_skipped += st.segments.saturating_sub(st.checked) as u64;
            ok
        } else {
            rc.full += 1;
            planner.route_feasible(r, inp.field, inp.obstacles)
        }
    };
    let ahead_s_m = inp
        .pose
        .and_then(|p| progress::project(&route.samples, p, inp.from_s_m, inp.pp))
        .map(|proj| proj.s_m.max(inp.from_s_m));
    let feasible = match ahead_s_m {
        Some(s) => {
            let rest = progress::remaining(route, planner.primitive_set(), s);
            let known = verified.whole == Some(true) || verified.from_s_m.is_some_and(|c| c <= s);
            let ok = check(&rest, known);
            if ok {
                verified.from_s_m = Some(verified.from_s_m.map_or(s, |c| c.min(s)));
                let whole_ok = match verified.whole {
                    Some(false) => false,
                    Some(true) => check(route, true),
                    None => check(route, false),
                };
                if !whole_ok && verified.whole != Some(false) {
                    counts.behind_blocks += 1;
                    tracing::info!(
                        "a block behind the vehicle (before s = {s:.1} m): route retained"
                    );
                }
                verified.whole = Some(whole_ok);
            }
            ok
        }
        None => {
            let ok = check(route, verified.whole == Some(true));
            verified.whole = Some(ok);
            ok
        }
    };
    if feasible {
        RetainDecision::Retain
    } else {
        planner.clear_route();
        *verified = Verified::default();
        RetainDecision::Withdraw
    }
}

impl Engine {
    /// An engine without goal.
    pub(super) fn new(vehicle: VehicleParams, policy: Policy, params: PlannerParams) -> Self {
        Self {
            vehicle,
            policy,
            params,
            planner: None,
            goal: None,
            plan_due: false,
            stranded: false,
            job: None,
            pose: None,
            progress_s_m: 0.0,
            progress_params: ProgressParams::default(),
            counts: ProgressCounts::default(),
            verified: Verified::default(),
            obstruction_changed: Vec::new(),
            recheck: RecheckCounts::default(),
        }
    }

    /// Heap bytes the planner holds (its graph and D* Lite search), 0 without one.
    pub(crate) fn planner_heap_bytes(&self) -> usize {
        self.planner.as_ref().map_or(0, Planner::heap_bytes)
    }

    /// How the retained route was judged so far.
    pub(crate) fn recheck_counts(&self) -> RecheckCounts {
        self.recheck
    }

    /// The next judgement of the held route is a full check (a FULL or RESET
    /// update, a resync, or an obstruction layer replaced wholesale).
    pub(crate) fn forget_checks(&mut self) {
        self.verified = Verified::default();
        self.obstruction_changed.clear();
    }

    /// Cells whose stamped obstruction changed (the map mirror advanced): they join
    /// the changed cells of the next judgement.
    pub(crate) fn note_obstruction_changes(&mut self, cells: &[u32]) {
        if cells.is_empty() {
            return;
        }
        self.obstruction_changed.extend_from_slice(cells);
        self.obstruction_changed.sort_unstable();
        self.obstruction_changed.dedup();
    }

    /// What the progress rules did so far.
    pub(crate) fn counts(&self) -> ProgressCounts {
        self.counts
    }

    /// Where a repair starts now: the vehicle's current pose, else the goal's start.
    fn repair_from(&self, goal: &Goal) -> Pose {
        self.pose.unwrap_or(goal.start)
    }

    fn nothing_held(&mut self) {
        self.forget_checks();
        self.plan_due = false;
        self.stranded = false;
        self.job = None;
        if let Some(p) = self.planner.as_mut() {
            p.clear_route();
        }
    }

    /// Takes the vehicle's current pose without applying the progress rules
    /// (plannerd has no field yet).
    pub(crate) fn set_pose(&mut self, pose: Option<Pose>) {
        self.pose = pose;
    }

    /// Takes the vehicle's current pose (`None` when there is no fresh one) and
    /// applies the progress rules: within the goal tolerance → `Arrived` (the goal
    /// ends); off the held route → `Withdrawn` with a repair from the pose due
    /// ([`Engine::take_job`]); else the reached arc length advances.
    pub(super) fn on_pose(&mut self, pose: Option<Pose>) -> Vec<Emission> {
        self.pose = pose;
        let (Some(p), Some(goal)) = (pose, self.goal) else {
            return Vec::new();
        };
        if progress::has_arrived(p, goal.goal_xy_m, self.params.goal_tolerance_m) {
            self.goal = None;
            self.nothing_held();
            return vec![Emission::bare(
                RouteEvent::Arrived,
                RouteOutcome::Reached,
                0,
            )];
        }
        if self.plan_due || self.job.is_some() {
            return Vec::new();
        }
        let Some(planner) = self.planner.as_mut() else {
            return Vec::new();
        };
        let Some(route) = planner.route() else {
            return Vec::new();
        };
        let t0 = Instant::now();
        let Some(proj) =
            progress::project(&route.samples, p, self.progress_s_m, &self.progress_params)
        else {
            return Vec::new();
        };
        if !progress::is_off_route(&proj, &self.progress_params) {
            self.progress_s_m = self.progress_s_m.max(proj.s_m);
            return Vec::new();
        }
        tracing::info!(
            "vehicle off the route (lateral {:.2} m, heading {:.1}°): replanning from its pose",
            proj.lateral_m,
            proj.heading_err_rad.to_degrees()
        );
        planner.clear_route();
        self.verified = Verified::default();
        self.counts.pose_replans += 1;
        self.job = Some(Job::Repair { from: p });
        vec![Emission::bare(
            RouteEvent::Withdrawn,
            RouteOutcome::NoRoute,
            ns(t0.elapsed()),
        )]
    }

    /// Assesses a route (docs/design.md §7) on the current field and map, with the independent
    /// fine checker. `None` before the planner exists or when the grids differ.
    pub(super) fn assess<F: CostView + ?Sized>(
        &self,
        route: &Route,
        field: &F,
        map: &terrain::TerrainMap,
        obstacles: &Obstacles,
        catalogue: &terrain::SurfaceCatalogue,
    ) -> Option<crate::assess::Assessment> {
        let planner = self.planner.as_ref()?;
        let goal = self.goal?;
        let assessed = crate::assess::assess(
            route,
            &crate::assess::AssessInputs::for_planner(
                planner,
                &self.params,
                map,
                field,
                obstacles,
                catalogue,
                goal.goal_xy_m,
            ),
        );
        match assessed {
            Ok(a) => Some(a),
            Err(e) => {
                tracing::warn!("route not assessed: {e}");
                None
            }
        }
    }

    /// The active goal's id (0 = none).
    pub(super) fn goal_id(&self) -> u64 {
        self.goal.map_or(0, |g| g.id)
    }

    /// Takes a goal request. Returns a `Cancelled` emission for the goal it
    /// supersedes or cancels (if one was active).
    pub(super) fn set_goal(&mut self, g: &GoalRequest) -> Option<(u64, Emission)> {
        let previous = self.goal.map(|p| p.id);
        let cancelled = |id: u64| {
            (
                id,
                Emission::bare(RouteEvent::Failed, RouteOutcome::Cancelled, 0),
            )
        };
        if g.flags & ipc_types::goal_flags::CANCEL != 0 {
            if previous == Some(g.goal_id) {
                self.goal = None;
                self.plan_due = false;
                self.job = None;
                if let Some(p) = self.planner.as_mut() {
                    p.clear_route();
                }
                return Some(cancelled(g.goal_id));
            }
            return None;
        }
        if !goal_finite(g) {
            tracing::warn!("goal {} has non-finite coordinates; ignored", g.goal_id);
            return None;
        }
        self.goal = Some(Goal {
            id: g.goal_id,
            start: Pose {
                x_m: g.start_x_m,
                y_m: g.start_y_m,
                psi_rad: g.start_psi_rad,
            },
            goal_xy_m: (g.goal_x_m, g.goal_y_m),
        });
        self.plan_due = true;
        self.stranded = false;
        self.job = None;
        previous.filter(|&p| p != g.goal_id).map(cancelled)
    }

    /// The active goal's id, if one is held.
    pub(crate) fn active_goal(&self) -> Option<u64> {
        self.goal.map(|g| g.id)
    }

    /// The field was replaced (new map or geometry): the next step plans afresh.
    pub(super) fn reset(&mut self) {
        self.planner = None;
        self.forget_checks();
        if self.goal.is_some() {
            self.plan_due = true;
        }
    }

    fn planner_for<F: CostView + ?Sized>(&mut self, field: &F) -> Result<&mut Planner, PlanError> {
        let res = f64::from(field.geometry().resolution_m);
        if self.planner.is_none() {
            self.planner = Some(Planner::new(
                self.vehicle.clone(),
                self.policy.clone(),
                self.params,
                res,
            )?);
        }
        self.planner
            .as_mut()
            .ok_or_else(|| PlanError::Primitives("planner unavailable".into()))
    }

    /// Runs what is due after the field (and map) changed in `changed` cells, or
    /// after a new goal (`changed` empty). Returns the messages to publish, in order;
    /// a planning run that became due (a fresh plan, or the repair after a
    /// `Withdrawn`) is left for [`Engine::take_job`], to run after they are
    /// published.
    pub(super) fn step<F: CostView + ?Sized>(
        &mut self,
        field: &F,
        obstacles: &Obstacles,
        changed: &[u32],
    ) -> Result<Vec<Emission>, PlanError> {
        if self.goal.is_none() {
            // Keep the D* Lite graph current even without a goal.
            if let Some(p) = self.planner.as_mut() {
                p.on_field_update(field, obstacles, changed)?;
            }
            return Ok(Vec::new());
        }
        if self.plan_due {
            self.plan_due = false;
            // The graph is brought up to date on the worker, before planning on it.
            self.job = Some(Job::Plan {
                changed: changed.to_vec(),
            });
            return Ok(Vec::new());
        }
        let t0 = Instant::now();
        let (pose, from_s_m, pp) = (self.pose, self.progress_s_m, self.progress_params);
        let mut counts = self.counts;
        let mut verified = self.verified;
        let mut rc = self.recheck;
        let obstruction_changed = std::mem::take(&mut self.obstruction_changed);
        let merged;
        let region: &[u32] = if obstruction_changed.is_empty() {
            changed
        } else {
            let mut m = obstruction_changed;
            m.extend_from_slice(changed);
            m.sort_unstable();
            m.dedup();
            merged = m;
            &merged
        };
        let vehicle = self.vehicle.clone();
        let planner = self.planner_for(field)?;
        let decision = if !planner.update_graph(field, obstacles, changed)? {
            verified = Verified::default();
            RetainDecision::Idle
        } else {
            let inputs = JudgeInputs {
                vehicle: &vehicle,
                field,
                obstacles,
                region,
                pose,
                from_s_m,
                pp: &pp,
            };
            judge(planner, &inputs, &mut verified, &mut counts, &mut rc)
        };
        let route = if decision == RetainDecision::Retain {
            planner.route().cloned()
        } else {
            None
        };
        self.verified = verified;
        self.recheck = rc;
        self.counts = counts;
        let check_ns = ns(t0.elapsed());
        match decision {
            RetainDecision::Retain => Ok(vec![Emission {
                event: RouteEvent::Retained,
                outcome: RouteOutcome::Reached,
                route,
                plan_ns: check_ns,
                expansions_grid: 0,
                expansions_lattice: 0,
                explanation: None,
            }]),
            RetainDecision::Withdraw => {
                // The withdrawal is out before the repair starts (docs/design.md §6).
                if let Some(goal) = self.goal {
                    self.job = Some(Job::Repair {
                        from: self.repair_from(&goal),
                    });
                }
                Ok(vec![Emission::bare(
                    RouteEvent::Withdrawn,
                    RouteOutcome::NoRoute,
                    check_ns,
                )])
            }
            RetainDecision::Idle => {
                if let (true, Some(goal)) = (self.stranded, self.goal) {
                    self.job = Some(Job::Repair {
                        from: self.repair_from(&goal),
                    });
                }
                Ok(Vec::new())
            }
        }
    }

    /// The planning run that became due in the last [`Engine::step`], if any.
    pub(crate) fn take_job(&mut self) -> Option<Job> {
        self.job.take()
    }

    /// Executes `job` (the planner's set-up, the graph update, the plan or repair):
    /// the slow part, run on the daemon's worker thread while the event loop keeps
    /// listening. `None` when `cancel` stopped it (the caller publishes what
    /// superseded it) or when no goal is held.
    pub(crate) fn run_job<F: CostView + ?Sized>(
        &mut self,
        job: Job,
        field: &F,
        obstacles: &Obstacles,
        cancel: &AtomicBool,
    ) -> Result<Option<Emission>, PlanError> {
        let Some(goal) = self.goal else {
            return Ok(None);
        };
        // `plan_ns` covers everything this run does before publishing: a first
        // goal's planner set-up (primitives), the graph update and the search.
        let started = Instant::now();
        // A new route (if any) is driven from its start, and is fully checked first.
        self.progress_s_m = 0.0;
        self.forget_checks();
        let planner = self.planner_for(field)?;
        let job_start = match &job {
            Job::Repair { from } => Some(*from),
            Job::Plan { .. } => None,
        };
        let mut emission = match job {
            Job::Plan { changed } => {
                planner.on_field_update(field, obstacles, &changed)?;
                let r = planner.plan(field, obstacles, goal.start, goal.goal_xy_m, cancel)?;
                if r.outcome == Outcome::Cancelled {
                    // Superseded: the next step plans for whatever replaced it.
                    self.plan_due = true;
                    return Ok(None);
                }
                let ok = r.outcome == Outcome::Reached || r.outcome == Outcome::Partial;
                self.stranded = !ok;
                let event = if ok {
                    RouteEvent::Planned
                } else {
                    RouteEvent::Failed
                };
                from_result(event, r)
            }
            Job::Repair { from } => match planner.repair(field, obstacles, from, cancel)? {
                Some(r) if r.outcome == Outcome::Cancelled => {
                    self.stranded = true;
                    return Ok(None);
                }
                Some(r) if r.outcome == Outcome::Reached => {
                    self.stranded = false;
                    from_result(RouteEvent::Repaired, r)
                }
                Some(r) => {
                    self.stranded = true;
                    let mut e = from_result(RouteEvent::NoContinuation, r);
                    e.route = None;
                    e
                }
                None => {
                    self.stranded = true;
                    Emission::bare(RouteEvent::NoContinuation, RouteOutcome::Cancelled, 0)
                }
            },
        };
        if matches!(
            emission.outcome,
            RouteOutcome::Partial | RouteOutcome::NoRoute | RouteOutcome::BudgetExhausted
        ) {
            let from = job_start.unwrap_or(goal.start);
            let e = crate::explain::explain(
                field,
                from,
                goal.goal_xy_m,
                self.params.goal_tolerance_m,
                self.params.reverse_multiplier,
                self.vehicle.turning_radius_m,
            );
            tracing::warn!(
                goal_id = goal.id,
                outcome = emission.outcome.name(),
                "the search ended short of the goal: {}",
                e.lines(emission.outcome != RouteOutcome::BudgetExhausted)
                    .join("; ")
            );
            emission.explanation = Some(e);
        }
        if emission.plan_ns != 0 {
            emission.plan_ns = ns(started.elapsed());
        }
        Ok(Some(emission))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use costd::{Compiler, Method};
    use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
    use terrain::QueryField;
    use terrain::{GridGeometry, MapParams, SurfaceCatalogue, TerrainMap};

    fn flat_map() -> TerrainMap {
        flat_map_sized(120)
    }

    /// A flat map of `width` × 60 cells at 0.2 m.
    fn flat_map_sized(width: u32) -> TerrainMap {
        let g = GridGeometry::new(0.0, 0.0, 0.2, width, 60).unwrap();
        let mut m = TerrainMap::new(g, 1, MapParams::default()).unwrap();
        let cell = MapCell {
            z_support_m: 0.0,
            z_upper_m: 0.0,
            confidence: 1.0,
            surface: 1,
            flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
            reserved: 0,
        };
        let h = MapIncrementHeader {
            flags: increment_flags::NEW_MAP,
            patch_w: g.width,
            patch_h: g.height,
            ..m.header_template()
        };
        m.apply(&h, &vec![cell; g.len()]).unwrap();
        m
    }

    fn compiler() -> Compiler {
        Compiler::new(
            &VehicleParams::default(),
            &Policy::default(),
            Method::Vctp,
            &SurfaceCatalogue::builtin(),
            0.2,
        )
        .unwrap()
    }

    /// One step with its planning run executed (not cancelled), as the daemon does.
    fn drive(
        e: &mut Engine,
        field: &QueryField,
        obstacles: &Obstacles,
        changed: &[u32],
    ) -> Vec<Emission> {
        let mut out = e.step(field, obstacles, changed).unwrap();
        if let Some(job) = e.take_job() {
            let cancel = AtomicBool::new(false);
            out.extend(e.run_job(job, field, obstacles, &cancel).unwrap());
        }
        out
    }

    fn goal(id: u64) -> GoalRequest {
        GoalRequest {
            schema_version: ipc_types::PROTOCOL_VERSION,
            goal_id: id,
            start_x_m: 4.0,
            start_y_m: 6.0,
            goal_x_m: 20.0,
            goal_y_m: 6.0,
            ..GoalRequest::default()
        }
    }

    #[test]
    fn planned_retained_withdrawn_repaired() {
        let mut map = flat_map();
        let mut c = compiler();
        let mut field = c.full(&map).unwrap();
        let mut e = Engine::new(
            VehicleParams::default(),
            Policy::default(),
            PlannerParams::default(),
        );
        assert!(drive(&mut e, &field, &Obstacles::from_map(&map), &[]).is_empty());
        assert!(e.set_goal(&goal(1)).is_none());
        let out = drive(&mut e, &field, &Obstacles::from_map(&map), &[]);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].event, RouteEvent::Planned);
        assert_eq!(out[0].outcome, RouteOutcome::Reached);
        // No change: retained, and no planning run is due.
        let out = e.step(&field, &Obstacles::from_map(&map), &[]).unwrap();
        assert_eq!(out[0].event, RouteEvent::Retained);
        assert!(e.take_job().is_none());
        // A 1 m block on the straight line: withdrawn, then repaired around it.
        let block = block_cell();
        let h = MapIncrementHeader {
            patch_i0: 60,
            patch_j0: 27,
            patch_w: 5,
            patch_h: 5,
            ..map.header_template()
        };
        let changes = map.apply(&h, &[block; 25]).unwrap();
        let stats = c.update(&map, &changes, &mut field).unwrap();
        let obstacles = Obstacles::from_map(&map);
        let out = e.step(&field, &obstacles, &stats.recomputed_cells).unwrap();
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].event, RouteEvent::Withdrawn);
        assert!(out[0].route.is_none());
        let job = e.take_job().unwrap();
        assert_eq!(
            job,
            Job::Repair {
                from: Pose {
                    x_m: 4.0,
                    y_m: 6.0,
                    psi_rad: 0.0
                }
            }
        );
        let cancel = AtomicBool::new(false);
        let repaired = e
            .run_job(job, &field, &obstacles, &cancel)
            .unwrap()
            .unwrap();
        assert_eq!(repaired.event, RouteEvent::Repaired);
        assert!(repaired.route.is_some());
        // A new goal id cancels the old one.
        let (old, cancelled) = e.set_goal(&goal(2)).unwrap();
        assert_eq!((old, cancelled.outcome), (1, RouteOutcome::Cancelled));
        assert_eq!(e.goal_id(), 2);
    }

    /// A 1.5 m tall obstruction cell on flat ground.
    fn block_cell() -> MapCell {
        MapCell {
            z_support_m: 0.0,
            z_upper_m: 1.5,
            confidence: 1.0,
            surface: 1,
            flags: cell_flags::GEOMETRY_OBSERVED
                | cell_flags::SURFACE_OBSERVED
                | cell_flags::OBSTRUCTION,
            reserved: 0,
        }
    }

    fn obstruction(map: &mut TerrainMap, i0: u32, j0: u32, n: u32) -> Vec<u32> {
        let block = block_cell();
        let h = MapIncrementHeader {
            patch_i0: i0,
            patch_j0: j0,
            patch_w: n,
            patch_h: n,
            ..map.header_template()
        };
        let cells = vec![block; (n * n) as usize];
        let changes = map.apply(&h, &cells).unwrap();
        let mut c = compiler();
        let mut field = c.full(map).unwrap();
        let stats = c.update(map, &changes, &mut field).unwrap();
        stats.recomputed_cells
    }

    fn at(x_m: f64) -> Option<Pose> {
        Some(Pose {
            x_m,
            y_m: 6.0,
            psi_rad: 0.0,
        })
    }

    /// Goal 1 from (4, 6) to (40, 6) on the 50 m map.
    fn long_goal() -> GoalRequest {
        GoalRequest {
            goal_x_m: 40.0,
            ..goal(1)
        }
    }

    /// The 50 m flat map and an engine holding the planned route of [`long_goal`].
    fn planned_on_long_map() -> (TerrainMap, Engine) {
        let map = flat_map_sized(250);
        let field = compiler().full(&map).unwrap();
        let mut e = Engine::new(
            VehicleParams::default(),
            Policy::default(),
            PlannerParams::default(),
        );
        e.set_goal(&long_goal());
        let out = drive(&mut e, &field, &Obstacles::from_map(&map), &[]);
        assert_eq!(out[0].event, RouteEvent::Planned);
        (map, e)
    }

    #[test]
    fn with_a_pose_only_the_route_ahead_is_judged_and_repairs_start_at_the_pose() {
        let (mut map, mut e) = planned_on_long_map();
        // The vehicle has driven to x = 14 m (the route runs 4 → 40 m along y = 6).
        assert!(e.on_pose(at(14.0)).is_empty());
        // A block at x = 6–7 m, behind it: the route is retained (and counted).
        let changed = obstruction(&mut map, 30, 27, 5);
        let field = compiler().full(&map).unwrap();
        let obstacles = Obstacles::from_map(&map);
        let out = e.step(&field, &obstacles, &changed).unwrap();
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].event, RouteEvent::Retained);
        assert_eq!(e.counts().behind_blocks, 1);
        assert!(e.take_job().is_none());
        // A block at x = 24–25 m, ahead: withdrawn, and the repair starts at the pose.
        let changed = obstruction(&mut map, 120, 27, 5);
        let field = compiler().full(&map).unwrap();
        let obstacles = Obstacles::from_map(&map);
        let out = e.step(&field, &obstacles, &changed).unwrap();
        assert_eq!(out[0].event, RouteEvent::Withdrawn);
        let job = e.take_job().unwrap();
        assert_eq!(
            job,
            Job::Repair {
                from: at(14.0).unwrap()
            }
        );
        let cancel = AtomicBool::new(false);
        let repaired = e
            .run_job(job, &field, &obstacles, &cancel)
            .unwrap()
            .unwrap();
        assert_eq!(repaired.event, RouteEvent::Repaired);
        let first = repaired.route.unwrap().samples[0];
        assert!((first.x_m - 14.0).abs() < 0.15 && (first.y_m - 6.0).abs() < 0.15);
    }

    #[test]
    fn without_a_pose_a_block_behind_the_start_area_withdraws_as_before() {
        let (mut map, mut e) = planned_on_long_map();
        // A pose that is lost again: the whole route is judged.
        assert!(e.on_pose(at(14.0)).is_empty());
        assert!(e.on_pose(None).is_empty());
        let changed = obstruction(&mut map, 30, 27, 5);
        let field = compiler().full(&map).unwrap();
        let out = e
            .step(&field, &Obstacles::from_map(&map), &changed)
            .unwrap();
        assert_eq!(out[0].event, RouteEvent::Withdrawn);
        // … and the repair starts at the goal's start pose.
        assert_eq!(
            e.take_job(),
            Some(Job::Repair {
                from: Pose {
                    x_m: 4.0,
                    y_m: 6.0,
                    psi_rad: 0.0
                }
            })
        );
    }

    #[test]
    fn off_route_replans_from_the_pose_and_arrival_is_published_once() {
        let (map, mut e) = planned_on_long_map();
        let field = compiler().full(&map).unwrap();
        let obstacles = Obstacles::from_map(&map);
        // 3 m to the side of the route: withdrawn, repair from the pose.
        let off = Pose {
            x_m: 10.0,
            y_m: 9.0,
            psi_rad: 0.0,
        };
        let out = e.on_pose(Some(off));
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].event, RouteEvent::Withdrawn);
        assert_eq!(e.counts().pose_replans, 1);
        let job = e.take_job().unwrap();
        assert_eq!(job, Job::Repair { from: off });
        let cancel = AtomicBool::new(false);
        let repaired = e
            .run_job(job, &field, &obstacles, &cancel)
            .unwrap()
            .unwrap();
        assert_eq!(repaired.event, RouteEvent::Repaired);
        // On the new route: nothing.
        assert!(e.on_pose(Some(off)).is_empty());
        // Within 1 m of the goal (40, 6): arrived, once; the goal is over.
        let near = Pose {
            x_m: 39.3,
            y_m: 6.2,
            psi_rad: 0.0,
        };
        let out = e.on_pose(Some(near));
        assert_eq!(out.len(), 1);
        assert_eq!(
            (out[0].event, out[0].outcome),
            (RouteEvent::Arrived, RouteOutcome::Reached)
        );
        assert!(e.on_pose(Some(near)).is_empty());
        assert!(e.active_goal().is_none());
        assert!(e.step(&field, &obstacles, &[]).unwrap().is_empty());
    }

    #[test]
    fn a_cancelled_plan_publishes_nothing_and_stays_due() {
        let map = flat_map();
        let field = compiler().full(&map).unwrap();
        let obstacles = Obstacles::from_map(&map);
        let mut e = Engine::new(
            VehicleParams::default(),
            Policy::default(),
            PlannerParams::default(),
        );
        e.set_goal(&goal(1));
        assert!(e.step(&field, &obstacles, &[]).unwrap().is_empty());
        let job = e.take_job().unwrap();
        let cancel = AtomicBool::new(true);
        assert!(e
            .run_job(job, &field, &obstacles, &cancel)
            .unwrap()
            .is_none());
        // A new goal supersedes the old one; the old one's cancellation is published.
        assert!(supersedes(e.active_goal(), &goal(2)));
        let (old, cancelled) = e.set_goal(&goal(2)).unwrap();
        assert_eq!((old, cancelled.event), (1, RouteEvent::Failed));
        let out = drive(&mut e, &field, &obstacles, &[]);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].event, RouteEvent::Planned);
        // A cancel of another goal id changes nothing; a cancel of this one does.
        let other = GoalRequest {
            flags: ipc_types::goal_flags::CANCEL,
            ..goal(7)
        };
        assert!(!supersedes(e.active_goal(), &other));
        let mine = GoalRequest {
            flags: ipc_types::goal_flags::CANCEL,
            ..goal(2)
        };
        assert!(supersedes(e.active_goal(), &mine));
        let mut bad = goal(3);
        bad.start_x_m = f64::INFINITY;
        assert!(!supersedes(e.active_goal(), &bad));
    }

    #[test]
    fn bad_goals_are_ignored_and_cancel_clears() {
        let mut e = Engine::new(
            VehicleParams::default(),
            Policy::default(),
            PlannerParams::default(),
        );
        let mut g = goal(3);
        g.goal_x_m = f64::NAN;
        assert!(e.set_goal(&g).is_none());
        assert!(e.active_goal().is_none());
        e.set_goal(&goal(3));
        let cancel = GoalRequest {
            flags: ipc_types::goal_flags::CANCEL,
            ..goal(3)
        };
        let (id, em) = e.set_goal(&cancel).unwrap();
        assert_eq!((id, em.outcome), (3, RouteOutcome::Cancelled));
        assert!(e.active_goal().is_none());
    }
}
