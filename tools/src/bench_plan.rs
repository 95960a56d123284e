//! `vctp bench plan`: full plan on the 40 × 24 m sim map or any recording (`--map`;
//! median), D* Lite repair after a 2 × 2 m change versus a fresh A* (`pathfinding`)
//! on the same grid, same run (bars: plan ≤ 100 ms median; repair ≤ 1/10 of the fresh
//! A*), and the repair distribution over a seeded bank of blocks across the route
//! (`bench_plan_bank`; bars at scale: p50 ≤ 20 ms, p99 ≤ 50 ms).

use super::bench::{median_ms, Machine};
use super::bench_plan_bank::{self as bank, Distribution};
use anyhow::{bail, Result};
use clap::Args as ClapArgs;
use costd::{Compiler, Method, QueryField};
use ipc_types::MapCell;
use offline::pipeline::FieldSetup;
use plannerd::astar_cost;
use plannerd::goal_cells;
use plannerd::Obstacles;
use plannerd::{AttitudeLimits, CompactField, CostView};
use plannerd::{DStarLite, EdgeTable, Outcome, PlanResult, Planner, PlannerParams, Pose};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use terrain::{Heading, Policy, ScenarioInfo, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Arguments of `vctp bench plan`.
#[derive(ClapArgs)]
pub struct Args {
    /// Print only the JSON line.
    #[arg(long)]
    pub json: bool,
    /// Scenario family whose variant 0 provides the map (unless `--map`).
    #[arg(long, default_value = "cross-slope")]
    pub family: String,
    /// Plan on this MCAP recording instead (its final map).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Start pose `X,Y,PSI_DEG`; default: the recording's scenario record, else the
    /// admissible cell nearest a point 5 m in from the lower-left corner.
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Goal `X,Y`; default: the scenario record, else the cell with an admissible
    /// heading nearest a point 5 m in from the upper-right corner.
    #[arg(long, allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Blocking placements in the repair bank.
    #[arg(long, default_value_t = 50, value_parser = ipc_types::bounds::bounded_usize(0, 10_000, "placements"))]
    pub blocks: usize,
    /// Seed of the bank's placements.
    #[arg(long, default_value_t = 1, value_parser = ipc_types::bounds::bounded_u64(0, u64::MAX, ""))]
    pub seed: u64,
    /// Policy (built-in name or TOML path).
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Repetitions per figure (the median is reported).
    #[arg(long, default_value_t = 21, value_parser = ipc_types::bounds::bounded_usize(1, 10_000, "repetitions"))]
    pub reps: usize,
    /// Lattice heuristic weight ε of the first phase (default: `PlannerParams`).
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(1.0, 10.0, "heuristic weight"))]
    pub heuristic_weight: Option<f64>,
    /// Weight of the lattice search's flood phase (1 = no phases; default:
    /// `PlannerParams`).
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(1.0, 10.0, "heuristic weight"))]
    pub flood_weight: Option<f64>,
    /// Expansions before the flood phase (default: `PlannerParams`).
    #[arg(long, value_parser = ipc_types::bounds::bounded_u64(0, 10_000_000, "expansions"))]
    pub flood_after: Option<u64>,
    /// The field the planner reads: `compact`, plannerd's 7 B/pair mirror (what the
    /// daemon plans on), or `full`, costd's whole query field (offline planning;
    /// same routes and expansions).
    #[arg(long, value_enum, default_value_t = View::Compact)]
    pub view: View,
}

/// The field view `vctp bench plan` plans on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// plannerd's compact mirror (`plannerd::CompactField`).
    Compact,
    /// costd's whole query field.
    Full,
}

#[derive(Serialize)]
struct PlanReport {
    bench: &'static str,
    machine: Machine,
    map: String,
    cells: usize,
    policy: String,
    /// The field view the planner read (`--view`).
    field_view: View,
    reps: usize,
    outcome: &'static str,
    length_m: f64,
    plan_ms: f64,
    /// Median CPU time of the full plan on this thread, ms.
    plan_cpu_ms: f64,
    /// D* Lite's heuristic scale (the field's smallest admissible K).
    heuristic_scale: f64,
    grid_expansions: u64,
    lattice_expansions: u64,
    repair: Vec<RepairCase>,
    /// The bank repaired from the vehicle [`bank::REPAIR_LEAD_M`] before each block
    /// (the bar's figure).
    repair_distribution: Distribution,
    /// The same bank repaired from the plan's start.
    repair_distribution_from_start: Distribution,
    /// Planner heap after the plan (graph, edge table, lattice workspace), bytes
    /// per cell-heading pair.
    planner_bytes_per_pair: f64,
    bar_plan_ms: f64,
    bar_repair_over_astar: f64,
    bar_repair_p50_ms: f64,
    bar_repair_p99_ms: f64,
    pass: bool,
}

