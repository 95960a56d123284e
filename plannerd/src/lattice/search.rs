//! Vehicle-state lattice search over (x, y, ψ, d) (SPEC §6, paper Eq. 4).
//!
//! Weighted A* (ε = `heuristic_weight`, default 1) with the D* Lite cost-to-go of the
//! state's cell as heuristic, settled on demand. The D* Lite edge price (length × mean
//! endpoint K, cheapest admissible direction) is close to, but not a strict lower
//! bound on, the lattice's ∫K ds along a primitive (a lattice arc may cross cells and
//! heading bins the grid edge does not, and the goal is reached within a tolerance),
//! so the heuristic is treated as near-admissible: the search keeps a closed set
//! without re-opening and does not claim optimality (the paper makes no such claim
//! either). Ties are broken by state index, so the search is deterministic.
//!
//! Successors: the six primitives of the state's body heading; a primitive whose
//! direction differs from the state's adds the gear change penalty L_g. A primitive
//! is rejected if any K sample leaves the grid or enters an inadmissible pair, or if
//! the conservative swept-rectangle check finds an obstruction. A candidate route
//! reaching the goal tolerance is checked again as a whole by the fine checker; if it
//! fails, that goal state is discarded and the search resumes within its budget.

use crate::check::{self, Obstacles};
use crate::dstar::{DStarLite, DStarStop, EdgeCosts};
use crate::lattice::{Direction, PrimitiveSet};
use crate::params::PlannerParams;
use crate::planner::Pose;
use crate::route::{Route, RouteStep};
use costd::QueryField;
use mapper::{Heading, Policy, VehicleParams};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Why the lattice search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchStop {
    /// A checked route reached the goal tolerance.
    Reached,
    /// The open list ran empty.
    Exhausted,
    /// The vehicle-state or coarse expansion budget ran out.
    Budget,
    /// The wall-time budget ran out.
    Time,
    /// The cancel flag was raised.
    Cancelled,
}

/// Result of one lattice search.
#[derive(Debug, Clone)]
pub struct SearchResult {
    /// Why it stopped.
    pub stop: SearchStop,
    /// The route: to the goal when reached, else to the best state (if not the start).
    pub route: Option<Route>,
    /// Vehicle-state expansions.
    pub expansions: u64,
    /// Candidate routes rejected by the whole-route check.
    pub rejected_candidates: u32,
}

/// Everything the search reads.
pub struct SearchInputs<'a, E: EdgeCosts> {
    /// Query field.
    pub field: &'a QueryField,
    /// Obstruction layer.
    pub obstacles: &'a Obstacles,
    /// Precomputed primitives.
    pub prims: &'a PrimitiveSet,
    /// D* Lite edge prices over `field`.
    pub edges: &'a E,
    /// Distance from each cell to Π_g, m.
    pub guidance_distance_m: &'a [f32],
    /// Vehicle (for the whole-route check).
    pub vehicle: &'a VehicleParams,
    /// Policy (for the whole-route check).
    pub policy: &'a Policy,
    /// Parameters.
    pub params: &'a PlannerParams,
    /// Cancel flag.
    pub cancel: &'a AtomicBool,
    /// Wall-clock start of the query (the time budget counts from here).
    pub started: Instant,
    /// The requested start pose (recorded in candidate routes, whose first pose the
    /// fine checker compares with it).
    pub start: Pose,
}

const NONE: u32 = u32::MAX;

/// Reusable per-state arrays (allocated once per grid size).
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    stamp: Vec<u32>,
    gen: u32,
    g: Vec<f64>,
    parent: Vec<u32>,
    parent_prim: Vec<u8>,
    closed: Vec<bool>,
    h_stamp: Vec<u32>,
    h: Vec<f64>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
}

