//! `vctp bench plan`: full plan on the 40 × 24 m sim map (median), and D* Lite repair
//! after a 2 × 2 m change versus a fresh A* (`pathfinding`) on the same grid, same run
//! (bars: plan ≤ 100 ms median; repair ≤ 1/10 of the fresh A*).

use super::bench::{median_ms, Machine};
use anyhow::{bail, Result};
use clap::Args as ClapArgs;
use costd::{Compiler, Method};
use ipc_types::{cell_flags, MapCell, MapIncrementHeader};
use mapper::scenario::{self, Family};
use mapper::{MapParams, SurfaceCatalogue, TerrainMap, VehicleParams};
use plannerd::baseline::astar_cost;
use plannerd::check::Obstacles;
use plannerd::guidance::goal_cells;
use plannerd::{DStarLite, EdgeTable, Outcome, Planner, PlannerParams, Pose};
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Arguments of `vctp bench plan`.
#[derive(ClapArgs)]
pub struct Args {
    /// Print only the JSON line.
    #[arg(long)]
    pub json: bool,
    /// Scenario family whose variant 0 provides the map.
    #[arg(long, default_value = "cross-slope")]
    pub family: String,
    /// Policy (built-in name or TOML path).
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Repetitions per figure (the median is reported).
    #[arg(long, default_value_t = 21, value_parser = ipc_types::bounds::bounded_usize(1, 10_000, "repetitions"))]
    pub reps: usize,
}

#[derive(Serialize)]
struct PlanReport {
    bench: &'static str,
    machine: Machine,
    map: String,
    policy: String,
    reps: usize,
    outcome: &'static str,
    length_m: f64,
    plan_ms: f64,
    grid_expansions: u64,
    lattice_expansions: u64,
    repair: Vec<RepairCase>,
    bar_plan_ms: f64,
    bar_repair_over_astar: f64,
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
pub fn run(args: &Args) -> Result<()> {
    let family: Family = args.family.parse()?;
    let sc = scenario::generate(family, 0)?;
    let g = scenario::geometry();
    let mut map = TerrainMap::new(g, family.map_id(0), MapParams::default())?;
    for inc in &sc.increments {
        map.apply(&inc.header, &inc.cells)?;
    }
    let policy = super::common::load_policy(&args.policy)?;
    let vehicle = VehicleParams::default();
    let compiler = Compiler::new(
        &vehicle,
        &policy,
        Method::Vctp,
        &SurfaceCatalogue::builtin(),
        g.resolution_m,
    )?;
    let field = compiler.full(&map)?;
    let obstacles = Obstacles::from_map(&map);
    let info = &sc.info;
    let start = Pose {
        x_m: info.start_x_m,
        y_m: info.start_y_m,
        psi_rad: info.start_psi_deg.to_radians(),
    };
    let goal = (info.goal_x_m, info.goal_y_m);
    let reps = args.reps.max(1);
    let params = PlannerParams::default();
    let cancel = AtomicBool::new(false);

    // Full plan: a fresh planner (fresh D* Lite graph) per repetition.
    let mut plan_ms = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let mut p = Planner::new(
            vehicle.clone(),
            policy.clone(),
            params,
            f64::from(g.resolution_m),
        )?;
        let t = Instant::now();
        let r = p.plan(&field, &obstacles, start, goal, &cancel)?;
        plan_ms.push(t.elapsed().as_secs_f64() * 1e3);
        last = Some(r);
    }
    let Some(last) = last else {
        bail!("no repetitions")
    };
    if last.outcome != Outcome::Reached {
        bail!(
            "the benchmark plan did not reach the goal: {}",
            last.outcome.as_str()
        );
    }
    let length_m = last.route.as_ref().map_or(0.0, |r| r.length_m);

    // Repair: settle D* Lite on the map, then a vehicle-sized 2 × 2 m block appears
    // on the guidance path and the start's cost-to-go is repaired incrementally
    // (edge re-pricing of the changed cells included), against a fresh A* over the
    // same tabulated edges. Two placements: `near` (5 m ahead of the start, the
    // sensing horizon where D* Lite's changes arise; the bar is judged on it) and
    // `mid` (halfway along the route: the worst case, every cell behind it re-routes).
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
        let block: Vec<MapCell> = (j0..j0 + pw)
            .flat_map(|j| (i0..i0 + pw).map(move |i| (i, j)))
            .map(|(i, j)| {
                let c = m2.cell(g.index(i, j));
                if raise {
                    // The field benchmark's patch: the map centre raised by 0.12 m.
                    MapCell {
                        z_support_m: c.z_support_m + 0.12,
                        z_upper_m: c.z_upper_m + 0.12,
                        ..c
                    }
                } else {
                    MapCell {
                        z_upper_m: c.z_support_m + 1.5,
                        flags: c.flags | cell_flags::OBSTRUCTION,
                        ..c
                    }
                }
            })
            .collect();
        let header = MapIncrementHeader {
            patch_i0: i0,
            patch_j0: j0,
            patch_w: pw,
            patch_h: pw,
            ..m2.header_template()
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
    let report = PlanReport {
        bench: "plan",
        machine: Machine::detect(),
        map: format!("{} variant 0 ({}×{} cells)", family, g.width, g.height),
        policy: policy.name.clone(),
        reps,
        outcome: last.outcome.as_str(),
        length_m,
        plan_ms: plan_med,
        grid_expansions: last.grid_expansions,
        lattice_expansions: last.lattice_expansions,
        repair: cases,
        bar_plan_ms: bar_plan,
        bar_repair_over_astar: bar_ratio,
        pass: agree && plan_med <= bar_plan && ratio <= bar_ratio,
    };
    if !args.json {
        let ok = |b: bool| if b { "ok" } else { "MISSED" };
        println!(
            "plan benchmark: {}, policy {}, median of {} ({} × {})",
            report.map, report.policy, reps, report.machine.nproc, report.machine.cpu
        );
        println!("{:<40} {:>10} {:>10}  status", "figure", "median", "bar");
        println!(
            "{:<40} {:>7.2} ms {:>7.1} ms  {}",
            format!(
                "full plan ({:.1} m, {} + {} exp.)",
                length_m, last.grid_expansions, last.lattice_expansions
            ),
            plan_med,
            bar_plan,
            ok(plan_med <= bar_plan)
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
    println!("{}", serde_json::to_string(&report)?);
    if !agree {
        bail!("a D* Lite repair cost differs from the fresh A* cost");
    }
    Ok(())
}