#[derive(Serialize)]
struct RepairCase {
    placement: &'static str,
    changed_cells: usize,
    repair_ms: f64,
    repair_expansions: u64,
    fresh_astar_ms: f64,
    fresh_dstar_ms: f64,
    repair_over_astar: f64,
    repair_cost: f64,
    astar_cost: f64,
    costs_agree: bool,
}

/// Runs `vctp bench plan`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let (map, info, map_name) = load_map(args)?;
    let g = *map.geometry();
    let policy = offline::common::load_policy(&args.policy)?;
    let vehicle = VehicleParams::default();
    let catalogue = SurfaceCatalogue::builtin();
    let mut compiler =
        FieldSetup::new(&vehicle, &policy, &catalogue, Method::Vctp).compiler(&map)?;
    let field = compiler.full(&map)?;
    let obstacles = Obstacles::from_map(&map);
    let (start, goal) = endpoints(args, info.as_ref(), &field)?;
    let reps = args.reps.max(1);
    let mut params = PlannerParams::default();
    if let Some(w) = args.heuristic_weight {
        params.heuristic_weight = w;
    }
    if let Some(w) = args.flood_weight {
        params.flood_heuristic_weight = w;
    }
    if let Some(n) = args.flood_after {
        params.flood_after_expansions = n;
    }
    let bank_run = BankRun {
        reps: args.reps,
        blocks: args.blocks,
        seed: args.seed,
    };
    let planned = match args.view {
        View::Full => plan_and_bank(
            &bank_run,
            (&map, &field, &obstacles),
            &mut compiler,
            (&vehicle, &policy, params),
            (start, goal),
            &|f| f,
        )?,
        View::Compact => {
            let limits = AttitudeLimits::of(&policy);
            plan_and_bank(
                &bank_run,
                (&map, &field, &obstacles),
                &mut compiler,
                (&vehicle, &policy, params),
                (start, goal),
                &|f: QueryField| CompactField::from_query_field(&f, limits),
            )?
        }
    };
    let Planned {
        plan_ms,
        plan_cpu,
        last,
        planner_bytes,
        dist,
        dist_from_start,
    } = planned;
    let length_m = last.route.as_ref().map_or(0.0, |r| r.length_m);
    let planner_bytes_per_pair = planner_bytes as f64 / (g.len() * Heading::COUNT) as f64;

    // Repair: settle D* Lite on the map, then a 2 × 2 m change appears and the
    // start's cost-to-go is repaired incrementally (edge re-pricing of the changed
    // cells included), against a fresh A* over the same tabulated edges. Three
    // placements: `field-patch` (the field benchmark's soft change, the map centre
    // raised 0.12 m; the SPEC bar is judged on it), and a vehicle-sized obstruction
    // block on the guidance path `near` (5 m ahead of the start, the sensing horizon
    // where D* Lite's changes arise) and `mid` (halfway along the route). The cost
    // of a repair is the number of cells whose cost-to-go changes below the start's
    // key, so it depends on where the change lies on the route (BENCHMARKS.md,
    // Planning: the same code gives 0.04 or 0.19 on two versions of the map).
    let (si, sj) = g
        .cell_at(start.x_m, start.y_m)
        .ok_or_else(|| anyhow::anyhow!("start outside"))?;
    let start_cell = g.index(si, sj);
    let goals = goal_cells(&g, goal, params.goal_tolerance_m);
    let table = EdgeTable::from_field(&field, params.reverse_multiplier);
    let settled = {
        let mut d = DStarLite::new(&g, &goals, start_cell, &table);
        d.cost_to_go(start_cell, &table, u64::MAX).ok();
        d
    };
    let path = &last.guidance;
    let ahead = (5.0 / f64::from(g.resolution_m)) as usize;
    let mut cases = Vec::new();
    let centre = g.index(g.width / 2, g.height / 2);
    for (name, at, raise) in [
        ("field-patch", centre, true),
        ("near", path[ahead.min(path.len() - 1)], false),
        ("mid", path[path.len() / 2], false),
    ] {
        let mut m2 = map.clone();
        let mut f2 = field.clone();
        let mut c2 = Compiler::new(
            &vehicle,
            &policy,
            Method::Vctp,
            &SurfaceCatalogue::builtin(),
            g.resolution_m,
        )?;
        let (mi, mj) = g.cell_of(at);
        let pw = (2.0 / g.resolution_m).round() as u32;
        let (i0, j0) = if raise {
            (g.width / 2 - pw / 2, g.height / 2 - pw / 2)
        } else {
            (
                mi.saturating_sub(pw / 2).min(g.width - pw),
                mj.saturating_sub(pw / 2).min(g.height - pw),
            )
        };
        let (header, block) = if raise {
            // The field benchmark's patch: the map centre raised by 0.12 m.
            bank::stamp(&m2, i0, j0, pw, |c| MapCell {
                z_support_m: c.z_support_m + 0.12,
                z_upper_m: c.z_upper_m + 0.12,
                ..c
            })
        } else {
            bank::stamp(&m2, i0, j0, pw, bank::obstruct)
        };
        let changes = m2.apply(&header, &block)?;
        let stats = c2.update(&m2, &changes, &mut f2)?;
        let new_table = {
            let mut t = table.clone();
            t.update(&f2, &stats.recomputed_cells);
            t
        };
        let (mut repair, mut astar, mut fresh) = (Vec::new(), Vec::new(), Vec::new());
        let (mut repair_cost, mut a_cost, mut repair_exp) = (f64::NAN, f64::NAN, 0);
        for _ in 0..reps {
            let mut d = settled.clone();
            let mut t = table.clone();
            let e0 = d.expansions();
            let clock = Instant::now();
            t.update(&f2, &stats.recomputed_cells);
            d.update_cells(&stats.recomputed_cells, &t);
            repair_cost = d.cost_to_go(start_cell, &t, u64::MAX).unwrap_or(f64::NAN);
            repair.push(clock.elapsed().as_secs_f64() * 1e3);
            repair_exp = d.expansions() - e0;
            let clock = Instant::now();
            a_cost = astar_cost(&g, &new_table, start_cell, &goals).unwrap_or(f64::INFINITY);
            astar.push(clock.elapsed().as_secs_f64() * 1e3);
            let clock = Instant::now();
            let mut f = DStarLite::new(&g, &goals, start_cell, &new_table);
            f.cost_to_go(start_cell, &new_table, u64::MAX).ok();
            fresh.push(clock.elapsed().as_secs_f64() * 1e3);
        }
        let (r, a) = (median_ms(repair), median_ms(astar));
        cases.push(RepairCase {
            placement: name,
            changed_cells: stats.recomputed_cells.len(),
            repair_ms: r,
            repair_expansions: repair_exp,
            fresh_astar_ms: a,
            fresh_dstar_ms: median_ms(fresh),
            repair_over_astar: r / a,
            repair_cost,
            astar_cost: a_cost,
            costs_agree: (repair_cost - a_cost).abs() <= 1e-4 * (1.0 + a_cost.abs()),
        });
    }
    let plan_med = median_ms(plan_ms);
    let ratio = cases[0].repair_over_astar;
    let agree = cases.iter().all(|c| c.costs_agree);
    let (bar_plan, bar_ratio) = (100.0, 0.1);
    let (bar_p50, bar_p99) = (20.0, 50.0);
    let report = PlanReport {
        bench: "plan",
        machine: Machine::detect(),
        map: map_name,
        cells: g.len(),
        policy: policy.name.clone(),
        field_view: args.view,
        reps,
        outcome: last.outcome.as_str(),
        length_m,
        plan_ms: plan_med,
        plan_cpu_ms: median_ms(plan_cpu),
        heuristic_scale: table.min_multiplier(),
        grid_expansions: last.grid_expansions,
        lattice_expansions: last.lattice_expansions,
        repair: cases,
        planner_bytes_per_pair,
        bar_plan_ms: bar_plan,
        bar_repair_over_astar: bar_ratio,
        bar_repair_p50_ms: bar_p50,
        bar_repair_p99_ms: bar_p99,
        pass: agree
            && plan_med <= bar_plan
            && ratio <= bar_ratio
            && (dist.n == 0 || (dist.p50_ms <= bar_p50 && dist.p99_ms <= bar_p99)),
        repair_distribution: dist,
        repair_distribution_from_start: dist_from_start,
    };
    if !args.json {
        let ok = ok_word;
        println!(
            "plan benchmark: {}, policy {}, {} field, median of {} ({} × {})",
            report.map,
            report.policy,
            match report.field_view {
                View::Compact => "compact",
                View::Full => "full",
            },
            reps,
            report.machine.nproc,
            report.machine.cpu
        );
        println!("{:<40} {:>10} {:>10}  status", "figure", "median", "bar");
        println!(
            "{:<40} {:>7.2} ms {:>7.1} ms  {} (CPU {:.2} ms, h scale {:.3})",
            format!(
                "full plan ({:.1} m, {} + {} exp., {} ph.)",
                length_m, last.grid_expansions, last.lattice_expansions, last.search_phases
            ),
            plan_med,
            bar_plan,
            ok(plan_med <= bar_plan),
            report.plan_cpu_ms,
            report.heuristic_scale
        );
        for c in &report.repair {
            println!(
                "{:<40} {:>7.3} ms",
                format!(
                    "D* Lite repair, {} ({} exp.)",
                    c.placement, c.repair_expansions
                ),
                c.repair_ms
            );
            println!(
                "{:<40} {:>7.3} ms",
                format!("fresh A* (pathfinding), {}", c.placement),
                c.fresh_astar_ms
            );
            println!(
                "{:<40} {:>7.3} ms",
                format!("fresh D* Lite, {}", c.placement),
                c.fresh_dstar_ms
            );
            let bar = c.placement == "field-patch";
            println!(
                "{:<40} {:>10.4} {:>10}  {}",
                format!("repair / fresh A*, {}", c.placement),
                c.repair_over_astar,
                if bar {
                    format!("{bar_ratio:.4}")
                } else {
                    "-".into()
                },
                if bar {
                    ok(c.repair_over_astar <= bar_ratio)
                } else {
                    "info"
                }
            );
            println!(
                "{:<40} {:>10}",
                format!("repair cost == A* cost, {}", c.placement),
                if c.costs_agree { "yes" } else { "NO" }
            );
        }
    }
    if !args.json {
        let d = &report.repair_distribution;
        println!(
            "{:<40} {:>7.2} ms {:>7.1} ms  {}",
            format!(
                "repair bank p50 ({} blocks, {} reached, from {} m before)",
                d.n,
                d.reached,
                bank::REPAIR_LEAD_M
            ),
            d.p50_ms,
            bar_p50,
            ok_word(d.p50_ms <= bar_p50)
        );
        println!(
            "{:<40} {:>7.2} ms {:>7.1} ms  {}",
            format!(
                "repair bank p99 (p90 {:.2}, max {:.2} ms)",
                d.p90_ms, d.max_ms
            ),
            d.p99_ms,
            bar_p99,
            ok_word(d.p99_ms <= bar_p99)
        );
        println!(
            "{:<40} p50 {:.2} / p90 {:.2} / p99 {:.2} / max {:.2} ms; median {} + {} exp.",
            "repair bank CPU time",
            d.cpu_p50_ms,
            d.cpu_p90_ms,
            d.cpu_p99_ms,
            d.cpu_max_ms,
            d.p50_grid_expansions,
            d.p50_lattice_expansions
        );
        println!(
            "{:<40} {} of {}; cost J / plain repair: median {:.4}, max {:.4}; outcomes {:?}",
            "repairs that rejoined the old route",
            d.rejoined,
            d.n,
            d.cost_over_plain_p50,
            d.cost_over_plain_max,
            d.outcomes
        );
        let f = &report.repair_distribution_from_start;
        println!(
            "{:<40} wall p50 {:.2} / p99 {:.2} ms, CPU p50 {:.2} / p99 {:.2} ms; {} of {} rejoined; outcomes {:?}",
            "same bank, repaired from the start",
            f.p50_ms,
            f.p99_ms,
            f.cpu_p50_ms,
            f.cpu_p99_ms,
            f.rejoined,
            f.n,
            f.outcomes
        );
        println!(
            "{:<40} {:>10.1}",
            "planner heap, B per cell-heading pair", report.planner_bytes_per_pair
        );
    }
    println!("{}", serde_json::to_string(&report)?);
    if !agree {
        bail!("a D* Lite repair cost differs from the fresh A* cost");
    }
    Ok(())
}

