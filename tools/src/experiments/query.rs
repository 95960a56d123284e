//! One planning query of a study: compile the query field of a map for one vehicle,
//! policy and method, plan from the start pose to the goal, assess the route, and
//! return a flat result row (plus the route's poses for the figures).

use super::maps::ScenarioMap;
use anyhow::Result;
use costd::{CompilerParams, Method, QueryField};
use offline::pipeline::{self, FieldSetup, PlanInputs, Planned};
use plannerd::Obstacles;
use plannerd::{Outcome, Planner, PlannerParams, Pose};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use terrain::{Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Everything one query needs besides the map.
#[derive(Debug, Clone)]
pub(super) struct QuerySpec {
    /// Unique id within the study (file name of its JSON).
    pub id: String,
    /// The study's key columns (family, variant, method, policy, settings…).
    pub keys: BTreeMap<String, String>,
    /// Method (Table I).
    pub method: Method,
    /// Policy (allowances and weights).
    pub policy: Policy,
    /// Vehicle.
    pub vehicle: VehicleParams,
    /// Compiler parameters (body cost).
    pub compiler: CompilerParams,
    /// Start pose.
    pub start: Pose,
    /// Goal position, m.
    pub goal_xy_m: (f64, f64),
    /// Wall-time budget per plan.
    pub budget: Duration,
}

impl QuerySpec {
    /// A query from `map`'s start pose to its goal with the default compiler
    /// parameters.
    pub(super) fn on_map(
        map: &ScenarioMap,
        id: String,
        keys: BTreeMap<String, String>,
        method: Method,
        policy: Policy,
        vehicle: VehicleParams,
        budget: Duration,
    ) -> Self {
        Self {
            id,
            keys,
            method,
            policy,
            vehicle,
            compiler: CompilerParams::default(),
            start: map.start(),
            goal_xy_m: map.goal(),
            budget,
        }
    }
}

/// The measured result of one query (one CSV row; the JSON file adds the route).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct PlanRow {
    /// Query id.
    pub id: String,
    /// Study key columns.
    #[serde(flatten)]
    pub keys: BTreeMap<String, String>,
    /// Planner outcome name.
    pub outcome: String,
    /// The route ends within the goal tolerance (assessment).
    pub reached: bool,
    /// Route length L, m (0 without a route).
    pub length_m: f64,
    /// T̄_known (None when no contact has an identified surface).
    pub t_known: Option<f64>,
    /// F̄ over observed support.
    pub f_bar: Option<f64>,
    /// Q_Θ (None when a nonzero-weight term is unavailable).
    pub q: Option<f64>,
    /// Surface coverage C_S.
    pub c_s: f64,
    /// Elevation coverage C_Z.
    pub c_z: f64,
    /// Ū.
    pub u_bar: f64,
    /// Ḡ (turning demand).
    pub g_bar: f64,
    /// Accumulated surface cost T̄_known · L, cost-metres.
    pub t_acc: Option<f64>,
    /// Accumulated attitude cost F̄ · L, cost-metres.
    pub f_acc: Option<f64>,
    /// Fine-checker violations (clearance, attitude, turning, chain breaks).
    pub violations: u32,
    /// Fine samples checked.
    pub fine_samples: u32,
    /// Distance of the route's first pose from the requested start, m.
    pub start_offset_m: Option<f64>,
    /// Distance of the route's last pose from the goal, m.
    pub goal_distance_m: Option<f64>,
    /// Coarse (D* Lite) expansions.
    pub grid_expansions: u64,
    /// Vehicle-state expansions.
    pub lattice_expansions: u64,
    /// Field compilation time, ms.
    pub field_ms: f64,
    /// Planning time, ms.
    pub plan_ms: f64,
}

/// A row plus the route's poses `(x_m, y_m, psi_rad)`, as stored per query.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct PlanRecord {
    /// The measured row.
    pub row: PlanRow,
    /// Route poses (empty without a route).
    pub route: Vec<[f64; 3]>,
}

/// Compiles the field of `spec` on `map`.
pub(super) fn compile(
    map: &TerrainMap,
    spec: &QuerySpec,
    cat: &SurfaceCatalogue,
) -> Result<QueryField> {
    let setup = FieldSetup {
        vehicle: &spec.vehicle,
        policy: &spec.policy,
        catalogue: cat,
        method: spec.method,
        params: spec.compiler,
    };
    Ok(setup.compile(map)?)
}

/// Planner parameters of a study query: the defaults (2 M coarse / 750 k lattice
/// expansions, 1 m goal tolerance) with the study's wall-time budget.
pub(super) fn planner_params(budget: Duration) -> PlannerParams {
    PlannerParams {
        time_budget: budget,
        ..PlannerParams::default()
    }
}

/// Assesses `route` with the planner's own primitives, vehicle, policy and checker
/// settings (the §7 metrics and the independent fine checker).
pub(super) fn assess_route(
    route: &plannerd::Route,
    map: &TerrainMap,
    field: &QueryField,
    obstacles: &Obstacles,
    planner: &Planner,
    cat: &SurfaceCatalogue,
    goal_xy_m: (f64, f64),
) -> Result<plannerd::Assessment> {
    let inputs = PlanInputs {
        map,
        field,
        obstacles,
        catalogue: cat,
    };
    Ok(pipeline::assess_route(route, inputs, planner, goal_xy_m)?)
}

