//! The planning side of the daemon: holds the goal and the [`Planner`], and turns
//! each field change into the route events of SPEC §6 (planned / retained /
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
    /// A withdrawal was emitted; [`Engine::repair_due`] runs the repair after it
    /// has been published.
    repair_pending: bool,
}

/// Maps the planner's outcome to the wire code.
pub fn wire_outcome(o: Outcome) -> RouteOutcome {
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
            repair_pending: false,
        }
    }

    /// Assesses a route (SPEC §7) on the current field and map, with the independent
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
            &crate::assess::AssessInputs {
                map,
                field,
                obstacles,
                prims: planner.primitive_set(),
                vehicle: planner.vehicle(),
                policy: planner.policy(),
                catalogue,
                goal_xy_m: goal.goal_xy_m,
                goal_tolerance_m: self.params.goal_tolerance_m,
                check_spacing_m: self.params.check_spacing_m,
                check_angle_rad: self.params.check_angle_rad,
            },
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

    /// Whether a goal is held.
    pub fn has_goal(&self) -> bool {
        self.goal.is_some()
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
                if let Some(p) = self.planner.as_mut() {
                    p.clear_route();
                }
                return Some(cancelled(g.goal_id));
            }
            return None;
        }
        let finite = [
            g.start_x_m,
            g.start_y_m,
            g.start_psi_rad,
            g.goal_x_m,
            g.goal_y_m,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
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
        previous.filter(|&p| p != g.goal_id).map(cancelled)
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
    /// after a `Withdrawn`, publish it and then call [`Engine::repair_due`].
    pub fn step(
        &mut self,
        field: &QueryField,
        obstacles: &Obstacles,
        changed: &[u32],
    ) -> Result<Vec<Emission>, PlanError> {
        let Some(goal) = self.goal else {
            // Keep the D* Lite graph current even without a goal.
            if let Some(p) = self.planner.as_mut() {
                p.on_field_update(field, obstacles, changed)?;
            }
            return Ok(Vec::new());
        };
        if self.plan_due {
            self.plan_due = false;
            let cancel = AtomicBool::new(false);
            let planner = self.planner_for(field)?;
            // Bring an existing graph up to date before planning on it.
            planner.on_field_update(field, obstacles, changed)?;
            let r = planner.plan(field, obstacles, goal.start, goal.goal_xy_m, &cancel)?;
            let ok = r.outcome == Outcome::Reached || r.outcome == Outcome::Partial;
            self.stranded = !ok;
            let event = if ok {
                RouteEvent::Planned
            } else {
                RouteEvent::Failed
            };
            return Ok(vec![from_result(event, r)]);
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
                self.repair_pending = true;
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
                    Ok(vec![self.repair(field, obstacles, goal)?])
                } else {
                    Ok(Vec::new())
                }
            }
        }
    }

    /// After a withdrawal has been published: the repair (replan from the current
    /// pose with the updated D* Lite graph). `None` when no repair is pending.
    pub fn repair_due(
        &mut self,
        field: &QueryField,
        obstacles: &Obstacles,
    ) -> Result<Option<Emission>, PlanError> {
        if !std::mem::take(&mut self.repair_pending) {
            return Ok(None);
        }
        let Some(goal) = self.goal else {
            return Ok(None);
        };
        self.repair(field, obstacles, goal).map(Some)
    }

    fn repair(
        &mut self,
        field: &QueryField,
        obstacles: &Obstacles,
        goal: Goal,
    ) -> Result<Emission, PlanError> {
        let cancel = AtomicBool::new(false);
        let planner = self.planner_for(field)?;
        match planner.repair(field, obstacles, goal.start, &cancel)? {
            Some(r) if r.outcome == Outcome::Reached => {
                self.stranded = false;
                Ok(from_result(RouteEvent::Repaired, r))
            }
            Some(r) => {
                self.stranded = true;
                let mut e = from_result(RouteEvent::NoContinuation, r);
                e.route = None;
                Ok(e)
            }
            None => {
                self.stranded = true;
                Ok(Emission {
                    event: RouteEvent::NoContinuation,
                    outcome: RouteOutcome::Cancelled,
                    route: None,
                    plan_ns: 0,
                    expansions_grid: 0,
                    expansions_lattice: 0,
                })
            }
        }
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
        assert!(e
            .step(&field, &Obstacles::from_map(&map), &[])
            .unwrap()
            .is_empty());
        assert!(e.set_goal(&goal(1)).is_none());
        let out = e.step(&field, &Obstacles::from_map(&map), &[]).unwrap();
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].event, RouteEvent::Planned);
        assert_eq!(out[0].outcome, RouteOutcome::Reached);
        // No change: retained.
        let out = e.step(&field, &Obstacles::from_map(&map), &[]).unwrap();
        assert_eq!(out[0].event, RouteEvent::Retained);
        assert!(e
            .repair_due(&field, &Obstacles::from_map(&map))
            .unwrap()
            .is_none());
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
        let repaired = e.repair_due(&field, &obstacles).unwrap().unwrap();
        assert_eq!(repaired.event, RouteEvent::Repaired);
        assert!(repaired.route.is_some());
        // A new goal id cancels the old one.
        let (old, cancelled) = e.set_goal(&goal(2)).unwrap();
        assert_eq!((old, cancelled.outcome), (1, RouteOutcome::Cancelled));
        assert_eq!(e.goal_id(), 2);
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
        assert!(!e.has_goal());
        e.set_goal(&goal(3));
        let cancel = GoalRequest {
            flags: ipc_types::goal_flags::CANCEL,
            ..goal(3)
        };
        let (id, em) = e.set_goal(&cancel).unwrap();
        assert_eq!((id, em.outcome), (3, RouteOutcome::Cancelled));
        assert!(!e.has_goal());
    }
}
