//! `vctp bench scale`: how the query field grows with the map. The rough-terrain
//! generator (`vctp scenario rough`) at several map sizes and cell sizes; per map the
//! field benchmark's figures (full rebuild, selective update after a 2 × 2 m patch,
//! bit-identity) and costd's heap per cell-heading pair, measured with the `vctp`
//! binary's counting allocator (`crate::alloc_count`): live heap bytes before and
//! after building the map, the compiler (stencils + the update path's scratch, warm)
//! and the field. With `--blocks N`, also the full plan across (the generated
//! start → goal) and the repair bank of `vctp bench plan` on plannerd's compact
//! field. One table and one JSON line per map.

use super::bench::{bar_full_ms, median_ms, worker_threads, Machine};
use super::bench_field::{measure_run, RebuildRun};
use super::bench_plan::{plan_and_bank, BankRun};
use crate::alloc_count::live_bytes;
use anyhow::{Context, Result};
use clap::Args as ClapArgs;
use costd::{Method, SimdLevel};
use serde::Serialize;
use terrain::scenario::rough::{self, RoughParams};
use terrain::{Heading, MapParams, TerrainMap};

/// Arguments of `vctp bench scale`.
#[derive(ClapArgs)]
pub struct Args {
    /// Print only the JSON lines (one per map).
    #[arg(long)]
    pub json: bool,
    /// Map edges at `--resolution`, m (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "40,100,200",
          value_parser = ipc_types::bounds::bounded_f64(4.0, 400.0, "m"))]
    pub sizes: Vec<f64>,
    /// Cell size of the `--sizes` maps, m.
    #[arg(long, default_value_t = 0.2, value_parser = ipc_types::bounds::bounded_f64(0.05, 1.0, "m"))]
    pub resolution: f64,
    /// Further cell sizes, each on a `--resolution-size` map, m (comma-separated;
    /// the `--resolution` one is not repeated).
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.2,0.4",
          value_parser = ipc_types::bounds::bounded_f64(0.05, 1.0, "m"))]
    pub resolutions: Vec<f64>,
    /// Map edge of the `--resolutions` maps, m.
    #[arg(long, default_value_t = 40.0, value_parser = ipc_types::bounds::bounded_f64(4.0, 400.0, "m"))]
    pub resolution_size: f64,
    /// Seed of the rough maps.
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Method (Table I).
    #[arg(long, default_value = "vctp")]
    pub method: Method,
    /// Policy (built-in name or TOML path).
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Kernel instruction set: auto (the best this CPU has), scalar, avx2.
    #[arg(long, default_value = "auto")]
    pub simd: SimdLevel,
    /// Repetitions per figure (the median is reported).
    #[arg(long, default_value_t = 7, value_parser = ipc_types::bounds::bounded_usize(1, 1000, "repetitions"))]
    pub reps: usize,
    /// Blocking placements of a repair bank per map; more than 0 also plans across
    /// each map (`--reps` full plans) and repairs each block as `vctp bench plan`
    /// does (0: no planning).
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_usize(0, 10_000, "placements"))]
    pub blocks: usize,
}

/// The planner's figures on one map (`--blocks`).
#[derive(Debug, Serialize)]
struct PlanFigures {
    /// Full plan across, median wall time, ms.
    plan_ms: f64,
    /// Its median CPU time, ms.
    plan_cpu_ms: f64,
    /// Route length, m.
    length_m: f64,
    /// Repair bank, from 15 m before each block: placements, reached, wall p50 /
    /// p99 and CPU p99, ms.
    repairs: usize,
    reached: usize,
    repair_p50_ms: f64,
    repair_p99_ms: f64,
    repair_cpu_p99_ms: f64,
    /// Planner heap after the plan, bytes per cell-heading pair.
    planner_bytes_per_pair: f64,
    /// Issue 25's bars: plan ≤ 200 ms, repair p99 ≤ 50 ms.
    bar_plan_ms: f64,
    bar_repair_p99_ms: f64,
    pass: bool,
}

