//! `vctp plan`: plan on the final map of a recording and print a one-screen summary
//! (optionally the route and metrics as JSON). The exit code says how planning
//! ended (see [`EXIT_CODES`]); an inadmissible start is explained in words with the
//! nearest admissible start poses.

use anyhow::{bail, Context, Result};
use clap::Args as ClapArgs;
use costd::{BodyCostParams, Compiler, CompilerParams, Method};
use offline::common::final_map;
use offline::pipeline::{self, FieldSetup, PlanInputs, Planned};
use offline::plan_field::{self, PlanField};
use plannerd::AttitudeLimits;
use plannerd::Outcome;
use plannerd::{diagnose_start, StartDiagnosis};
use plannerd::{judge_support, EvidencePolicy, SupportEvidence};
use std::process::ExitCode;

use plannerd::Assessment;
use plannerd::Direction;
use plannerd::Obstacles;
use plannerd::{PlanResult, Planner, PlannerParams, Pose};
use serde::Serialize;
use stage::{ConfigArgs, Configs};
use std::path::PathBuf;
use std::time::Instant;

/// Exit codes of `vctp plan` (also in its `--help` and the README).
pub const EXIT_CODES: &str = "Exit codes: 0 reached (exactly or within --goal-tolerance); \
1 internal error while planning or writing output; 2 usage or input error (bad \
arguments, unreadable map or configuration); 3 no route: no_route, \
start_inadmissible, goal_outside_map; 4 incomplete: partial, budget_exhausted, \
unverified (the goal was reached, but the support under the vehicle was fitted on \
less than --min-support-checked of the route); 5 cancelled.";

/// Radius searched for the nearest admissible start pose, m.
const NEAREST_START_RADIUS_M: f64 = 5.0;
/// Lattice expansions of the search that checks a suggested start leads somewhere:
/// a start boxed in by obstructions ends `no_route` well within it, one in the open
/// spends it (or reaches the goal).
const PROBE_EXPANSIONS: u64 = 400;

/// Arguments of `vctp plan`.
#[derive(ClapArgs)]
#[command(after_help = EXIT_CODES)]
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
    /// `--policy`, `--vehicle` and `--surfaces`.
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Method (paper Table I): baseline, no-surface, slope-magnitude,
    /// heading-average, center-cell, center-surface, body-center, body-contacts,
    /// vctp.
    #[arg(long, default_value = "vctp")]
    pub method: Method,
    /// Body-cost weight of the body-center / body-contacts methods (≥ 0; the paper
    /// sweeps 1, 4, 16). Default 1.
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(0.0, 1e6, ""))]
    pub body_weight: Option<f64>,
    /// Lateral priority of the body-center / body-contacts methods (> 0; the paper
    /// sweeps 1, 2, 4). Default 1.
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(1e-6, 1e6, ""))]
    pub lateral_priority: Option<f64>,
    /// `--goal-tolerance`, `--time-budget-s`, `--max-expansions`,
    /// `--max-grid-expansions` (as plannerd's).
    #[command(flatten)]
    pub limits: plannerd::cli::LimitArgs,
    /// Smallest share of a reached route whose attitude was checked (support
    /// fitted on observed or inferred cells) for it to count as verified; below it
    /// the outcome is `unverified` (exit code 4). docs/design.md §7.
    #[arg(long, default_value_t = EvidencePolicy::default().min_support_checked, value_parser = ipc_types::bounds::bounded_f64(0.0, 1.0, ""))]
    pub min_support_checked: f64,
    /// Write route, metrics and counters as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw the route over the surface map (start circle, goal star, footprints) as
    /// a PNG to this file.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// With `--png`: draw the whole map (default: the route, start and goal plus
    /// 10 m).
    #[arg(long)]
    pub full_map: bool,
}

