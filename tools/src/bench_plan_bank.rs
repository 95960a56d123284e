//! The block bank of `vctp bench plan` and its default endpoints: seeded 2 × 2 m
//! obstruction blocks placed across the planned route, each repaired as plannerd does
//! (D* Lite update of the changed cells + lattice re-plan from the start), and the
//! corner start/goal used when a recording has no scenario record.
//!
//! Placement (seeded SplitMix64): a route sample drawn uniformly among those at least
//! [`END_CLEARANCE_M`] (by arc length) from both route ends, moved sideways by a
//! uniform offset in ±[`LATERAL_M`] m along the route normal; the block is the square of
//! ⌈2 m / resolution⌉ cells whose lower-left cell holds (x − 1 m, y − 1 m), raised
//! 1.5 m with the OBSTRUCTION flag (as the hidden-object block). The vehicle (1.4 m wide,
//! 1 m safety distance) cannot pass a 2 m block within 0.5 m of its path, so every
//! placement blocks the route; a placement the planner still judges feasible
//! (`RetainDecision::Retain`) is discarded and drawn again (at most 4 × the bank size
//! draws), so the reported `n` counts real blocks only.

use anyhow::{Context, Result};
use costd::{Compiler, QueryField};
use ipc_types::{cell_flags, MapCell, MapIncrementHeader};
use plannerd::CostView;
use plannerd::Obstacles;
use plannerd::{Outcome, Planner, Pose, RetainDecision, Route};
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use terrain::scenario::rng::SplitMix64;
use terrain::{GridGeometry, Heading, TerrainMap};

/// CPU time this thread has run, ns (`/proc/thread-self/schedstat`, first field);
/// `None` where the kernel does not provide it. On a shared machine the CPU time of a
/// single-threaded step is its cost without the time spent waiting for a core.
pub(crate) fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Wall and CPU milliseconds of `f` on this thread.
pub(crate) fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (c0, t0) = (thread_cpu_ns(), Instant::now());
    let out = f();
    let wall = t0.elapsed().as_secs_f64() * 1e3;
    let cpu = match (c0, thread_cpu_ns()) {
        (Some(a), Some(b)) => b.saturating_sub(a) as f64 * 1e-6,
        _ => f64::NAN,
    };
    (out, wall, cpu)
}

/// Block edge, m.
pub(crate) const BLOCK_M: f64 = 2.0;
/// Largest sideways offset of a block centre from the route, m.
pub(crate) const LATERAL_M: f64 = 0.5;
/// No block centre within this arc length of either route end, m.
pub(crate) const END_CLEARANCE_M: f64 = 4.0;
/// Where the vehicle is when a block is revealed, for the bank's headline
/// distribution: this arc length before the block's route sample (a block is seen
/// from within a lidar's range; plannerd repairs from the vehicle's pose,
/// docs/design.md §6), m. The second distribution repairs from the plan's start.
pub(crate) const REPAIR_LEAD_M: f64 = 15.0;
/// Height of the block's top above the support, m.
const BLOCK_HEIGHT_M: f32 = 1.5;

