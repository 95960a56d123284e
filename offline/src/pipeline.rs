//! The offline pipeline, once: compile a map's query field, plan from a start pose
//! to a goal, assess the route (docs/design.md §4, §6, §7) — in one process, no IPC.
//! `vctp plan`, the experiments, the benchmarks, `vctp stress --check-final` and the
//! cross-process tests' offline reference all go through it, so what the daemons
//! are compared with is computed one way.
//!
//! The steps stay separate ([`FieldSetup::compile`], [`plan_and_assess`]) because
//! callers time them apart and share pieces between queries (the experiments keep
//! one [`Obstacles`] per map); [`plan_offline`] chains them.

use costd::{Compiler, CompilerParams, CostError, Method, QueryField};
use plannerd::CostView;
use plannerd::Obstacles;
use plannerd::{assess, AssessInputs, Assessment};
use plannerd::{AssessError, PlanError, PlanResult, Planner, PlannerParams, Pose, Route};
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use terrain::{Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Why the offline pipeline failed (each step's own error, shown unchanged).
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// Building the compiler or compiling the field.
    #[error(transparent)]
    Cost(#[from] CostError),
    /// Building the planner or planning.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// Assessing the planned route.
    #[error(transparent)]
    Assess(#[from] AssessError),
}

/// What the field of a query is compiled for: vehicle, policy, catalogue, method
/// (Table I) and the compiler's parameters.
#[derive(Debug, Clone, Copy)]
pub struct FieldSetup<'a> {
    /// The vehicle.
    pub vehicle: &'a VehicleParams,
    /// The policy (allowances and weights).
    pub policy: &'a Policy,
    /// The surface catalogue.
    pub catalogue: &'a SurfaceCatalogue,
    /// The method.
    pub method: Method,
    /// Compiler parameters (body cost).
    pub params: CompilerParams,
}

impl<'a> FieldSetup<'a> {
    /// The default compiler parameters for `method`.
    pub fn new(
        vehicle: &'a VehicleParams,
        policy: &'a Policy,
        catalogue: &'a SurfaceCatalogue,
        method: Method,
    ) -> Self {
        Self {
            vehicle,
            policy,
            catalogue,
            method,
            params: CompilerParams::default(),
        }
    }

    /// The compiler of this set-up at `map`'s resolution (kept by callers that
    /// update the field selectively afterwards).
    pub fn compiler(&self, map: &TerrainMap) -> Result<Compiler, CostError> {
        Compiler::with_params(
            self.vehicle,
            self.policy,
            self.method,
            self.catalogue,
            map.geometry().resolution_m,
            self.params,
        )
    }

    /// The full query field of `map`.
    pub fn compile(&self, map: &TerrainMap) -> Result<QueryField, CostError> {
        self.compiler(map)?.full(map)
    }
}

/// What a plan reads: the map, its field and obstruction layer, the catalogue (for
/// the assessment).
pub struct PlanInputs<'a, F: ?Sized = QueryField> {
    /// The map.
    pub map: &'a TerrainMap,
    /// Its query field (costd's, or plannerd's compact form of it).
    pub field: &'a F,
    /// Its obstruction layer (`Obstacles::from_map`).
    pub obstacles: &'a Obstacles,
    /// The surface catalogue.
    pub catalogue: &'a SurfaceCatalogue,
}

impl<F: ?Sized> Clone for PlanInputs<'_, F> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<F: ?Sized> Copy for PlanInputs<'_, F> {}

/// A planned and assessed query.
pub struct Planned {
    /// The planner after the plan (its primitives, vehicle, policy, parameters).
    pub planner: Planner,
    /// The plan.
    pub result: PlanResult,
    /// The route's assessment (`None` without a route).
    pub assessment: Option<Assessment>,
    /// Wall time of the search alone (`Planner::plan`), ms.
    pub plan_ms: f64,
}

/// Assesses `route` with `planner`'s own primitives, vehicle, policy and checker
/// settings (the §7 metrics and the independent fine checker).
pub fn assess_route<F: CostView + ?Sized>(
    route: &Route,
    inputs: PlanInputs<'_, F>,
    planner: &Planner,
    goal_xy_m: (f64, f64),
) -> Result<Assessment, AssessError> {
    assess(
        route,
        &AssessInputs::for_planner(
            planner,
            planner.params(),
            inputs.map,
            inputs.field,
            inputs.obstacles,
            inputs.catalogue,
            goal_xy_m,
        ),
    )
}

/// Plans from `start` to `goal_xy_m` with a fresh planner for `vehicle` and `policy`,
/// then assesses the route with the planner's own primitives and checker settings.
///
/// With `setup_since`, the wall-time budget of `params` also covers the set-up from
/// that instant (e.g. the field's compilation) to the end of the planner's
/// construction: the search gets what is left, and the set-up is added to the
/// result's `elapsed` (`vctp plan`).
pub fn plan_and_assess<F: CostView + ?Sized>(
    inputs: PlanInputs<'_, F>,
    (vehicle, policy): (&VehicleParams, &Policy),
    params: PlannerParams,
    (start, goal_xy_m): (Pose, (f64, f64)),
    setup_since: Option<Instant>,
) -> Result<Planned, PipelineError> {
    let res = f64::from(inputs.map.geometry().resolution_m);
    let mut planner = Planner::new(vehicle.clone(), policy.clone(), params, res)?;
    let setup = setup_since.map(|t0| {
        let setup = t0.elapsed();
        planner.set_time_budget(params.time_budget.saturating_sub(setup));
        setup
    });
    let t0 = Instant::now();
    let mut result = planner.plan(
        inputs.field,
        inputs.obstacles,
        start,
        goal_xy_m,
        &AtomicBool::new(false),
    )?;
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    if let Some(setup) = setup {
        result.elapsed += setup;
    }
    let assessment = result
        .route
        .as_ref()
        .map(|route| assess_route(route, inputs, &planner, goal_xy_m))
        .transpose()?;
    Ok(Planned {
        planner,
        result,
        assessment,
        plan_ms,
    })
}

/// The whole offline pipeline on `map`: its field, its obstruction layer and the
/// assessed plan.
pub struct Offline {
    /// The full query field.
    pub field: QueryField,
    /// The obstruction layer.
    pub obstacles: Obstacles,
    /// The plan and its assessment.
    pub planned: Planned,
}

/// Compiles `map`'s field for `setup`, then plans and assesses from `start` to
/// `goal_xy_m` with `params`.
pub fn plan_offline(
    map: &TerrainMap,
    setup: &FieldSetup<'_>,
    params: PlannerParams,
    endpoints: (Pose, (f64, f64)),
) -> Result<Offline, PipelineError> {
    let field = setup.compile(map)?;
    let obstacles = Obstacles::from_map(map);
    let planned = plan_and_assess(
        PlanInputs {
            map,
            field: &field,
            obstacles: &obstacles,
            catalogue: setup.catalogue,
        },
        (setup.vehicle, setup.policy),
        params,
        endpoints,
        None,
    )?;
    Ok(Offline {
        field,
        obstacles,
        planned,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain::scenario::{self, Family};

    #[test]
    fn the_scenario_plan_reaches_its_goal_and_is_assessed() {
        let s = scenario::generate(Family::SurfaceAvoidance, 0).unwrap();
        let map = terrain::recording::validate(&terrain::Recording {
            increments: s.increments,
            scenario: None,
        })
        .unwrap();
        let (vehicle, policy) = (VehicleParams::default(), Policy::builtin("A").unwrap());
        let catalogue = SurfaceCatalogue::builtin();
        let setup = FieldSetup::new(&vehicle, &policy, &catalogue, Method::Vctp);
        let start = Pose {
            x_m: s.info.start_x_m,
            y_m: s.info.start_y_m,
            psi_rad: s.info.start_psi_deg.to_radians(),
        };
        let goal = (s.info.goal_x_m, s.info.goal_y_m);
        let off = plan_offline(&map, &setup, PlannerParams::default(), (start, goal)).unwrap();
        assert!(off.field.bit_equal(&setup.compile(&map).unwrap()));
        assert_eq!(off.planned.result.outcome, plannerd::Outcome::Reached);
        let a = off.planned.assessment.unwrap();
        assert!(a.metrics.reached);
        assert_eq!(a.violations.count(), 0);
    }
}