pub(crate) fn parse_list(s: &str, n: usize, what: &str) -> Result<Vec<f64>> {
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
struct JsonExpansions {
    grid: u64,
    lattice: u64,
}

#[derive(Serialize)]
struct JsonStartDiagnosis {
    reasons: Vec<String>,
    unknown_support: bool,
    /// Nearest admissible start pose at the requested heading bin: [x, y, psi_rad].
    nearest_same_heading: Option<[f64; 3]>,
    /// Nearest admissible start pose at any heading bin: [x, y, psi_rad].
    nearest_any_heading: Option<[f64; 3]>,
}

#[derive(Serialize)]
struct JsonPlan {
    /// The planner's outcome, or `unverified` for a reach on too little support
    /// evidence.
    outcome: &'static str,
    /// The planner's own outcome (differs from `outcome` only for `unverified`).
    planner_outcome: &'static str,
    /// The support-evidence verdict of a reached route.
    evidence: Option<SupportEvidence>,
    exit_code: u8,
    start: [f64; 3],
    goal: [f64; 2],
    goal_tolerance_m: f64,
    /// Distance from the requested start to the route's first sample, m.
    start_offset_m: Option<f64>,
    /// Distance from the route's last sample to the goal, m.
    goal_distance_m: Option<f64>,
    start_diagnosis: Option<JsonStartDiagnosis>,
    /// Where and why a search ended short of the goal (`partial`, `no_route`,
    /// `budget_exhausted`).
    explanation: Option<plannerd::Explanation>,
    samples: Vec<JsonSample>,
    /// The assessment metrics as `plannerd::Metrics` serialises them.
    metrics: Option<plannerd::Metrics>,
    expansions: JsonExpansions,
    plan_ms: f64,
    violations: u32,
}

/// The outcome shown for a reached route on too little support evidence.
const UNVERIFIED: &str = "unverified";
/// Its exit code: incomplete, like `partial` (see [`EXIT_CODES`]).
const UNVERIFIED_EXIT_CODE: u8 = 4;

/// The exit code of an outcome (see [`EXIT_CODES`]).
pub fn exit_code(o: Outcome) -> u8 {
    match o {
        Outcome::Reached => 0,
        Outcome::NoRoute | Outcome::StartInadmissible | Outcome::GoalOutsideMap => 3,
        Outcome::Partial | Outcome::BudgetExhausted => 4,
        Outcome::Cancelled => 5,
    }
}

/// Runs `vctp plan`, returning its exit code (errors are printed here).
pub fn main(args: Args) -> ExitCode {
    let prepared = match prepare(&args) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    match run(&args, prepared) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Everything read and validated before planning.
struct Prepared {
    configs: Configs,
    map: terrain::TerrainMap,
    start: Pose,
    goal: (f64, f64),
    compiler: Compiler,
}

fn prepare(args: &Args) -> Result<Prepared> {
    let mut inputs = vec![args.map.as_path()];
    inputs.extend(args.config.input_paths());
    for (flag, out) in [("--json", &args.json), ("--png", &args.png)] {
        if let Some(out) = out {
            offline::common::refuse_overwriting_inputs(flag, out, &inputs)?;
        }
    }
    let configs = args.config.load()?;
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
    args.limits.apply(PlannerParams::default())?;
    if (args.body_weight.is_some() || args.lateral_priority.is_some()) && !args.method.body_cost() {
        bail!(
            "--body-weight and --lateral-priority apply to the body-center and body-contacts \
             methods only, not to --method {}",
            args.method
        );
    }
    let defaults = BodyCostParams::default();
    let body = BodyCostParams {
        weight: args.body_weight.unwrap_or(defaults.weight),
        lateral_priority: args.lateral_priority.unwrap_or(defaults.lateral_priority),
        ..defaults
    };
    body.validate()
        .context("--body-weight must be finite and >= 0, --lateral-priority finite and > 0")?;
    let compiler = FieldSetup {
        vehicle: &configs.vehicle,
        policy: &configs.policy,
        catalogue: &configs.catalogue,
        method: args.method,
        params: CompilerParams {
            body,
            ..CompilerParams::default()
        },
    }
    .compiler(&map)?;
    Ok(Prepared {
        configs,
        map,
        start,
        goal,
        compiler,
    })
}

fn run(args: &Args, p: Prepared) -> Result<u8> {
    let Prepared {
        configs: Configs {
            policy,
            vehicle,
            catalogue,
        },
        map,
        start,
        goal,
        compiler,
    } = p;
    // The budget covers the set-up (field, primitives) as well as the search; the
    // reported plan time includes the set-up.
    let params = args.limits.apply(PlannerParams::default())?;
    let t0 = Instant::now();
    let limits = AttitudeLimits::of(&policy);
    let obstacles = Obstacles::from_map(&map);
    // Full for maps up to 256 MiB of field; a larger map is compiled compactly, first
    // only in a corridor around the start–goal line, then whole if the plan there
    // does not reach (offline::plan_field).
    let mut corridor = PlanField::too_large_for_full(&map)
        .then(|| plan_field::Corridor::around((start.x_m, start.y_m), goal));
    let (field, field_ms, planned) = loop {
        let field = PlanField::compile(&compiler, &map, limits, corridor)?;
        let field_ms = t0.elapsed().as_secs_f64() * 1e3;
        // A set-up that used the whole budget leaves none for the search, which
        // then ends budget_exhausted.
        let planned = pipeline::plan_and_assess(
            PlanInputs {
                map: &map,
                field: &field,
                obstacles: &obstacles,
                catalogue: &catalogue,
            },
            (&vehicle, &policy),
            params,
            (start, goal),
            Some(t0),
        )?;
        match corridor.take() {
            Some(c) if planned.result.outcome != Outcome::Reached => {
                eprintln!(
                    "field      the corridor {:.0} m either side of the start–goal line gave {}: \
                     planning on the whole map",
                    c.half_width_m,
                    planned.result.outcome.as_str()
                );
            }
            used => {
                if let Some(c) = used {
                    let g = map.geometry();
                    println!(
                        "field      compact, compiled in a corridor {:.0} m either side of the start–goal line ({:.0} % of the cells)",
                        c.half_width_m,
                        100.0 * c.cells(g) as f64 / g.len() as f64
                    );
                }
                break (field, field_ms, planned);
            }
        }
    };
    let Planned {
        planner,
        result,
        assessment,
        ..
    } = planned;
    let diagnosis = if result.outcome == Outcome::StartInadmissible {
        // A suggestion must lead somewhere: a short search from it towards the goal
        // leaves it (it does not end no_route, boxed in, within PROBE_EXPANSIONS).
        let mut probe = plannerd::Planner::new(
            planner.vehicle().clone(),
            planner.policy().clone(),
            PlannerParams {
                lattice_expansions: PROBE_EXPANSIONS,
                time_budget: std::time::Duration::from_secs(2),
                ..*planner.params()
            },
            f64::from(map.geometry().resolution_m),
        )?;
        let never = std::sync::atomic::AtomicBool::new(false);
        let mut leads = |pose: plannerd::Pose| {
            probe
                .plan(&field, &obstacles, pose, goal, &never)
                .is_ok_and(|r| !matches!(r.outcome, Outcome::NoRoute | Outcome::StartInadmissible))
        };
        let full = field.full(&compiler, &map)?;
        Some(diagnose_start(
            &full,
            start,
            planner.vehicle(),
            planner.policy(),
            NEAREST_START_RADIUS_M,
            &mut leads,
        ))
    } else {
        None
    };
    let explanation = matches!(
        result.outcome,
        Outcome::Partial | Outcome::NoRoute | Outcome::BudgetExhausted
    )
    .then(|| {
        plannerd::explain(
            &field,
            start,
            goal,
            planner.params().goal_tolerance_m,
            planner.params().reverse_multiplier,
            planner.vehicle().turning_radius_m,
        )
    });
    let evidence = match (&assessment, result.outcome) {
        (Some(a), Outcome::Reached) => Some(judge_support(
            a.metrics.support_checked,
            a.metrics.inferred_share,
            a.metrics.c_z,
            &EvidencePolicy {
                min_support_checked: args.min_support_checked,
            },
        )),
        _ => None,
    };
    let verified = evidence.as_ref().is_none_or(SupportEvidence::is_sufficient);
    let shown = if verified {
        result.outcome.as_str()
    } else {
        UNVERIFIED
    };
    print_summary(
        args,
        &planner,
        &result,
        assessment.as_ref(),
        (start, goal),
        field_ms,
        shown,
    );
    if let Some(e) = &evidence {
        println!("evidence   {}", e.explain());
    }
    if let Some(d) = &diagnosis {
        print_diagnosis(d);
    }
    if let Some(x) = &explanation {
        let mut lines = x
            .lines(result.outcome != Outcome::BudgetExhausted)
            .into_iter();
        if let Some(first) = lines.next() {
            println!("why        {first}");
        }
        for l in lines {
            println!("{l}");
        }
    }
    let code = if verified {
        exit_code(result.outcome)
    } else {
        UNVERIFIED_EXIT_CODE
    };
    if let Some(out) = &args.json {
        let mut j = to_json(
            &result,
            assessment.as_ref(),
            diagnosis.as_ref(),
            start,
            goal,
            args.limits.goal_tolerance,
            code,
        );
        j.outcome = shown;
        j.evidence = evidence;
        j.explanation = explanation;
        let text = serde_json::to_string_pretty(&j)?;
        std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(out) = &args.png {
        let title = format!(
            "{} — {}, policy {}",
            args.map.display(),
            args.method,
            planner.policy().name
        );
        crate::plot::draw_plan(
            out,
            &map,
            result.route.as_ref(),
            (&title, args.method.name()),
            start,
            goal,
            planner.vehicle(),
            args.full_map,
        )
        .with_context(|| format!("cannot write the figure {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    Ok(code)
}

fn print_diagnosis(d: &StartDiagnosis) {
    let mut why = d.reasons.join("; ");
    if d.unknown_support {
        why.push_str(if why.is_empty() {
            "support unknown (not fitted)"
        } else {
            "; support unknown (not fitted)"
        });
    }
    println!("why        start pair inadmissible: {why}");
    let show = |what: &str, n: Option<plannerd::NearbyStart>| match n {
        Some(n) => println!(
            "{what} --start {:.2},{:.2},{:.1}  ({:.2} m away)",
            n.pose.x_m,
            n.pose.y_m,
            n.pose.psi_rad.to_degrees(),
            n.distance_m
        ),
        None => {
            println!("{what} none within {NEAREST_START_RADIUS_M} m from which the search leaves")
        }
    };
    show("nearest    same heading:", d.nearest_same_heading);
    show("nearest    any heading: ", d.nearest_any_heading);
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "n/a".to_string(), |v| format!("{v:.4}"))
}

fn print_summary(
    args: &Args,
    planner: &Planner,
    r: &PlanResult,
    a: Option<&Assessment>,
    (start, goal): (Pose, (f64, f64)),
    field_ms: f64,
    shown_outcome: &str,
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
    println!("outcome    {shown_outcome}");
    if let (Some(so), Some(gd)) = (r.start_offset_m, r.goal_distance_m) {
        let end = if gd <= plannerd::EXACT_GOAL_M {
            "at the goal"
        } else if gd <= planner.params().goal_tolerance_m {
            "within the goal tolerance: no exact final connection"
        } else {
            "short of the goal"
        };
        println!(
            "endpoints  start offset {so:.3} m; goal distance {gd:.3} m ({end}; tolerance {:.2} m)",
            planner.params().goal_tolerance_m
        );
    }
    println!(
        "work       {} grid + {} lattice expansions, {} rejected candidates; plan {:.1} ms (field {:.1} ms)",
        r.grid_expansions,
        r.lattice_expansions,
        r.rejected_candidates,
        r.elapsed.as_secs_f64() * 1e3,
        field_ms
    );
    if r.outcome == Outcome::BudgetExhausted {
        let p = planner.params();
        let spent = if r.lattice_expansions >= p.lattice_expansions {
            format!(
                "all {} lattice expansions (--max-expansions)",
                p.lattice_expansions
            )
        } else if r.grid_expansions >= p.coarse_expansions {
            format!(
                "all {} grid expansions (--max-grid-expansions)",
                p.coarse_expansions
            )
        } else {
            "its wall-time budget (--time-budget-s, which includes the field's set-up)".to_string()
        };
        println!("why        the search spent {spent} before reaching the goal: raise it");
    }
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
        println!(
            "support    fitted on {:.1} % of the route ({:.1} % of the route on inferred cells)",
            100.0 * m.support_checked,
            100.0 * m.inferred_share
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

fn to_json(
    r: &PlanResult,
    a: Option<&Assessment>,
    d: Option<&StartDiagnosis>,
    start: Pose,
    goal: (f64, f64),
    goal_tolerance_m: f64,
    exit_code: u8,
) -> JsonPlan {
    let pose = |n: plannerd::NearbyStart| [n.pose.x_m, n.pose.y_m, n.pose.psi_rad];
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
        planner_outcome: r.outcome.as_str(),
        evidence: None,
        exit_code,
        start: [start.x_m, start.y_m, start.psi_rad],
        goal: [goal.0, goal.1],
        goal_tolerance_m,
        start_offset_m: r.start_offset_m,
        goal_distance_m: r.goal_distance_m,
        start_diagnosis: d.map(|d| JsonStartDiagnosis {
            reasons: d.reasons.clone(),
            unknown_support: d.unknown_support,
            nearest_same_heading: d.nearest_same_heading.map(pose),
            nearest_any_heading: d.nearest_any_heading.map(pose),
        }),
        explanation: None,
        samples,
        metrics: a.map(|a| a.metrics),
        expansions: JsonExpansions {
            grid: r.grid_expansions,
            lattice: r.lattice_expansions,
        },
        plan_ms: r.elapsed.as_secs_f64() * 1e3,
        violations: a.map_or(0, |a| a.violations.count()),
    }
}