/// The repair-time distribution over the bank (nearest-rank percentiles).
#[derive(Debug, Serialize)]
pub(crate) struct Distribution {
    /// Blocking placements repaired.
    pub n: usize,
    /// Median repair time, ms.
    pub p50_ms: f64,
    /// 90th percentile, ms.
    pub p90_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Slowest repair, ms.
    pub max_ms: f64,
    /// The same percentiles of the repairs' CPU time on this thread, ms (what the
    /// repair costs without waiting for a core on a shared machine).
    pub cpu_p50_ms: f64,
    /// CPU time, 90th percentile, ms.
    pub cpu_p90_ms: f64,
    /// CPU time, 99th percentile, ms.
    pub cpu_p99_ms: f64,
    /// CPU time, maximum, ms.
    pub cpu_max_ms: f64,
    /// Placements drawn (including discarded non-blocking ones).
    pub drawn: usize,
    /// Repairs that reached the goal.
    pub reached: usize,
    /// Repairs by outcome (`no_route`: not even the grid guidance finds a way, the
    /// block cuts the goal off; `budget_exhausted`: the 45 s / expansion budget).
    pub outcomes: std::collections::BTreeMap<&'static str, usize>,
    /// Median D* Lite expansions of a repair.
    pub p50_grid_expansions: f64,
    /// Median lattice expansions of a repair.
    pub p50_lattice_expansions: f64,
    /// Repairs that rejoined the withdrawn route (`PlannerParams::repair_rejoin`).
    pub rejoined: usize,
    /// Route cost J of the repair over that of a plain repair (a fresh plan from the
    /// same pose on the same graph, rejoin off; not timed): median and maximum over
    /// the repairs both reached.
    pub cost_over_plain_p50: f64,
    /// Maximum of the same ratio.
    pub cost_over_plain_max: f64,
    /// Seed of the placements.
    pub seed: u64,
    /// Arc length between the repair's start and the block's route sample, m
    /// (`None`: repairs from the plan's start).
    pub lead_m: Option<f64>,
}

/// Everything a repair needs, as it stood after the full plan.
pub(crate) struct Base<'a> {
    /// The map the plan was made on.
    pub map: &'a TerrainMap,
    /// Its query field.
    pub field: &'a QueryField,
    /// The planner after the full plan (graph settled, route retained).
    pub planner: &'a Planner,
    /// The planned route.
    pub route: &'a Route,
    /// The plan's start pose (the repair re-plans from it).
    pub start: Pose,
}

/// An obstruction cell: `c` with the block's top and the OBSTRUCTION flag.
pub(crate) fn obstruct(c: MapCell) -> MapCell {
    MapCell {
        z_upper_m: c.z_support_m + BLOCK_HEIGHT_M,
        flags: c.flags | cell_flags::OBSTRUCTION,
        ..c
    }
}

/// The increment header and cells of the square patch of `pw` × `pw` cells at
/// (`i0`, `j0`) (inside the map), each cell of `map` changed by `edit`.
pub(crate) fn stamp(
    map: &TerrainMap,
    i0: u32,
    j0: u32,
    pw: u32,
    edit: impl Fn(MapCell) -> MapCell,
) -> (MapIncrementHeader, Vec<MapCell>) {
    let g = map.geometry();
    let cells = (j0..j0 + pw)
        .flat_map(|j| (i0..i0 + pw).map(move |i| (i, j)))
        .map(|(i, j)| edit(map.cell(g.index(i, j))))
        .collect();
    let header = MapIncrementHeader {
        patch_i0: i0,
        patch_j0: j0,
        patch_w: pw,
        patch_h: pw,
        ..map.header_template()
    };
    (header, cells)
}

/// The increment header and cells of a block centred at (x, y).
fn block_at(map: &TerrainMap, x: f64, y: f64) -> Option<(MapIncrementHeader, Vec<MapCell>)> {
    let g = map.geometry();
    let r = f64::from(g.resolution_m);
    let pw = ((BLOCK_M / r).round() as u32).clamp(1, g.width.min(g.height));
    let (i0, j0) = g.cell_at(x - 0.5 * BLOCK_M, y - 0.5 * BLOCK_M)?;
    let (i0, j0) = (i0.min(g.width - pw), j0.min(g.height - pw));
    Some(stamp(map, i0, j0, pw, obstruct))
}