/// Plans and assesses one query on `map` with an already compiled `field`.
pub(super) fn plan_on(
    map: &TerrainMap,
    field: &QueryField,
    obstacles: &Obstacles,
    spec: &QuerySpec,
    cat: &SurfaceCatalogue,
    field_ms: f64,
) -> Result<PlanRecord> {
    let inputs = PlanInputs {
        map,
        field,
        obstacles,
        catalogue: cat,
    };
    let Planned {
        result,
        assessment,
        plan_ms,
        ..
    } = pipeline::plan_and_assess(
        inputs,
        (&spec.vehicle, &spec.policy),
        planner_params(spec.budget),
        (spec.start, spec.goal_xy_m),
        None,
    )?;
    let mut row = PlanRow {
        id: spec.id.clone(),
        keys: spec.keys.clone(),
        outcome: result.outcome.as_str().to_string(),
        reached: false,
        length_m: 0.0,
        t_known: None,
        f_bar: None,
        q: None,
        c_s: 0.0,
        c_z: 0.0,
        u_bar: 0.0,
        g_bar: 0.0,
        t_acc: None,
        f_acc: None,
        violations: 0,
        fine_samples: 0,
        start_offset_m: None,
        goal_distance_m: None,
        grid_expansions: result.grid_expansions,
        lattice_expansions: result.lattice_expansions,
        field_ms,
        plan_ms,
    };
    let mut poses = Vec::new();
    if let (Some(route), Some(a)) = (&result.route, &assessment) {
        let m = &a.metrics;
        row.reached = m.reached && result.outcome == Outcome::Reached;
        row.length_m = m.length_m;
        row.t_known = m.t_known;
        row.f_bar = m.f_bar;
        row.q = m.q;
        row.c_s = m.c_s;
        row.c_z = m.c_z;
        row.u_bar = m.u_bar;
        row.g_bar = m.g_bar;
        row.t_acc = m.t_known.map(|t| t * m.length_m);
        row.f_acc = m.f_bar.map(|f| f * m.length_m);
        row.violations = a.violations.count();
        row.fine_samples = a.violations.samples;
        poses = route
            .samples
            .iter()
            .map(|s| [s.x_m, s.y_m, s.psi_rad])
            .collect();
        if let (Some(first), Some(last)) = (route.samples.first(), route.samples.last()) {
            row.start_offset_m =
                Some((first.x_m - spec.start.x_m).hypot(first.y_m - spec.start.y_m));
            row.goal_distance_m =
                Some((last.x_m - spec.goal_xy_m.0).hypot(last.y_m - spec.goal_xy_m.1));
        }
    }
    Ok(PlanRecord { row, route: poses })
}

/// Compiles, plans and assesses one query.
pub(super) fn run_query(
    map: &TerrainMap,
    obstacles: &Obstacles,
    spec: &QuerySpec,
    cat: &SurfaceCatalogue,
) -> Result<PlanRecord> {
    let t0 = Instant::now();
    let field = compile(map, spec, cat)?;
    let field_ms = t0.elapsed().as_secs_f64() * 1e3;
    plan_on(map, &field, obstacles, spec, cat, field_ms)
}

/// The records whose study keys have every `(key, value)` of `want`, by variant
/// (a stable sort: records of one variant keep their query order).
pub(super) fn select<'a>(records: &'a [PlanRecord], want: &[(&str, &str)]) -> Vec<&'a PlanRecord> {
    let mut v: Vec<&PlanRecord> = records
        .iter()
        .filter(|r| {
            want.iter()
                .all(|&(k, value)| r.row.keys.get(k).map(String::as_str) == Some(value))
        })
        .collect();
    v.sort_by_key(|r| {
        r.row
            .keys
            .get("variant")
            .and_then(|s| s.parse::<u32>().ok())
    });
    v
}

/// Runs planning queries `(map index, spec)` over `maps` with the shared runner and
/// writes every row to `DIR/results.csv`.
pub(super) fn run_plans(
    opts: &super::runner::RunOptions,
    label: &str,
    specs: &[(usize, QuerySpec)],
    maps: &[(&TerrainMap, &Obstacles)],
    cat: &SurfaceCatalogue,
) -> Result<super::runner::Ran<PlanRecord>> {
    let ran = super::runner::run_all(
        opts,
        label,
        specs,
        |(_, s)| s.id.clone(),
        |(mi, s)| {
            let (map, obstacles) = maps
                .get(*mi)
                .ok_or_else(|| anyhow::anyhow!("internal: no map {mi}"))?;
            run_query(map, obstacles, s, cat)
        },
    )?;
    let rows: Vec<&PlanRow> = ran.records.iter().map(|r| &r.row).collect();
    super::runner::write_csv(&opts.out.join("results.csv"), &rows)?;
    Ok(ran)
}

/// Runs the queries `specs_of(map index, map)` gives for each scenario map of `scen`,
/// in map order, with [`run_plans`]: the skeleton of the studies on scenario maps.
pub(super) fn run_on_maps(
    opts: &super::runner::RunOptions,
    label: &str,
    scen: &[ScenarioMap],
    cat: &SurfaceCatalogue,
    mut specs_of: impl FnMut(usize, &ScenarioMap) -> Result<Vec<QuerySpec>>,
) -> Result<super::runner::Ran<PlanRecord>> {
    let mut specs = Vec::new();
    for (mi, sm) in scen.iter().enumerate() {
        specs.extend(specs_of(mi, sm)?.into_iter().map(|s| (mi, s)));
    }
    let maps: Vec<_> = scen.iter().map(|s| (&s.map, &s.obstacles)).collect();
    run_plans(opts, label, &specs, &maps, cat)
}

/// A query's study key columns from `(column, value)` pairs.
pub(super) fn keys<const N: usize>(pairs: [(&str, String); N]) -> BTreeMap<String, String> {
    pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}