fn ok_word(b: bool) -> &'static str {
    if b {
        "ok"
    } else {
        "MISSED"
    }
}

/// The benchmark map: `--map`'s final map, else variant 0 of `--family`; with the
/// scenario record and a name for the report.
fn load_map(args: &Args) -> Result<(TerrainMap, Option<ScenarioInfo>, String)> {
    super::bench::load_map(args.map.as_deref(), &args.family)
}

/// Start and goal: the flags, else the scenario record, else the corner defaults
/// ([`bank::corner_endpoints`]).
fn endpoints(
    args: &Args,
    info: Option<&ScenarioInfo>,
    field: &costd::QueryField,
) -> Result<(Pose, (f64, f64))> {
    let corners = bank::corner_endpoints(field);
    let start = match (&args.start, info, &corners) {
        (Some(s), _, _) => {
            let v = super::plan::parse_list(s, 3, "start")?;
            Pose {
                x_m: v[0],
                y_m: v[1],
                psi_rad: ipc_types::bounds::heading_deg_to_rad("--start heading", v[2])?,
            }
        }
        (None, Some(i), _) => Pose {
            x_m: i.start_x_m,
            y_m: i.start_y_m,
            psi_rad: ipc_types::bounds::normalize_angle_rad(i.start_psi_deg.to_radians()),
        },
        (None, None, Some((p, _))) => *p,
        (None, None, None) => bail!("no admissible start near the lower-left corner; give --start"),
    };
    let goal = match (&args.goal, info, &corners) {
        (Some(s), _, _) => {
            let v = super::plan::parse_list(s, 2, "goal")?;
            (v[0], v[1])
        }
        (None, Some(i), _) => (i.goal_x_m, i.goal_y_m),
        (None, None, Some((_, gl))) => *gl,
        (None, None, None) => bail!("no admissible goal near the upper-right corner; give --goal"),
    };
    Ok((start, goal))
}