/// Runs the bank: `count` blocking placements from `seed`, each repaired on a copy of
/// `base` (field update by `compiler`, not timed: that is costd's work; timed: the
/// planner's `on_field_update` + `repair`). The repair starts at the route sample
/// `lead_m` before the block's sample (the plan's start when that is nearer the
/// start), or at the plan's start with `None`.
///
/// The planner reads the updated field through `view` (plannerd's compact mirror or
/// costd's whole field, `vctp bench plan --view`); building it is not timed.
pub(crate) fn run<V: CostView>(
    base: &Base<'_>,
    compiler: &mut Compiler,
    count: usize,
    seed: u64,
    lead_m: Option<f64>,
    view: &impl Fn(QueryField) -> V,
) -> Result<Distribution> {
    let samples = &base.route.samples;
    let total_m = samples.last().map_or(0.0, |s| s.s_m);
    let eligible: Vec<usize> = (0..samples.len())
        .filter(|&k| {
            samples[k].s_m >= END_CLEARANCE_M && samples[k].s_m <= total_m - END_CLEARANCE_M
        })
        .collect();
    let mut rng = SplitMix64::new(seed);
    let cancel = AtomicBool::new(false);
    let (mut times, mut cpu, mut grid, mut lattice) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut drawn, mut reached, mut rejoined) = (0, 0, 0);
    let mut ratios = Vec::new();
    let mut outcomes = std::collections::BTreeMap::new();
    while times.len() < count && drawn < 4 * count && !eligible.is_empty() {
        drawn += 1;
        let k = eligible[(rng.next_u64() % eligible.len() as u64) as usize];
        let s = &samples[k];
        let off = rng.uniform(-LATERAL_M, LATERAL_M);
        let (x, y) = (s.x_m - off * s.psi_rad.sin(), s.y_m + off * s.psi_rad.cos());
        let Some((header, cells)) = block_at(base.map, x, y) else {
            continue;
        };
        let mut map = base.map.clone();
        let mut field = base.field.clone();
        let changes = map
            .apply(&header, &cells)
            .context("applying a bank block")?;
        let stats = compiler.update(&map, &changes, &mut field)?;
        let field = view(field);
        let obstacles = Obstacles::from_map(&map);
        let from = match lead_m {
            Some(lead) => {
                samples
                    .iter()
                    .rev()
                    .find(|q| q.s_m <= s.s_m - lead)
                    .map_or(base.start, |q| Pose {
                        x_m: q.x_m,
                        y_m: q.y_m,
                        psi_rad: q.psi_rad,
                    })
            }
            None => base.start,
        };
        let mut planner = base.planner.clone();
        let (r, wall, cpu_ms) = timed(|| -> Result<_> {
            let decision = planner.on_field_update(&field, &obstacles, &stats.recomputed_cells)?;
            if decision != RetainDecision::Withdraw {
                return Ok(None);
            }
            Ok(Some(planner.repair(&field, &obstacles, from, &cancel)?))
        });
        let Some(r) = r? else {
            continue;
        };
        times.push(wall);
        cpu.push(cpu_ms);
        if let Some(r) = r {
            tracing::debug!(
                placement = drawn,
                x_m = x,
                y_m = y,
                wall_ms = wall,
                replan_ms = r.elapsed.as_secs_f64() * 1e3,
                guidance_ms = r.guidance_elapsed.as_secs_f64() * 1e3,
                check_ms = r.check_elapsed.as_secs_f64() * 1e3,
                grid_expansions = r.grid_expansions,
                lattice_expansions = r.lattice_expansions,
                rejected = r.rejected_candidates,
                phases = r.search_phases,
                rejoined = r.rejoined,
                outcome = r.outcome.as_str(),
                "bank repair"
            );
            reached += usize::from(r.outcome == Outcome::Reached);
            *outcomes.entry(r.outcome.as_str()).or_insert(0) += 1;
            rejoined += usize::from(r.rejoined);
            grid.push(r.grid_expansions as f64);
            lattice.push(r.lattice_expansions as f64);
            let mut plain = base.planner.clone();
            plain.set_repair_rejoin(false);
            plain.on_field_update(&field, &obstacles, &stats.recomputed_cells)?;
            if let (Some(a), Some(Some(b))) = (
                r.route.as_ref(),
                plain
                    .repair(&field, &obstacles, from, &cancel)?
                    .map(|p| p.route),
            ) {
                ratios.push(a.cost_j / b.cost_j);
            }
        }
    }
    let pct = |v: &[f64], q| ipc_types::stats::percentile(v, q);
    Ok(Distribution {
        n: times.len(),
        p50_ms: pct(&times, 0.5),
        p90_ms: pct(&times, 0.9),
        p99_ms: pct(&times, 0.99),
        max_ms: pct(&times, 1.0),
        cpu_p50_ms: pct(&cpu, 0.5),
        cpu_p90_ms: pct(&cpu, 0.9),
        cpu_p99_ms: pct(&cpu, 0.99),
        cpu_max_ms: pct(&cpu, 1.0),
        drawn,
        reached,
        outcomes,
        p50_grid_expansions: pct(&grid, 0.5),
        p50_lattice_expansions: pct(&lattice, 0.5),
        rejoined,
        cost_over_plain_p50: pct(&ratios, 0.5),
        cost_over_plain_max: pct(&ratios, 1.0),
        seed,
        lead_m,
    })
}

