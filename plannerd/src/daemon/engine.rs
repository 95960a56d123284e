//! The planning side of the daemon: holds the goal and the [`Planner`], and turns
//! each field change into the route events of docs/design.md §6 (planned / retained /
//! withdrawn → repaired or no continuation).

use crate::check::Obstacles;
use crate::outcome::Outcome;
use crate::planner::{PlanResult, Planner, Pose, RetainDecision};
use crate::{PlanError, PlannerParams, Route};
use costd::QueryField;
use ipc_types::{GoalRequest, RouteEvent, RouteOutcome};
use mapper::{Policy, VehicleParams};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// One message to publish on `vctp/plan/routes`.
#[derive(Debug, Clone)]
pub struct Emission {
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
    /// A repair (replan from the current pose) after a withdrawal or while stranded.
    Repair,
}

/// Goal + planner + the retained route's state.
#[derive(Debug)]
pub struct Engine {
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
    }
}

impl Engine {
    /// An engine without goal.
    pub fn new(vehicle: VehicleParams, policy: Policy, params: PlannerParams) -> Self {
        Self {
            vehicle,
            policy,
            params,
            planner: None,
            goal: None,
            plan_due: false,
            stranded: false,
            job: None,
        }
    }

    /// Assesses a route (docs/design.md §7) on the current field and map, with the independent
    /// fine checker. `None` before the planner exists or when the grids differ.
    pub fn assess(
        &self,
        route: &Route,
        field: &QueryField,
        map: &mapper::TerrainMap,
        obstacles: &Obstacles,
        catalogue: &mapper::SurfaceCatalogue,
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
    pub fn goal_id(&self) -> u64 {
        self.goal.map_or(0, |g| g.id)
    }

    /// Takes a goal request. Returns a `Cancelled` emission for the goal it
    /// supersedes or cancels (if one was active).
    pub fn set_goal(&mut self, g: &GoalRequest) -> Option<(u64, Emission)> {
        let previous = self.goal.map(|p| p.id);
        let cancelled = |id: u64| {
            (
                id,
                Emission {
                    event: RouteEvent::Failed,
                    outcome: RouteOutcome::Cancelled,
                    route: None,
                    plan_ns: 0,
                    expansions_grid: 0,
                    expansions_lattice: 0,
                },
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
    pub fn reset(&mut self) {
        self.planner = None;
        if self.goal.is_some() {
            self.plan_due = true;
        }
    }

    fn planner_for(&mut self, field: &QueryField) -> Result<&mut Planner, PlanError> {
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
    pub fn step(
        &mut self,
        field: &QueryField,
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
        let planner = self.planner_for(field)?;
        let decision = planner.on_field_update(field, obstacles, changed)?;
        let check_ns = ns(t0.elapsed());
        match decision {
            RetainDecision::Retain => {
                let route = planner.route().cloned();
                Ok(vec![Emission {
                    event: RouteEvent::Retained,
                    outcome: RouteOutcome::Reached,
                    route,
                    plan_ns: check_ns,
                    expansions_grid: 0,
                    expansions_lattice: 0,
                }])
            }
            RetainDecision::Withdraw => {
                // The withdrawal is out before the repair starts (docs/design.md §6).
                self.job = Some(Job::Repair);
                Ok(vec![Emission {
                    event: RouteEvent::Withdrawn,
                    outcome: RouteOutcome::NoRoute,
                    route: None,
                    plan_ns: check_ns,
                    expansions_grid: 0,
                    expansions_lattice: 0,
                }])
            }
            RetainDecision::Idle => {
                if self.stranded {
                    self.job = Some(Job::Repair);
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
    pub(crate) fn run_job(
        &mut self,
        job: Job,
        field: &QueryField,
        obstacles: &Obstacles,
        cancel: &AtomicBool,
    ) -> Result<Option<Emission>, PlanError> {
        let Some(goal) = self.goal else {
            return Ok(None);
        };
        // `plan_ns` covers everything this run does before publishing: a first
        // goal's planner set-up (primitives), the graph update and the search.
        let started = Instant::now();
        let planner = self.planner_for(field)?;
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
            Job::Repair => match planner.repair(field, obstacles, goal.start, cancel)? {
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
                    Emission {
                        event: RouteEvent::NoContinuation,
                        outcome: RouteOutcome::Cancelled,
                        route: None,
                        plan_ns: 0,
                        expansions_grid: 0,
                        expansions_lattice: 0,
                    }
                }
            },
        };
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
    use mapper::{GridGeometry, MapParams, SurfaceCatalogue, TerrainMap};

    fn flat_map() -> TerrainMap {
        let g = GridGeometry::new(0.0, 0.0, 0.2, 120, 60).unwrap();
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
        let block = MapCell {
            z_support_m: 0.0,
            z_upper_m: 1.5,
            confidence: 1.0,
            surface: 1,
            flags: cell_flags::GEOMETRY_OBSERVED
                | cell_flags::SURFACE_OBSERVED
                | cell_flags::OBSTRUCTION,
            reserved: 0,
        };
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
        assert_eq!(job, Job::Repair);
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