impl Workspace {
    fn reset(&mut self, cells: usize) {
        let n = cells * 16;
        if self.stamp.len() != n {
            self.stamp = vec![0; n];
            self.g = vec![f64::INFINITY; n];
            self.parent = vec![NONE; n];
            self.parent_prim = vec![0; n];
            self.closed = vec![false; n];
            self.h_stamp = vec![0; cells];
            self.h = vec![0.0; cells];
            self.gen = 0;
        }
        self.gen = self.gen.wrapping_add(1);
        if self.gen == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.h_stamp.iter_mut().for_each(|s| *s = 0);
            self.gen = 1;
        }
        self.heap.clear();
    }

    #[inline]
    fn touch(&mut self, s: usize) {
        if self.stamp[s] != self.gen {
            self.stamp[s] = self.gen;
            self.g[s] = f64::INFINITY;
            self.parent[s] = NONE;
            self.closed[s] = false;
        }
    }
}

#[inline]
fn state(cell: usize, h: Heading, d: Direction) -> usize {
    (cell * 8 + h.index()) * 2 + d.index()
}

#[inline]
fn unpack(s: usize) -> (usize, Heading, Direction) {
    let d = if s % 2 == 0 {
        Direction::Forward
    } else {
        Direction::Reverse
    };
    (s / 16, Heading::new(((s / 2) % 8) as u8), d)
}

fn heuristic<E: EdgeCosts>(
    ws: &mut Workspace,
    dstar: &mut DStarLite,
    edges: &E,
    cell: usize,
    budget: u64,
) -> Result<f64, DStarStop> {
    if ws.h_stamp[cell] != ws.gen {
        ws.h[cell] = dstar.cost_to_go(cell, edges, budget)?;
        ws.h_stamp[cell] = ws.gen;
    }
    Ok(ws.h[cell])
}

fn reconstruct(ws: &Workspace, mut s: usize) -> Vec<RouteStep> {
    let mut steps = Vec::new();
    while ws.parent[s] != NONE {
        let p = ws.parent[s] as usize;
        let (cell, h, _) = unpack(p);
        steps.push(RouteStep {
            cell: cell as u32,
            start: h,
            prim: ws.parent_prim[s],
        });
        s = p;
    }
    steps.reverse();
    steps
}