/// Corner inset of the default endpoints: 5 m, or 10 % of the shorter map side if less.
fn inset_m(g: &GridGeometry) -> f64 {
    let (w, h) = g.extent_m();
    (0.1 * w.min(h)).min(5.0)
}

/// The cell nearest (by centre distance) to (x, y) for which `ok(cell)` holds,
/// searched in growing square rings up to a quarter of the map.
fn nearest_cell(g: &GridGeometry, x: f64, y: f64, ok: impl Fn(usize) -> bool) -> Option<usize> {
    let (ci, cj) = g.cell_at(x, y)?;
    let reach = i64::from(g.width.max(g.height) / 4).max(1);
    let mut best: Option<(f64, usize)> = None;
    for ring in 0..=reach {
        for j in i64::from(cj) - ring..=i64::from(cj) + ring {
            for i in i64::from(ci) - ring..=i64::from(ci) + ring {
                let on_ring =
                    (i - i64::from(ci)).abs() == ring || (j - i64::from(cj)).abs() == ring;
                if !on_ring || !g.contains(i, j) {
                    continue;
                }
                let c = g.index(i as u32, j as u32);
                if !ok(c) {
                    continue;
                }
                let (cx, cy) = g.cell_center(i as u32, j as u32);
                let d = (cx - x).hypot(cy - y);
                if best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, c));
                }
            }
        }
        // A cell in ring r is at least (r − 1)·res away; once the best is closer than
        // that, no later ring can beat it.
        if best.is_some_and(|(d, _)| d < ring as f64 * f64::from(g.resolution_m)) {
            break;
        }
    }
    best.map(|(_, c)| c)
}

/// Default endpoints: the start at the admissible cell centre nearest to the point
/// [`inset_m`] in from the lower-left corner, heading at the admissible heading bin
/// nearest to the direction of the goal; the goal at the cell centre nearest to the
/// point as far in from the upper-right corner that has an admissible heading bin.
pub(crate) fn corner_endpoints(field: &QueryField) -> Option<(Pose, (f64, f64))> {
    let g = *field.geometry();
    let (w, h) = g.extent_m();
    let d = inset_m(&g);
    let (sx, sy) = (g.origin_x_m + d, g.origin_y_m + d);
    let (gx, gy) = (g.origin_x_m + w - d, g.origin_y_m + h - d);
    let any = |c: usize| Heading::ALL.iter().any(|&hh| field.k(c, hh).is_some());
    let goal = nearest_cell(&g, gx, gy, any)?;
    let start = nearest_cell(&g, sx, sy, any)?;
    let centre = |c: usize| {
        let (i, j) = g.cell_of(c);
        g.cell_center(i, j)
    };
    let (sx, sy) = centre(start);
    let (gx, gy) = centre(goal);
    let toward = (gy - sy).atan2(gx - sx);
    let heading = Heading::ALL
        .into_iter()
        .filter(|&hh| field.k(start, hh).is_some())
        .min_by(|a, b| {
            let da = (a.psi_rad() - toward).sin().abs() + (1.0 - (a.psi_rad() - toward).cos());
            let db = (b.psi_rad() - toward).sin().abs() + (1.0 - (b.psi_rad() - toward).cos());
            da.total_cmp(&db)
        })?;
    Some((
        Pose {
            x_m: sx,
            y_m: sy,
            psi_rad: heading.psi_rad(),
        },
        (gx, gy),
    ))
}