/// The full plans and the repair bank on `map` (its field `field`) from the
/// generated start to the goal.
fn plan_figures(
    args: &Args,
    (map, field): (&TerrainMap, &costd::QueryField),
    compiler: &mut costd::Compiler,
    info: &terrain::ScenarioInfo,
    policy: &terrain::Policy,
) -> Result<PlanFigures> {
    use plannerd::{AttitudeLimits, CompactField, Pose};
    let vehicle = terrain::VehicleParams::default();
    let obstacles = plannerd::Obstacles::from_map(map);
    let start = Pose {
        x_m: info.start_x_m,
        y_m: info.start_y_m,
        psi_rad: ipc_types::bounds::normalize_angle_rad(info.start_psi_deg.to_radians()),
    };
    let limits = AttitudeLimits::of(policy);
    let run = BankRun {
        reps: args.reps,
        blocks: args.blocks,
        seed: u64::from(args.seed),
    };
    let p = plan_and_bank(
        &run,
        (map, field, &obstacles),
        compiler,
        (&vehicle, policy, plannerd::PlannerParams::default()),
        (start, (info.goal_x_m, info.goal_y_m)),
        &|f: costd::QueryField| CompactField::from_query_field(&f, limits),
    )?;
    let pairs = (map.geometry().len() * Heading::COUNT) as f64;
    let (plan_ms, d) = (median_ms(p.plan_ms), &p.dist);
    Ok(PlanFigures {
        plan_ms,
        plan_cpu_ms: median_ms(p.plan_cpu),
        length_m: p.last.route.as_ref().map_or(0.0, |r| r.length_m),
        repairs: d.n,
        reached: d.reached,
        repair_p50_ms: d.p50_ms,
        repair_p99_ms: d.p99_ms,
        repair_cpu_p99_ms: d.cpu_p99_ms,
        planner_bytes_per_pair: p.planner_bytes as f64 / pairs,
        bar_plan_ms: 200.0,
        bar_repair_p99_ms: 50.0,
        pass: plan_ms <= 200.0 && d.p99_ms <= 50.0,
    })
}

/// Live heap bytes costd holds for one map, by part.
#[derive(Debug, Clone, Copy, Serialize)]
struct Heap {
    /// The terrain map's layers.
    map_bytes: usize,
    /// The compiler: stencils plus the warm update path's scratch (obstruction
    /// table, heading masks, touched cells).
    compiler_bytes: usize,
    /// The query field (`CellCost` per cell, 36 B per pair).
    field_bytes: usize,
    /// The sum.
    costd_bytes: usize,
    /// `costd_bytes` per cell-heading pair.
    bytes_per_pair: f64,
}

#[derive(Serialize)]
struct ScaleReport {
    bench: &'static str,
    machine: Machine,
    size_m: f64,
    resolution_m: f32,
    seed: u32,
    cells: usize,
    pairs: usize,
    obstacles: usize,
    #[serde(flatten)]
    run: RebuildRun,
    /// Full rebuild time per pair (median), ns.
    full_ns_per_pair: f64,
    recomputed_pairs: u64,
    recomputed_fraction: f64,
    selective_equals_full: bool,
    heap: Heap,
    bar_full_ms: f64,
    pass_full: bool,
    /// Full plan and repair bank (`--blocks`).
    #[serde(skip_serializing_if = "Option::is_none")]
    planning: Option<PlanFigures>,
}

/// The (size, resolution) pairs to run, in order, without repeats.
fn configurations(args: &Args) -> Vec<(f64, f32)> {
    let mut v: Vec<(f64, f32)> = args
        .sizes
        .iter()
        .map(|&s| (s, args.resolution as f32))
        .collect();
    for &r in &args.resolutions {
        let c = (args.resolution_size, r as f32);
        if !v.contains(&c) {
            v.push(c);
        }
    }
    v
}