/// Runs the search from (start cell, body heading) towards `goal_xy_m`.
pub fn search<E: EdgeCosts>(
    inp: &SearchInputs<'_, E>,
    dstar: &mut DStarLite,
    ws: &mut Workspace,
    start_cell: usize,
    start_heading: Heading,
    goal_xy_m: (f64, f64),
    coarse_budget: u64,
) -> SearchResult {
    let geo = *inp.field.geometry();
    let (w, hgt) = (i64::from(geo.width), i64::from(geo.height));
    ws.reset(geo.len());
    let p = inp.params;
    let eps = p.heuristic_weight;
    let tol2 = p.goal_tolerance_m * p.goal_tolerance_m;
    let goal_d2 = |cell: usize| {
        let (i, j) = geo.cell_of(cell);
        let (x, y) = geo.cell_center(i, j);
        (x - goal_xy_m.0).powi(2) + (y - goal_xy_m.1).powi(2)
    };
    let mut result = SearchResult {
        stop: SearchStop::Exhausted,
        route: None,
        expansions: 0,
        rejected_candidates: 0,
    };
    let h0 = match heuristic(ws, dstar, inp.edges, start_cell, coarse_budget) {
        Ok(h) => h,
        Err(DStarStop::Budget) => {
            result.stop = SearchStop::Budget;
            return result;
        }
    };
    if !h0.is_finite() {
        return result;
    }
    for d in [Direction::Forward, Direction::Reverse] {
        let s = state(start_cell, start_heading, d);
        ws.touch(s);
        ws.g[s] = 0.0;
        ws.heap.push(Reverse(((eps * h0).to_bits(), s as u32)));
    }
    let mut best = (
        goal_d2(start_cell),
        state(start_cell, start_heading, Direction::Forward),
    );
    while let Some(Reverse((_, s32))) = ws.heap.pop() {
        let s = s32 as usize;
        if ws.closed[s] {
            continue;
        }
        ws.closed[s] = true;
        let (cell, h, d) = unpack(s);
        let d2 = goal_d2(cell);
        if d2 <= tol2 {
            let steps = reconstruct(ws, s);
            let route = if steps.is_empty() {
                let (i, j) = geo.cell_of(cell);
                let (x, y) = geo.cell_center(i, j);
                Route::stationary(x, y, h.psi_rad())
            } else {
                Route::from_steps(steps, inp.prims, &geo, ws.g[s])
            }
            .with_requested_start(inp.start);
            let v = check::fine_check(
                &route,
                inp.prims,
                inp.field,
                inp.obstacles,
                inp.vehicle,
                inp.policy,
                p.check_spacing_m,
                p.check_angle_rad,
            );
            if v.is_clear() {
                result.stop = SearchStop::Reached;
                result.route = Some(route);
                return result;
            }
            result.rejected_candidates += 1;
            continue;
        }
        if d2 < best.0 {
            best = (d2, s);
        }
        if result.expansions >= p.lattice_expansions {
            result.stop = SearchStop::Budget;
            break;
        }
        if result.expansions % 256 == 0 {
            if inp.cancel.load(Ordering::Relaxed) {
                result.stop = SearchStop::Cancelled;
                break;
            }
            if inp.started.elapsed() > p.time_budget {
                result.stop = SearchStop::Time;
                break;
            }
        }
        result.expansions += 1;
        let gs = ws.g[s];
        let (ci, cj) = (cell as i64 % w, cell as i64 / w);
        for (k, prim) in inp.prims.from_heading(h).iter().enumerate() {
            let (ei, ej) = (ci + i64::from(prim.end_di), cj + i64::from(prim.end_dj));
            if !(ei >= 0 && ej >= 0 && ei < w && ej < hgt) {
                continue;
            }
            let end_cell = (ej * w + ei) as usize;
            let t = state(end_cell, prim.end, prim.dir);
            ws.touch(t);
            if ws.closed[t] {
                continue;
            }
            let Some(kint) = check::primitive_k_integral(inp.field, prim, ci, cj) else {
                continue;
            };
            let m = match prim.dir {
                Direction::Forward => 1.0,
                Direction::Reverse => p.reverse_multiplier,
            };
            let gear = if prim.dir != d {
                p.gear_change_penalty_m
            } else {
                0.0
            };
            let guide = p.guidance_weight * f64::from(inp.guidance_distance_m[end_cell]);
            let cost = m * kint + gear + if guide.is_finite() { guide } else { 0.0 };
            let g_new = gs + cost;
            if g_new >= ws.g[t] {
                continue;
            }
            if !check::primitive_clear(inp.obstacles, prim, ci, cj) {
                continue;
            }
            let ht = match heuristic(ws, dstar, inp.edges, end_cell, coarse_budget) {
                Ok(x) => x,
                Err(DStarStop::Budget) => {
                    result.stop = SearchStop::Budget;
                    return finish(result, ws, best, inp, &geo, start_cell);
                }
            };
            if !ht.is_finite() {
                continue;
            }
            ws.g[t] = g_new;
            ws.parent[t] = s as u32;
            ws.parent_prim[t] = k as u8;
            ws.heap
                .push(Reverse(((g_new + eps * ht).to_bits(), t as u32)));
        }
    }
    finish(result, ws, best, inp, &geo, start_cell)
}

fn finish<E: EdgeCosts>(
    mut result: SearchResult,
    ws: &Workspace,
    best: (f64, usize),
    inp: &SearchInputs<'_, E>,
    geo: &mapper::GridGeometry,
    start_cell: usize,
) -> SearchResult {
    let (cell, ..) = unpack(best.1);
    if cell != start_cell {
        let steps = reconstruct(ws, best.1);
        let route =
            Route::from_steps(steps, inp.prims, geo, ws.g[best.1]).with_requested_start(inp.start);
        let v = check::fine_check(
            &route,
            inp.prims,
            inp.field,
            inp.obstacles,
            inp.vehicle,
            inp.policy,
            inp.params.check_spacing_m,
            inp.params.check_angle_rad,
        );
        if v.is_clear() {
            result.route = Some(route);
        }
    }
    result
}
