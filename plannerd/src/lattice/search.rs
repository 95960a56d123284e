//! Vehicle-state lattice search over (x, y, ψ, d) (docs/design.md §6, paper Eq. 4).
//!
//! Weighted A* with the D* Lite cost-to-go of the state's cell as heuristic, in the
//! phases of the flood schedule; near-admissible, so a closed set without re-opening
//! and no claim of optimality; ties broken by state index (deterministic). Successors
//! are the six primitives of the state's body heading. The search is seeded by start
//! connections from the exact pose and ends by analytic goal connections, with the
//! goal tolerance as fallback; a candidate route is accepted only when the fine
//! checker passes it whole, else the search resumes within its budget. The rules in
//! full: docs/design.md §6, "The lattice search's rules".

use super::candidate::{self, Prefix, PrefixMemo, SuffixTable, Then};
use crate::check::{self, Obstacles};
use crate::dstar::{DStarLite, DStarStop, EdgeCosts};
use crate::field::CostView;
use crate::lattice::{connect_point, connect_pose, Connector, Direction, PrimitiveSet};
use crate::params::PlannerParams;
use crate::path_distance::PathDistance;
use crate::planner::Pose;
use crate::route::{Route, RouteStep};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::hash::BuildHasherDefault;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use terrain::GridGeometry;
use terrain::QueryField;
use terrain::{Heading, Policy, VehicleParams};

/// Why the lattice search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SearchStop {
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

impl From<DStarStop> for SearchStop {
    /// Why the lattice search stops when its heuristic (the on-demand D* Lite
    /// settlement) could not be answered.
    fn from(stop: DStarStop) -> Self {
        match stop {
            DStarStop::Budget => SearchStop::Budget,
            DStarStop::Cancelled => SearchStop::Cancelled,
        }
    }
}

/// Result of one lattice search.
#[derive(Debug, Clone)]
pub(crate) struct SearchResult {
    /// Why it stopped.
    pub stop: SearchStop,
    /// The route: to the goal when reached, else to the best state (if not the start).
    pub route: Option<Route>,
    /// Vehicle-state expansions.
    pub expansions: u64,
    /// Candidate routes rejected by the whole-route check.
    pub rejected_candidates: u32,
    /// Heuristic-weight changes of the flood schedule (0: the search finished in its
    /// first phase, 1: in the weighted phase, 2: in the restarted plain search).
    pub phases: u8,
    /// Whether the route ends by rejoining [`SearchInputs::rejoin`].
    pub rejoined: bool,
    /// Wall time spent in whole-route checks of candidate routes.
    pub check_elapsed: std::time::Duration,
}

/// Re-keys the open list with weight `eps` (g and the cached heuristic of each
/// entry's cell; closed entries are dropped).
fn rekey(ws: &mut Workspace, eps: f64) {
    let old = std::mem::take(&mut ws.heap);
    let mut v = old.into_vec();
    v.retain_mut(|Reverse((key, s))| {
        let r = ws.rec(*s as usize);
        if r.closed {
            return false;
        }
        let (cell, ..) = unpack(*s as usize);
        let h = ws.h.get(&(cell as u32)).copied().unwrap_or(0.0);
        *key = (r.g + eps * h).to_bits();
        true
    });
    ws.heap = BinaryHeap::from(v);
}

/// Everything the search reads.
pub(crate) struct SearchInputs<'a, E: EdgeCosts, F: CostView + ?Sized = QueryField> {
    /// Query field.
    pub field: &'a F,
    /// Obstruction layer.
    pub obstacles: &'a Obstacles,
    /// Precomputed primitives.
    pub prims: &'a PrimitiveSet,
    /// D* Lite edge prices over `field`.
    pub edges: &'a E,
    /// Distance from each cell to Π_g, m (on demand).
    pub guidance_distance_m: &'a PathDistance,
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
    /// A withdrawn route towards the same goal: the search also ends at the first
    /// expanded state of it beyond its last blocked step whose continuation passes
    /// the whole-route check (docs/design.md §6, `PlannerParams::repair_rejoin`).
    pub rejoin: Option<&'a Route>,
}

const NONE: u32 = u32::MAX;

/// The search record of one touched vehicle state.
#[derive(Debug, Clone, Copy)]
struct Rec {
    g: f64,
    parent: u32,
    parent_prim: u8,
    closed: bool,
}

