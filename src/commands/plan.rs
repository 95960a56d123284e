//! `vctp plan`: plan on the final map of a recording and print a one-screen summary
//! (optionally the route and metrics as JSON).

use crate::commands::common::{final_map, load_catalogue, load_policy, load_vehicle};
use anyhow::{bail, Context, Result};
use clap::Args as ClapArgs;
use costd::{Compiler, Method};

use plannerd::assess::{assess, AssessInputs, Assessment};
use plannerd::check::Obstacles;
use plannerd::lattice::Direction;
use plannerd::{PlanResult, Planner, PlannerParams, Pose};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Arguments of `vctp plan`.
#[derive(ClapArgs)]
pub struct Args {
    /// The MCAP recording of map increments.
    #[arg(long)]
    pub map: PathBuf,
    /// Start pose `X,Y,PSI_DEG` (m, m, degrees); default: the recording's scenario.
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Goal `X,Y` (m); default: the recording's scenario.
    #[arg(long, allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Policy: a built-in name (A, B, D, E, F) or a path to a single-policy TOML.
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Method (Table IV).
    #[arg(long, default_value = "vctp")]
    pub method: Method,
    /// Vehicle TOML (default: the shipped Table III vehicle).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Surface catalogue TOML (default: the shipped catalogue).
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
    /// Wall-time budget, s.
    #[arg(long, default_value_t = 45.0, value_parser = ipc_types::bounds::duration_s(3600.0))]
    pub time_budget_s: f64,
    /// Write route, metrics and counters as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

fn parse_list(s: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--{what} `{s}`: expected {n} comma-separated numbers"))?;
    if v.len() != n || v.iter().any(|x| !x.is_finite()) {
        bail!("--{what} `{s}`: expected {n} finite comma-separated numbers");
    }
    for x in &v {
        ipc_types::bounds::coord_m(&format!("--{what}"), *x)?;
    }
    Ok(v)
}

#[derive(Serialize)]
struct JsonSample {
    x: f64,
    y: f64,
    psi_rad: f64,
    dir: i8,
    v_mps: f64,
    kappa: f64,
    s_m: f64,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct JsonMetrics {
    length_m: f64,
    T_known: Option<f64>,
    F_bar: Option<f64>,
    C_S: f64,
    C_Z: f64,
    U_bar: f64,
    G_bar: f64,
    Q: Option<f64>,
    gear_changes: u32,
    J: f64,
}

#[derive(Serialize)]
struct JsonExpansions {
    grid: u64,
    lattice: u64,
}

#[derive(Serialize)]
struct JsonPlan {
    outcome: &'static str,
    start: [f64; 3],
    goal: [f64; 2],
    samples: Vec<JsonSample>,
    metrics: Option<JsonMetrics>,
    expansions: JsonExpansions,
    plan_ms: f64,
    violations: u32,
}

/// Runs `vctp plan`.
pub fn run(args: Args) -> Result<()> {
    if let Some(out) = &args.json {
        let mut inputs = vec![args.map.as_path(), std::path::Path::new(&args.policy)];
        inputs.extend(args.vehicle.as_deref());
        inputs.extend(args.surfaces.as_deref());
        crate::commands::common::refuse_overwriting_inputs("--json", out, &inputs)?;
    }
    let policy = load_policy(&args.policy)?;
    let vehicle = load_vehicle(args.vehicle.as_deref())?;
    let catalogue = load_catalogue(args.surfaces.as_deref())?;
    let (map, info) = final_map(&args.map)?;
    let start = match (&args.start, &info) {
        (Some(s), _) => {
            let v = parse_list(s, 3, "start")?;
            Pose {
                x_m: v[0],
                y_m: v[1],
                psi_rad: ipc_types::bounds::heading_deg_to_rad("--start heading", v[2])?,
            }
        }
        (None, Some(i)) => Pose {
            x_m: i.start_x_m,
            y_m: i.start_y_m,
            psi_rad: ipc_types::bounds::normalize_angle_rad(i.start_psi_deg.to_radians()),
        },
        (None, None) => bail!(
            "{}: no scenario record; give --start X,Y,PSI_DEG",
            args.map.display()
        ),
    };
    let goal = match (&args.goal, &info) {
        (Some(s), _) => {
            let v = parse_list(s, 2, "goal")?;
            (v[0], v[1])
        }
        (None, Some(i)) => (i.goal_x_m, i.goal_y_m),
        (None, None) => bail!(
            "{}: no scenario record; give --goal X,Y",
            args.map.display()
        ),
    };
    // The budget covers the set-up (compiler, field, primitives) as well as the
    // search; the reported plan time includes the set-up.
    let budget = ipc_types::bounds::duration("--time-budget-s", args.time_budget_s)?;
    let setup_t0 = Instant::now();
    let res = f64::from(map.geometry().resolution_m);
    let compiler = Compiler::new(
        &vehicle,
        &policy,
        args.method,
        &catalogue,
        map.geometry().resolution_m,
    )?;
    let t0 = Instant::now();
    let field = compiler.full(&map)?;
    let field_ms = t0.elapsed().as_secs_f64() * 1e3;
    let obstacles = Obstacles::from_map(&map);
    let mut params = PlannerParams {
        time_budget: budget,
        ..PlannerParams::default()
    };
    let mut planner = Planner::new(vehicle, policy, params, res)?;
    let setup = setup_t0.elapsed();
    if setup >= budget {
        bail!(
            "set-up (field and motion primitives) took {:.1} s, more than --time-budget-s {}",
            setup.as_secs_f64(),
            args.time_budget_s
        );
    }
    params.time_budget = budget - setup;
    planner.set_time_budget(params.time_budget);
    let mut result = planner.plan(&field, &obstacles, start, goal, &AtomicBool::new(false))?;
    result.elapsed += setup;
    let assessment = result
        .route
        .as_ref()
        .map(|r| {
            assess(
                r,
                &AssessInputs {
                    map: &map,
                    field: &field,
                    obstacles: &obstacles,
                    prims: planner.primitive_set(),
                    vehicle: planner.vehicle(),
                    policy: planner.policy(),
                    catalogue: &catalogue,
                    goal_xy_m: goal,
                    goal_tolerance_m: params.goal_tolerance_m,
                    check_spacing_m: params.check_spacing_m,
                    check_angle_rad: params.check_angle_rad,
                },
            )
        })
        .transpose()?;
    print_summary(
        &args,
        &planner,
        &result,
        assessment.as_ref(),
        start,
        goal,
        field_ms,
    );
    if let Some(out) = &args.json {
        let j = to_json(&result, assessment.as_ref(), start, goal);
        let text = serde_json::to_string_pretty(&j)?;
        std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "n/a".to_string(), |v| format!("{v:.4}"))
}

fn print_summary(
    args: &Args,
    planner: &Planner,
    r: &PlanResult,
    a: Option<&Assessment>,
    start: Pose,
    goal: (f64, f64),
    field_ms: f64,
) {
    println!("map        {}", args.map.display());
    println!(
        "query      start ({:.2}, {:.2}, {:.1}°) → goal ({:.2}, {:.2}); policy {}, method {}",
        start.x_m,
        start.y_m,
        start.psi_rad.to_degrees(),
        goal.0,
        goal.1,
        planner.policy().name,
        args.method
    );
    println!("outcome    {}", r.outcome.as_str());
    println!(
        "work       {} grid + {} lattice expansions, {} rejected candidates; plan {:.1} ms (field {:.1} ms)",
        r.grid_expansions,
        r.lattice_expansions,
        r.rejected_candidates,
        r.elapsed.as_secs_f64() * 1e3,
        field_ms
    );
    if let (Some(route), Some(a)) = (&r.route, a) {
        let m = &a.metrics;
        println!(
            "route      L {:.2} m, J {:.2}, {} gear changes, {} samples",
            m.length_m,
            m.j,
            m.gear_changes,
            route.samples.len()
        );
        println!(
            "costs      F̄ {}  T̄_known {}  Ū {:.4}  Ḡ {:.4}  Q {}",
            opt(m.f_bar),
            opt(m.t_known),
            m.u_bar,
            m.g_bar,
            opt(m.q)
        );
        println!(
            "coverage   C_Z {:.3}  C_S {:.3}  (F bounds [{:.4}, {:.4}], T bounds [{:.4}, {:.4}])",
            m.c_z, m.c_s, m.f_bounds.0, m.f_bounds.1, m.t_bounds.0, m.t_bounds.1
        );
        let v = &a.violations;
        println!(
            "checker    {} fine samples: {} clearance, {} attitude, {} turning, {} inadmissible, {} discontinuity violations",
            v.samples, v.clearance, v.attitude, v.turning, v.inadmissible, v.discontinuities
        );
    } else {
        println!("route      none");
    }
}

fn to_json(r: &PlanResult, a: Option<&Assessment>, start: Pose, goal: (f64, f64)) -> JsonPlan {
    let samples = r
        .route
        .as_ref()
        .map(|route| {
            route
                .samples
                .iter()
                .map(|s| JsonSample {
                    x: s.x_m,
                    y: s.y_m,
                    psi_rad: s.psi_rad,
                    dir: if s.dir == Direction::Forward { 1 } else { -1 },
                    v_mps: s.v_mps,
                    kappa: s.kappa,
                    s_m: s.s_m,
                })
                .collect()
        })
        .unwrap_or_default();
    JsonPlan {
        outcome: r.outcome.as_str(),
        start: [start.x_m, start.y_m, start.psi_rad],
        goal: [goal.0, goal.1],
        samples,
        metrics: a.map(|a| {
            let m = &a.metrics;
            JsonMetrics {
                length_m: m.length_m,
                T_known: m.t_known,
                F_bar: m.f_bar,
                C_S: m.c_s,
                C_Z: m.c_z,
                U_bar: m.u_bar,
                G_bar: m.g_bar,
                Q: m.q,
                gear_changes: m.gear_changes,
                J: m.j,
            }
        }),
        expansions: JsonExpansions {
            grid: r.grid_expansions,
            lattice: r.lattice_expansions,
        },
        plan_ms: r.elapsed.as_secs_f64() * 1e3,
        violations: a.map_or(0, |a| a.violations.count()),
    }
}