/// Builds the rough map of `p` and measures costd on it.
fn one(args: &Args, p: &RoughParams, policy: &terrain::Policy) -> Result<ScaleReport> {
    let gen = rough::generate(p).with_context(|| format!("rough map {p:?}"))?;
    let g = gen.geometry;
    // Start the worker pool before counting (its registry lives on the heap).
    rayon::broadcast(|_| ());
    // The map is counted with the generated increments alive on both sides; the
    // rest from a baseline taken after they are freed.
    let before_map = live_bytes();
    let mut map = TerrainMap::new(g, gen.info.variant.into(), MapParams::default())?;
    for inc in &gen.increments {
        map.apply(&inc.header, &inc.cells)?;
    }
    let map_bytes = live_bytes().saturating_sub(before_map);
    drop(gen.increments);
    let live_map = live_bytes();
    let (mut compiler, run, fig) =
        measure_run(&mut map, policy, args.method, args.simd, args.reps)?;
    let live_compiler = live_bytes();
    let field = compiler.full(&map)?;
    let live_field = live_bytes();
    let pairs = g.len() * Heading::COUNT;
    let sub = |a: usize, b: usize| a.saturating_sub(b);
    let costd_bytes = map_bytes + sub(live_field, live_map);
    let heap = Heap {
        map_bytes,
        compiler_bytes: sub(live_compiler, live_map),
        field_bytes: sub(live_field, live_compiler),
        costd_bytes,
        bytes_per_pair: costd_bytes as f64 / pairs as f64,
    };
    let planning = (args.blocks > 0)
        .then(|| plan_figures(args, (&map, &field), &mut compiler, &gen.info, policy))
        .transpose()?;
    drop(field);
    let bar = bar_full_ms(g.len());
    Ok(ScaleReport {
        bench: "scale",
        machine: Machine::detect(),
        size_m: p.size_m,
        resolution_m: p.resolution_m,
        seed: p.seed,
        cells: g.len(),
        pairs,
        obstacles: gen.obstacles,
        run,
        full_ns_per_pair: fig.full_ms * 1e6 / pairs as f64,
        recomputed_pairs: fig.recomputed_pairs,
        recomputed_fraction: fig.recomputed_fraction,
        selective_equals_full: fig.selective_equals_full,
        heap,
        bar_full_ms: bar,
        pass_full: fig.full_ms <= bar,
        planning,
    })
}

/// Runs `vctp bench scale`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let policy = offline::common::load_policy(&args.policy)?;
    let configs = configurations(args);
    if !args.json {
        let m = Machine::detect();
        println!(
            "scale benchmark: rough maps (seed {}), method {}, policy {}, {} threads, median of {} ({} × {})",
            args.seed,
            args.method,
            policy.name,
            worker_threads(),
            args.reps,
            m.nproc,
            m.cpu
        );
        println!(
            "{:>6} {:>5} {:>9} {:>10} {:>10} {:>8} {:>9} {:>7} {:>7} {:>7} {:>6}  sel==full",
            "size m",
            "res m",
            "cells",
            "full ms",
            "bar ms",
            "ns/pair",
            "sel. ms",
            "B/pair",
            "map",
            "field",
            "comp."
        );
    }
    let mut reports = Vec::new();
    for (size_m, resolution_m) in configs {
        let p = RoughParams {
            size_m,
            resolution_m,
            seed: args.seed,
            ..RoughParams::default()
        };
        let r = one(args, &p, &policy)?;
        if !args.json {
            let per = |b: usize| b as f64 / r.pairs as f64;
            println!(
                "{:>6} {:>5} {:>9} {:>10.2} {:>10.1} {:>8.1} {:>9.3} {:>7.2} {:>7.2} {:>7.2} {:>6.2}  {}",
                r.size_m,
                r.resolution_m,
                r.cells,
                r.run.full_ms,
                r.bar_full_ms,
                r.full_ns_per_pair,
                r.run.selective_ms,
                r.heap.bytes_per_pair,
                per(r.heap.map_bytes),
                per(r.heap.field_bytes),
                per(r.heap.compiler_bytes),
                if r.selective_equals_full { "yes" } else { "NO" }
            );
        }
        if let (false, Some(p)) = (args.json, &r.planning) {
            println!(
                "{:>6} plan {:.1} ms (CPU {:.1} ms, {:.0} m), repair bank of {} ({} reached) p50 {:.1} / p99 {:.1} ms (CPU p99 {:.1} ms), planner {:.1} B/pair: {}",
                "",
                p.plan_ms,
                p.plan_cpu_ms,
                p.length_m,
                p.repairs,
                p.reached,
                p.repair_p50_ms,
                p.repair_p99_ms,
                p.repair_cpu_p99_ms,
                p.planner_bytes_per_pair,
                if p.pass { "bars met" } else { "bars NOT met" }
            );
        }
        reports.push(r);
    }
    for r in &reports {
        println!("{}", serde_json::to_string(r)?);
    }
    if reports.iter().any(|r| !r.selective_equals_full) {
        anyhow::bail!("a selective update differs from the full rebuild");
    }
    Ok(())
}