const UNTOUCHED: Rec = Rec {
    g: f64::INFINITY,
    parent: NONE,
    parent_prim: 0,
    closed: false,
};

/// A multiplicative (Fibonacci) hash of the u32 state and cell keys: the keys are
/// dense small integers, so one odd multiply spreads them; not for untrusted keys
/// (the keys come from the search itself).
#[derive(Debug, Clone, Copy, Default)]
struct KeyHasher(u64);

impl std::hash::Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u32(&mut self, x: u32) {
        self.0 = (self.0 ^ u64::from(x)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

type KeyMap<V> = HashMap<u32, V, BuildHasherDefault<KeyHasher>>;

/// Reusable search state: records of the touched vehicle states and the cached
/// heuristic of the touched cells, in hash maps (ours, docs/decisions.md: a search
/// touches tens of thousands of the map's 16 states per cell, so dense per-state
/// arrays — 288 bytes per cell — would dominate the planner's memory). Cleared, not
/// freed, between queries.
#[derive(Debug, Clone, Default)]
pub(crate) struct Workspace {
    recs: KeyMap<Rec>,
    h: KeyMap<f64>,
    /// The distance from Π_g of the touched cells (`PathDistance::at`, asked for
    /// every successor; a pure function of the cell within a query).
    guide_m: KeyMap<f32>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    /// Seed states with their start connection (`None`: the state is the start).
    seeds: Vec<(u32, Option<Connector>)>,
}

impl Workspace {
    fn reset(&mut self) {
        self.recs.clear();
        self.h.clear();
        self.guide_m.clear();
        self.heap.clear();
        self.seeds.clear();
    }

    #[inline]
    fn rec(&self, s: usize) -> Rec {
        self.recs.get(&(s as u32)).copied().unwrap_or(UNTOUCHED)
    }

    #[inline]
    fn rec_mut(&mut self, s: usize) -> &mut Rec {
        self.recs.entry(s as u32).or_insert(UNTOUCHED)
    }

    /// Heap bytes held (approximate for the hash maps: entries plus one control
    /// byte per bucket).
    pub(crate) fn heap_bytes(&self) -> usize {
        self.recs.capacity() * (std::mem::size_of::<(u32, Rec)>() + 1)
            + self.h.capacity() * (std::mem::size_of::<(u32, f64)>() + 1)
            + self.guide_m.capacity() * (std::mem::size_of::<(u32, f32)>() + 1)
            + self.heap.capacity() * std::mem::size_of::<Reverse<(u64, u32)>>()
            + self.seeds.capacity() * std::mem::size_of::<(u32, Option<Connector>)>()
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
    if let Some(&h) = ws.h.get(&(cell as u32)) {
        return Ok(h);
    }
    let h = dstar.cost_to_go(cell, edges, budget)?;
    ws.h.insert(cell as u32, h);
    Ok(h)
}

/// The primitive steps from the seed state to `s`, and that seed state.
fn reconstruct(ws: &Workspace, mut s: usize) -> (usize, Vec<RouteStep>) {
    let mut steps = Vec::new();
    while ws.rec(s).parent != NONE {
        let r = ws.rec(s);
        let p = r.parent as usize;
        let (cell, h, _) = unpack(p);
        steps.push(RouteStep {
            cell: cell as u32,
            start: h,
            prim: r.parent_prim,
        });
        s = p;
    }
    steps.reverse();
    (s, steps)
}

/// Distance below which a route end counts as the goal position itself, m.
pub const EXACT_GOAL_M: f64 = 0.05;

pub(super) fn travel_m(p: &PlannerParams, d: Direction) -> f64 {
    match d {
        Direction::Forward => 1.0,
        Direction::Reverse => p.reverse_multiplier,
    }
}

/// Search-wide read-only context for building and checking candidate routes.
struct Ctx<'a, 'b, E: EdgeCosts, F: CostView + ?Sized> {
    inp: &'a SearchInputs<'b, E, F>,
    geo: GridGeometry,
    goal: (f64, f64),
    /// Wall time spent in [`Ctx::clear`] so far.
    checked: &'a std::cell::Cell<std::time::Duration>,
}

impl<E: EdgeCosts, F: CostView + ?Sized> Ctx<'_, '_, E, F> {
    /// The route to state `s` (from its seed's start connection), with `tail`.
    fn route_to(&self, ws: &Workspace, s: usize, tail: Option<Connector>, extra: f64) -> Route {
        self.route_via(ws, s, &[], tail, extra)
    }

    /// The route to state `s`, then the primitive steps `then` and `tail`.
    fn route_via(
        &self,
        ws: &Workspace,
        s: usize,
        then: &[RouteStep],
        tail: Option<Connector>,
        extra: f64,
    ) -> Route {
        let (root, mut steps) = reconstruct(ws, s);
        steps.extend_from_slice(then);
        let head = ws
            .seeds
            .iter()
            .find(|(st, _)| *st as usize == root)
            .and_then(|(_, c)| c.clone());
        Route::assemble(
            head,
            steps,
            tail,
            self.inp.prims,
            &self.geo,
            ws.rec(s).g + extra,
        )
        .with_requested_start(self.inp.start)
    }

    fn clear(&self, route: &Route) -> bool {
        let t0 = Instant::now();
        let clear = self.fine_check(route);
        self.checked.set(self.checked.get() + t0.elapsed());
        clear
    }

    /// `f`, timed as a check.
    fn timed<T>(&self, f: impl FnOnce() -> T) -> T {
        let t0 = Instant::now();
        let out = f();
        self.checked.set(self.checked.get() + t0.elapsed());
        out
    }

    /// The candidate at closed state `s` followed by `then`: `build()` when the
    /// memoised segment checks ([`candidate`](super::candidate)) and then the
    /// whole-route fine checker pass it (the segment checks alone reject; the
    /// verdicts are the whole-route checker's).
    fn candidate(
        &self,
        ws: &Workspace,
        memo: &mut PrefixMemo,
        s: usize,
        then: Then,
        build: impl FnOnce() -> Route,
    ) -> Option<Route> {
        let prefix = self.prefix(ws, memo, s);
        if candidate::verdict(prefix, then) == Some(false) {
            return None;
        }
        let route = build();
        self.clear(&route).then_some(route)
    }

    /// The memoised verdict on the path to closed state `s`, timed as a check.
    fn prefix(&self, ws: &Workspace, memo: &mut PrefixMemo, s: usize) -> Prefix {
        self.timed(|| {
            memo.prefix(
                s as u32,
                |t| {
                    let r = ws.rec(t as usize);
                    (r.parent != NONE).then(|| {
                        let (cell, h, _) = unpack(r.parent as usize);
                        let step = RouteStep {
                            cell: cell as u32,
                            start: h,
                            prim: r.parent_prim,
                        };
                        (r.parent, step)
                    })
                },
                |t| {
                    ws.seeds
                        .iter()
                        .find(|(st, _)| *st == t)
                        .and_then(|(_, c)| c.as_ref())
                },
                &self.fine_inputs(),
                self.inp.start,
            )
        })
    }

    fn fine_check(&self, route: &Route) -> bool {
        check::fine_clear(route, &self.fine_inputs())
    }

    fn fine_inputs(&self) -> check::FineInputs<'_, F> {
        let i = self.inp;
        check::FineInputs {
            prims: i.prims,
            field: i.field,
            obstacles: i.obstacles,
            vehicle: i.vehicle,
            policy: i.policy,
            spacing_m: i.params.check_spacing_m,
            angle_rad: i.params.check_angle_rad,
        }
    }

    /// Final connections from body pose `from` (driven last in `dir`, if any) to the
    /// goal that pass the primitive checks, own direction first: (connector, cost).
    fn finals(&self, from: (f64, f64, f64), dir: Option<Direction>) -> Vec<(Connector, f64)> {
        let p = self.inp.params;
        let mut dirs = vec![Direction::Forward, Direction::Reverse];
        if dir == Some(Direction::Reverse) {
            dirs.reverse();
        }
        dirs.into_iter()
            .filter_map(|d| {
                let c = connect_point(
                    from,
                    self.goal,
                    d,
                    self.inp.vehicle.turning_radius_m,
                    p.analytic_max_turn_rad,
                )?;
                let k = check::connector_accepted(
                    self.inp.field,
                    self.inp.obstacles,
                    self.inp.prims,
                    &c,
                )?;
                let gear = if dir.is_some_and(|x| x != d) {
                    p.gear_change_penalty_m
                } else {
                    0.0
                };
                Some((c, travel_m(p, d) * k + gear))
            })
            .collect()
    }
}

/// The cell D* Lite's heuristic should be measured from for a query from
/// `start_cell` at `start_heading`: the farthest cell a reverse start connection may
/// reach (`start_connect_m` behind the start along the heading bin, inside the grid).
/// The search seeds states up to there and asks their cost-to-go at once; settling a
/// cell behind the heuristic's focus costs a whole band of expansions per cell, one
/// at the focus costs none, and the cells ahead of it (the start, the forward seeds,
/// the route) lie inside the settled region anyway. Only the expansion order
/// changes: the settled cost-to-go, hence Π_g and the routes, are the same.
pub(crate) fn seed_focus(
    geo: &GridGeometry,
    start_cell: usize,
    start_heading: Heading,
    p: &PlannerParams,
) -> usize {
    let (i0, j0) = geo.cell_of(start_cell);
    seed_line(geo, (i0, j0), start_heading.opposite(), p)
        .1
        .last()
        .map_or(start_cell, |(i, j)| geo.index(i, j))
}

/// The cells a start connection may end in: from cell `(i0, j0)` along `travel`'s
/// grid step, one step after another up to `start_connect_m`, while inside the grid;
/// with the step's length, m.
fn seed_line<'g>(
    geo: &'g GridGeometry,
    (i0, j0): (u32, u32),
    travel: Heading,
    p: &PlannerParams,
) -> (f64, impl Iterator<Item = (u32, u32)> + 'g) {
    let (di, dj) = travel.grid_step();
    let step_m = f64::from(geo.resolution_m) * f64::from(di * di + dj * dj).sqrt();
    let kmax = (p.start_connect_m / step_m).floor().max(1.0) as i64;
    let cells = (1..=kmax)
        .map(move |k| {
            (
                i64::from(i0) + k * i64::from(di),
                i64::from(j0) + k * i64::from(dj),
            )
        })
        .take_while(|&(ti, tj)| geo.contains(ti, tj))
        .map(|(ti, tj)| (ti as u32, tj as u32));
    (step_m, cells)
}

/// Seeds the open list: start connections from the exact start pose to lattice
/// states along the nearest heading bin, or the start state itself when the pose is
/// a lattice pose or no connection is admissible.
fn seed<E: EdgeCosts, F: CostView + ?Sized>(
    ctx: &Ctx<'_, '_, E, F>,
    ws: &mut Workspace,
    start_cell: usize,
    start_heading: Heading,
) {
    let inp = ctx.inp;
    let p = inp.params;
    let geo = &ctx.geo;
    let st = inp.start;
    let (i0, j0) = geo.cell_of(start_cell);
    let (cx, cy) = geo.cell_center(i0, j0);
    // Within 1e-6 m (cell centres carry the f32 resolution's rounding) and 1e-9 rad.
    let on_lattice = (st.x_m - cx).hypot(st.y_m - cy) <= 1e-6
        && (st.psi_rad - start_heading.psi_rad()).sin().abs() <= 1e-9
        && (st.psi_rad - start_heading.psi_rad()).cos() > 0.0;
    let mut seeds: Vec<(usize, f64, Option<Connector>)> = Vec::new();
    if !on_lattice {
        let from = (st.x_m, st.y_m, st.psi_rad);
        for d in [Direction::Forward, Direction::Reverse] {
            let travel = match d {
                Direction::Forward => start_heading,
                Direction::Reverse => start_heading.opposite(),
            };
            let (step_m, line) = seed_line(geo, (i0, j0), travel, p);
            for (ti, tj) in line {
                let cell = geo.index(ti, tj);
                let (tx, ty) = geo.cell_center(ti, tj);
                let chord = (tx - st.x_m).hypot(ty - st.y_m);
                let Some(c) = connect_pose(
                    from,
                    (tx, ty, start_heading.psi_rad()),
                    d,
                    inp.vehicle.turning_radius_m,
                ) else {
                    continue;
                };
                // No loops: a connection much longer than its chord is not a start
                // manoeuvre.
                if c.length_m() > chord + 0.5 * step_m + 0.25 {
                    continue;
                }
                let Some(kint) = check::connector_accepted(inp.field, inp.obstacles, inp.prims, &c)
                else {
                    continue;
                };
                let guide = p.guidance_weight * f64::from(inp.guidance_distance_m.at(cell));
                let g = travel_m(p, d) * kint + if guide.is_finite() { guide } else { 0.0 };
                seeds.push((state(cell, start_heading, d), g, Some(c)));
            }
        }
    }
    if seeds.is_empty() {
        for d in [Direction::Forward, Direction::Reverse] {
            seeds.push((state(start_cell, start_heading, d), 0.0, None));
        }
    }
    for (s, g, c) in seeds {
        let r = ws.rec_mut(s);
        if g < r.g {
            r.g = g;
            r.parent = NONE;
            ws.seeds.retain(|(x, _)| *x as usize != s);
            ws.seeds.push((s as u32, c));
        }
    }
}

/// Pushes the seed states onto the open list with key g + `eps`·h.
fn push_seeds<E: EdgeCosts>(
    ws: &mut Workspace,
    dstar: &mut DStarLite,
    edges: &E,
    eps: f64,
    budget: u64,
) -> Result<(), DStarStop> {
    for k in 0..ws.seeds.len() {
        let s = ws.seeds[k].0 as usize;
        let (cell, ..) = unpack(s);
        let h = heuristic(ws, dstar, edges, cell, budget)?;
        if h.is_finite() {
            ws.heap
                .push(Reverse(((ws.rec(s).g + eps * h).to_bits(), s as u32)));
        }
    }
    Ok(())
}

/// Runs the search from the exact start pose `inp.start` (whose cell and nearest
/// heading bin are `start_cell`, `start_heading`) towards `goal_xy_m`.
pub(crate) fn search<E: EdgeCosts, F: CostView + ?Sized>(
    inp: &SearchInputs<'_, E, F>,
    dstar: &mut DStarLite,
    ws: &mut Workspace,
    start_cell: usize,
    start_heading: Heading,
    goal_xy_m: (f64, f64),
    coarse_budget: u64,
) -> SearchResult {
    let checked = std::cell::Cell::new(std::time::Duration::ZERO);
    let mut r = search_timed(
        inp,
        dstar,
        ws,
        (start_cell, start_heading),
        goal_xy_m,
        coarse_budget,
        &checked,
    );
    if r.stop == SearchStop::Reached && !r.rejoined {
        if let Some(route) = r.route.take() {
            let t0 = Instant::now();
            let (route, _tries) = super::shortcut::shortcut(inp, goal_xy_m, route);
            checked.set(checked.get() + t0.elapsed());
            r.route = Some(route);
        }
    }
    r.check_elapsed = checked.get();
    r
}

/// [`search`], adding the time of whole-route checks to `checked`.
fn search_timed<E: EdgeCosts, F: CostView + ?Sized>(
    inp: &SearchInputs<'_, E, F>,
    dstar: &mut DStarLite,
    ws: &mut Workspace,
    (start_cell, start_heading): (usize, Heading),
    goal_xy_m: (f64, f64),
    coarse_budget: u64,
    checked: &std::cell::Cell<std::time::Duration>,
) -> SearchResult {
    let geo = *inp.field.geometry();
    let (w, hgt) = (i64::from(geo.width), i64::from(geo.height));
    ws.reset();
    let p = inp.params;
    let mut eps = p.heuristic_weight;
    // Phase boundaries (expansion counts) of the flood schedule: ε, then the flood
    // weight, then ε again (docs/design.md §6).
    let flood_on = p.flood_heuristic_weight != eps;
    let to_flood = p.flood_after_expansions;
    let from_flood = to_flood.saturating_add(p.flood_expansions);
    let ctx = Ctx {
        inp,
        geo,
        goal: goal_xy_m,
        checked,
    };
    let goal_d = |x: f64, y: f64| (x - goal_xy_m.0).hypot(y - goal_xy_m.1);
    let centre = |cell: usize| {
        let (i, j) = geo.cell_of(cell);
        geo.cell_center(i, j)
    };
    let mut result = SearchResult {
        stop: SearchStop::Exhausted,
        route: None,
        expansions: 0,
        rejected_candidates: 0,
        phases: 0,
        rejoined: false,
        check_elapsed: std::time::Duration::ZERO,
    };
    // An exact final connection needs an admissible pair at the goal's cell.
    let exact_possible = geo.cell_at(goal_xy_m.0, goal_xy_m.1).is_some_and(|(i, j)| {
        let c = geo.index(i, j);
        Heading::ALL.iter().any(|&h| inp.field.k(c, h).is_some())
    });
    let st = inp.start;
    let d_start = goal_d(st.x_m, st.y_m);
    // The fallback: the best checked route within the goal tolerance (end distance).
    let mut fallback: Option<(f64, Route)> = None;
    let mut deadline = u64::MAX;
    if d_start <= p.goal_tolerance_m {
        let still = Route::stationary(st.x_m, st.y_m, st.psi_rad).with_requested_start(inp.start);
        if d_start <= EXACT_GOAL_M {
            result.stop = SearchStop::Reached;
            result.route = Some(still);
            return result;
        }
        fallback = Some((d_start, still));
        deadline = p.exact_goal_expansions;
    }
    if exact_possible && d_start <= p.analytic_radius_m {
        for (c, cost) in ctx.finals((st.x_m, st.y_m, st.psi_rad), None) {
            let route = Route::assemble(None, Vec::new(), Some(c), inp.prims, &geo, cost)
                .with_requested_start(inp.start);
            if ctx.clear(&route) {
                result.stop = SearchStop::Reached;
                result.route = Some(route);
                return result;
            }
            result.rejected_candidates += 1;
        }
    }
    let h0 = match heuristic(ws, dstar, inp.edges, start_cell, coarse_budget) {
        Ok(h) => h,
        Err(stop) => {
            result.stop = stop.into();
            return result;
        }
    };
    if !h0.is_finite() {
        result.route = fallback.map(|(_, r)| r);
        if result.route.is_some() {
            result.stop = SearchStop::Reached;
        }
        return result;
    }
    seed(&ctx, ws, start_cell, start_heading);
    if let Err(stop) = push_seeds(ws, dstar, inp.edges, eps, coarse_budget) {
        result.stop = stop.into();
        return result;
    }
    let rejoin = inp
        .rejoin
        .map(|old| super::rejoin::RejoinTable::new(old, inp, (st.x_m, st.y_m)))
        .unwrap_or_default();
    let mut suffix: Option<SuffixTable> = None;
    let mut memo = PrefixMemo::default();
    let mut best = (d_start, NONE as usize);
    while let Some(Reverse((_, s32))) = ws.heap.pop() {
        let s = s32 as usize;
        let r = ws.rec_mut(s);
        if r.closed {
            continue;
        }
        r.closed = true;
        let (cell, h, d) = unpack(s);
        if let (Some(old), Some(join)) = (inp.rejoin, rejoin.at(cell, h)) {
            // The old route's segments are checked once, not again at every join
            // state (same verdicts).
            let suffix = suffix.get_or_insert_with(|| {
                ctx.timed(|| SuffixTable::new(old, &ctx.fine_inputs(), memo.steps()))
            });
            let extra = join.cost_from(d, p);
            let then = suffix.then(join.step);
            let build = || ctx.route_via(ws, s, &old.steps[join.step..], old.tail.clone(), extra);
            if let Some(route) = ctx.candidate(ws, &mut memo, s, then, build) {
                result.stop = SearchStop::Reached;
                result.route = Some(route);
                result.rejoined = true;
                return result;
            }
            result.rejected_candidates += 1;
        }
        let (x, y) = centre(cell);
        let dg = goal_d(x, y);
        if exact_possible && dg <= p.analytic_radius_m {
            let tails = if dg <= 1e-9 {
                vec![None]
            } else {
                ctx.finals((x, y, h.psi_rad()), Some(d))
                    .into_iter()
                    .map(Some)
                    .collect()
            };
            for t in tails {
                let (tail, cost) = t.map_or((None, 0.0), |(c, k)| (Some(c), k));
                let then = match &tail {
                    None => Then::Nothing,
                    Some(c) => ctx.timed(|| Then::connection(c, &ctx.fine_inputs())),
                };
                let build = || ctx.route_to(ws, s, tail.clone(), cost);
                if let Some(route) = ctx.candidate(ws, &mut memo, s, then, build) {
                    result.stop = SearchStop::Reached;
                    result.route = Some(route);
                    return result;
                }
                result.rejected_candidates += 1;
            }
        }
        if dg <= p.goal_tolerance_m
            && fallback
                .as_ref()
                .is_none_or(|(fd, _)| dg <= fd - f64::from(geo.resolution_m))
        {
            let build = || ctx.route_to(ws, s, None, 0.0);
            if let Some(route) = ctx.candidate(ws, &mut memo, s, Then::Nothing, build) {
                if fallback.is_none() {
                    deadline = result.expansions.saturating_add(p.exact_goal_expansions);
                }
                fallback = Some((dg, route));
            } else {
                result.rejected_candidates += 1;
            }
        }
        if fallback.is_some() && result.expansions >= deadline {
            break;
        }
        if dg < best.0 {
            best = (dg, s);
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
        if flood_on && result.expansions == from_flood {
            // The weighted phase did not reach: the plain search again from the
            // start (states the weighted phase closed with a poor g would otherwise
            // stay closed and deepen the flood), unless a tolerance route is held
            // (then its exact-goal deadline ends the search soon, at the first
            // weight). The cached heuristic is kept.
            eps = p.heuristic_weight;
            result.phases += 1;
            if fallback.is_none() {
                ws.recs.clear();
                ws.heap.clear();
                ws.seeds.clear();
                memo.clear();
                seed(&ctx, ws, start_cell, start_heading);
                best = (d_start, NONE as usize);
                result.expansions += 1;
                if let Err(stop) = push_seeds(ws, dstar, inp.edges, eps, coarse_budget) {
                    result.stop = stop.into();
                    return finish(result, ws, best, fallback, &ctx);
                }
                continue;
            }
            rekey(ws, eps);
        } else if flood_on && result.expansions == to_flood {
            eps = p.flood_heuristic_weight;
            rekey(ws, eps);
            result.phases += 1;
        }
        result.expansions += 1;
        // Once a path has failed the fine checker, every expanded state's path is
        // checked (memoised): a failing one has no passing route below it.
        if memo.any_failed() && ctx.prefix(ws, &mut memo, s) == Prefix::Fail {
            continue;
        }
        let gs = ws.rec(s).g;
        let (ci, cj) = (cell as i64 % w, cell as i64 / w);
        for (k, prim) in inp.prims.from_heading(h).iter().enumerate() {
            let (ei, ej) = (ci + i64::from(prim.end_di), cj + i64::from(prim.end_dj));
            if !(ei >= 0 && ej >= 0 && ei < w && ej < hgt) {
                continue;
            }
            let end_cell = (ej * w + ei) as usize;
            let t = state(end_cell, prim.end, prim.dir);
            let mut rt = ws.rec(t);
            if rt.closed {
                // A state closed through a failing path is reopened.
                if !memo.any_failed() || ctx.prefix(ws, &mut memo, t) != Prefix::Fail {
                    continue;
                }
                memo.forget(t as u32);
                *ws.rec_mut(t) = UNTOUCHED;
                rt = UNTOUCHED;
            }
            if memo.bad_step(s as u32, k as u8) {
                continue;
            }
            let Some(kint) = check::primitive_k_integral(inp.field, prim, ci, cj) else {
                continue;
            };
            let gear = if prim.dir != d {
                p.gear_change_penalty_m
            } else {
                0.0
            };
            let d_m = *ws
                .guide_m
                .entry(end_cell as u32)
                .or_insert_with(|| inp.guidance_distance_m.at(end_cell));
            let guide = p.guidance_weight * f64::from(d_m);
            let cost =
                travel_m(p, prim.dir) * kint + gear + if guide.is_finite() { guide } else { 0.0 };
            let g_new = gs + cost;
            if g_new >= rt.g {
                continue;
            }
            if !check::primitive_clear(inp.obstacles, prim, ci, cj) {
                continue;
            }
            let ht = match heuristic(ws, dstar, inp.edges, end_cell, coarse_budget) {
                Ok(x) => x,
                Err(stop) => {
                    result.stop = stop.into();
                    return finish(result, ws, best, fallback, &ctx);
                }
            };
            if !ht.is_finite() {
                continue;
            }
            let r = ws.rec_mut(t);
            r.g = g_new;
            r.parent = s as u32;
            r.parent_prim = k as u8;
            ws.heap
                .push(Reverse(((g_new + eps * ht).to_bits(), t as u32)));
        }
    }
    finish(result, ws, best, fallback, &ctx)
}

/// Ends a search that found no exact route: the tolerance fallback (unless
/// cancelled) is `Reached`; otherwise the checked route to the best state, if any.
fn finish<E: EdgeCosts, F: CostView + ?Sized>(
    mut result: SearchResult,
    ws: &Workspace,
    best: (f64, usize),
    fallback: Option<(f64, Route)>,
    ctx: &Ctx<'_, '_, E, F>,
) -> SearchResult {
    if result.stop != SearchStop::Cancelled {
        if let Some((_, route)) = fallback {
            result.stop = SearchStop::Reached;
            result.route = Some(route);
            return result;
        }
    }
    if best.1 != NONE as usize {
        let route = ctx.route_to(ws, best.1, None, 0.0);
        if ctx.clear(&route) {
            result.route = Some(route);
        }
    }
    result
}