/// The full plans and the repair banks of one run.
pub(crate) struct Planned {
    /// Wall time of each full plan, ms.
    pub plan_ms: Vec<f64>,
    /// CPU time of each full plan, ms.
    pub plan_cpu: Vec<f64>,
    /// The last full plan.
    pub last: PlanResult,
    /// Planner heap after the plan, bytes.
    pub planner_bytes: usize,
    /// The bank repaired from [`bank::REPAIR_LEAD_M`] before each block.
    pub dist: Distribution,
    /// The bank repaired from the plan's start.
    pub dist_from_start: Distribution,
}

/// How many plans and blocks [`plan_and_bank`] runs.
pub(crate) struct BankRun {
    /// Full plans (the median is reported).
    pub reps: usize,
    /// Blocking placements of the bank.
    pub blocks: usize,
    /// Seed of the placements.
    pub seed: u64,
}

/// Full plans (a fresh planner, hence a fresh D* Lite graph, per repetition) and the
/// two repair banks, the planner reading the field through `view` (built once, not
/// timed).
pub(crate) fn plan_and_bank<V: CostView>(
    args: &BankRun,
    (map, field, obstacles): (&TerrainMap, &QueryField, &Obstacles),
    compiler: &mut Compiler,
    (vehicle, policy, params): (&VehicleParams, &Policy, PlannerParams),
    (start, goal): (Pose, (f64, f64)),
    view: &impl Fn(QueryField) -> V,
) -> Result<Planned> {
    let g = *map.geometry();
    let reps = args.reps.max(1);
    let cancel = AtomicBool::new(false);
    let planned_on = view(field.clone());
    let mut plan_ms = Vec::with_capacity(reps);
    let mut plan_cpu = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let mut p = Planner::new(
            vehicle.clone(),
            policy.clone(),
            params,
            f64::from(g.resolution_m),
        )?;
        let (r, wall, cpu) = bank::timed(|| p.plan(&planned_on, obstacles, start, goal, &cancel));
        plan_ms.push(wall);
        plan_cpu.push(cpu);
        last = Some((r?, p));
    }
    let Some((last, planner)) = last else {
        bail!("no repetitions")
    };
    if last.outcome != Outcome::Reached {
        bail!(
            "the benchmark plan did not reach the goal: {}",
            last.outcome.as_str()
        );
    }
    let Some(route) = last.route.as_ref() else {
        bail!("the benchmark plan has no route");
    };
    let base = bank::Base {
        map,
        field,
        planner: &planner,
        route,
        start,
    };
    let dist = bank::run(
        &base,
        compiler,
        args.blocks,
        args.seed,
        Some(bank::REPAIR_LEAD_M),
        view,
    )?;
    let dist_from_start = bank::run(&base, compiler, args.blocks, args.seed, None, view)?;
    Ok(Planned {
        plan_ms,
        plan_cpu,
        planner_bytes: planner.heap_bytes(),
        last,
        dist,
        dist_from_start,
    })
}
