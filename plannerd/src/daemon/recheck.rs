//! The bounded retained-route check (ours, docs/design.md §6 "Retained route and
//! repair", §6.2): after a cost update only the stretch of the held route whose
//! checked footprint can touch a changed cell is re-checked, with the planner's own
//! checks ([`Planner::route_feasible`]) on that stretch. Each run of consecutive
//! touched segments is checked as its own route (its joins included), with the
//! route's samples re-based to the run's start so the turning check reads the same
//! speeds. Why this gives the full check's verdict, and how generous a segment's
//! footprint box is: docs/design.md §6.2. Pure: no IPC.

use crate::check::Obstacles;
use crate::field::CostView;
use crate::lattice::PrimitiveSet;
use crate::planner::Planner;
use crate::progress::segment_spans;
use crate::route::Route;
use std::ops::Range;
use terrain::{GridGeometry, VehicleParams};

/// An inclusive rectangle of cells (signed: it may reach past the grid).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CellBox {
    /// First column.
    pub i0: i64,
    /// First row.
    pub j0: i64,
    /// Last column (inclusive).
    pub i1: i64,
    /// Last row (inclusive).
    pub j1: i64,
}

impl CellBox {
    /// The cells within `radius_m` of (x_m, y_m), grown by one cell.
    fn around(g: &GridGeometry, x_m: f64, y_m: f64, radius_m: f64) -> Self {
        let r = f64::from(g.resolution_m);
        let fi = |x: f64| (x - g.origin_x_m) / r - 0.5;
        let fj = |y: f64| (y - g.origin_y_m) / r - 0.5;
        Self {
            i0: fi(x_m - radius_m).floor() as i64 - 1,
            j0: fj(y_m - radius_m).floor() as i64 - 1,
            i1: fi(x_m + radius_m).ceil() as i64 + 1,
            j1: fj(y_m + radius_m).ceil() as i64 + 1,
        }
    }

    fn union(self, o: Self) -> Self {
        Self {
            i0: self.i0.min(o.i0),
            j0: self.j0.min(o.j0),
            i1: self.i1.max(o.i1),
            j1: self.j1.max(o.j1),
        }
    }
}

/// The changed cells of an update (row-major indices into the grid), sorted.
#[derive(Debug, Clone)]
pub(crate) struct ChangedCells<'a> {
    width: i64,
    height: i64,
    cells: &'a [u32],
    /// The cells' bounding box (a box that misses it holds none of them).
    bounds: Option<CellBox>,
}

impl<'a> ChangedCells<'a> {
    /// `cells` must be sorted (as [`super::FieldChange::Cells`] is).
    pub(super) fn new(g: &GridGeometry, cells: &'a [u32]) -> Self {
        let width = i64::from(g.width);
        let bounds = cells.iter().fold(None, |b: Option<CellBox>, &c| {
            let (i, j) = (i64::from(c) % width, i64::from(c) / width);
            let one = CellBox {
                i0: i,
                j0: j,
                i1: i,
                j1: j,
            };
            Some(b.map_or(one, |b| b.union(one)))
        });
        Self {
            width,
            height: i64::from(g.height),
            cells,
            bounds,
        }
    }

    /// Whether any changed cell lies in `b`: its overlap with the changed cells' box,
    /// then one binary search per row of the overlap.
    pub(super) fn touches(&self, b: &CellBox) -> bool {
        let (i0, i1) = (b.i0.max(0), b.i1.min(self.width - 1));
        let (j0, j1) = (b.j0.max(0), b.j1.min(self.height - 1));
        if i0 > i1 || j0 > j1 {
            return false;
        }
        let Some(c) = self.bounds else {
            return false;
        };
        let (i0, i1) = (i0.max(c.i0), i1.min(c.i1));
        let (j0, j1) = (j0.max(c.j0), j1.min(c.j1));
        if i0 > i1 || j0 > j1 {
            return false;
        }
        (j0..=j1).any(|j| {
            let lo = j * self.width + i0;
            let hi = j * self.width + i1;
            let k = self.cells.partition_point(|&c| i64::from(c) < lo);
            self.cells.get(k).is_some_and(|&c| i64::from(c) <= hi)
        })
    }
}

/// The largest displacement of any point of the rectangle of half-diagonal `rho_m`
/// between adjacent connector samples (how `check::connector_clear` grows it), m.
fn connector_margin_m(samples: &[crate::lattice::ConnSample], rho_m: f64) -> f64 {
    samples
        .windows(2)
        .map(|w| {
            let dpsi = crate::progress::wrap_rad(w[1].pose.psi_rad - w[0].pose.psi_rad);
            (w[1].s_m - w[0].s_m) + rho_m * dpsi.abs()
        })
        .fold(0.0, f64::max)
}

/// Footprint box of every segment of `route` (start connection, steps, final
/// connection, in that order): the cells any of [`Planner::route_feasible`]'s
/// checks of that segment read.
pub(crate) fn segment_boxes(
    route: &Route,
    prims: &PrimitiveSet,
    g: &GridGeometry,
    vehicle: &VehicleParams,
) -> Vec<CellBox> {
    let r = f64::from(g.resolution_m);
    let pp = prims.params();
    let fine_rho_m = (0.5 * vehicle.body_length_m + vehicle.d_safe_m)
        .hypot(0.5 * vehicle.body_width_m + vehicle.d_safe_m);
    let swept_rho_m = pp.half_length_m.hypot(pp.half_width_m);
    let slack_m = 2.0 * r;
    let connector = |c: &crate::lattice::Connector| {
        let samples = c.samples(pp.straight_spacing_m, pp.arc_spacing_m);
        let m = connector_margin_m(&samples, swept_rho_m);
        let rho = fine_rho_m.max((pp.half_length_m + m).hypot(pp.half_width_m + m));
        let len = c.length_m();
        let mid = c.pose_at(0.5 * len);
        CellBox::around(g, mid.x_m, mid.y_m, 0.5 * len + rho + slack_m)
    };
    let mut boxes = Vec::with_capacity(route.steps.len() + 2);
    if let Some(c) = &route.head {
        boxes.push(connector(c));
    }
    for st in &route.steps {
        let prim = prims.from_heading(st.start).get(usize::from(st.prim));
        let Some(p) = prim.filter(|_| (st.cell as usize) < g.len()) else {
            // Not a valid step: its verdict is "infeasible" whatever changed; a box
            // covering the whole grid makes it checked every time.
            boxes.push(CellBox {
                i0: 0,
                j0: 0,
                i1: i64::from(g.width),
                j1: i64::from(g.height),
            });
            continue;
        };
        let (ci, cj) = g.cell_of(st.cell as usize);
        let (cx, cy) = g.cell_center(ci, cj);
        let len = prims.geometry(p).length_m().max(p.length_m);
        let (mx, my, _) = prims.body_pose_at(p, cx, cy, 0.5 * len);
        let rho = fine_rho_m.max(swept_rho_m);
        let mut b = CellBox::around(g, mx, my, 0.5 * len + rho + slack_m);
        let (ci, cj) = (i64::from(ci), i64::from(cj));
        // Each swept cell, sample cell and the swept centre grown by one cell.
        let (di0, dj0, di1, dj1) = p.cells_box;
        b = b.union(CellBox {
            i0: ci + i64::from(di0) - 1,
            j0: cj + i64::from(dj0) - 1,
            i1: ci + i64::from(di1) + 1,
            j1: cj + i64::from(dj1) + 1,
        });
        boxes.push(b);
    }
    if let Some(c) = &route.tail {
        boxes.push(connector(c));
    }
    boxes
}

/// Runs of consecutive segments whose box holds a changed cell.
pub(crate) fn touched_runs(boxes: &[CellBox], changed: &ChangedCells<'_>) -> Vec<Range<usize>> {
    let mut runs: Vec<Range<usize>> = Vec::new();
    for (k, b) in boxes.iter().enumerate() {
        if !changed.touches(b) {
            continue;
        }
        match runs.last_mut() {
            Some(run) if run.end == k => run.end = k + 1,
            _ => runs.push(k..k + 1),
        }
    }
    runs
}

/// The segments `run` of `route` as a route of their own: its samples are those
/// from the last one at or before the run's start to the first one at or after its
/// end, arc lengths counted from the run's start; no requested start.
pub(crate) fn sub_route(route: &Route, spans: &[(f64, f64)], run: &Range<usize>) -> Route {
    let n_head = usize::from(route.head.is_some());
    let n_steps = route.steps.len();
    let total = n_head + n_steps + usize::from(route.tail.is_some());
    let head = if run.start == 0 {
        route.head.clone()
    } else {
        None
    };
    let tail = if run.end == total {
        route.tail.clone()
    } else {
        None
    };
    let a = run.start.saturating_sub(n_head).min(n_steps);
    let b = run.end.saturating_sub(n_head).min(n_steps);
    let steps = route.steps.get(a..b).unwrap_or_default().to_vec();
    let s0 = spans.get(run.start).map_or(0.0, |s| s.0);
    let s1 = run
        .end
        .checked_sub(1)
        .and_then(|k| spans.get(k))
        .map_or(s0, |s| s.1);
    let n = route.samples.len();
    let lo = route
        .samples
        .partition_point(|x| x.s_m <= s0)
        .saturating_sub(1);
    let hi = route
        .samples
        .partition_point(|x| x.s_m < s1)
        .min(n.saturating_sub(1));
    let samples = route
        .samples
        .get(lo..=hi.max(lo))
        .unwrap_or_default()
        .iter()
        .map(|x| crate::route::RouteSample {
            s_m: x.s_m - s0,
            ..*x
        })
        .collect();
    crate::progress::part_of(route, head, steps, tail, samples, (s1 - s0).max(0.0))
}

/// What a bounded check looked at.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct RecheckStats {
    /// Segments of the route.
    pub segments: usize,
    /// Segments re-checked.
    pub checked: usize,
}

/// The verdict of [`Planner::route_feasible`] on `route` after the field and the
/// obstruction layer changed in (only) the sorted cells `changed`, given that
/// `route` passed that check before the change: only the touched segments are
/// checked.
pub(crate) fn route_feasible_after<F: CostView + ?Sized>(
    planner: &Planner,
    vehicle: &VehicleParams,
    route: &Route,
    field: &F,
    obstacles: &Obstacles,
    changed: &[u32],
) -> (bool, RecheckStats) {
    let g = field.geometry();
    let prims = planner.primitive_set();
    let boxes = segment_boxes(route, prims, g, vehicle);
    let runs = touched_runs(&boxes, &ChangedCells::new(g, changed));
    let stats = RecheckStats {
        segments: boxes.len(),
        checked: runs.iter().map(|r| r.len()).sum(),
    };
    if runs.is_empty() {
        return (true, stats);
    }
    let spans = segment_spans(route, prims);
    for run in &runs {
        if !planner.route_feasible(&sub_route(route, &spans, run), field, obstacles) {
            return (false, stats);
        }
    }
    (true, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlannerParams;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestRunner};
    use terrain::Policy;
    use terrain::QueryField;

    use crate::test_map::map;

    struct Fixture {
        planner: Planner,
        vehicle: VehicleParams,
        field: QueryField,
        obstruction: Vec<bool>,
        obstacles: Obstacles,
        routes: Vec<Route>,
    }

    fn fixture() -> Fixture {
        let map = map();
        let vehicle = VehicleParams::default();
        let field = crate::test_map::field(&map, &vehicle);
        let obstacles = Obstacles::from_map(&map);
        let mut planner = Planner::new(
            vehicle.clone(),
            Policy::default(),
            PlannerParams::default(),
            0.2,
        )
        .unwrap();
        let routes: Vec<Route> = crate::test_map::plan_trips(&mut planner, &field, &obstacles, 5)
            .into_iter()
            .map(|(_, route)| route)
            .filter(|route| planner.route_feasible(route, &field, &obstacles))
            .collect();
        assert!(routes.len() >= 3, "only {} clear routes", routes.len());
        Fixture {
            planner,
            vehicle,
            field,
            obstruction: map.obstruction().to_vec(),
            obstacles,
            routes,
        }
    }

    /// One random change: what, where, which headings.
    #[derive(Debug, Clone)]
    struct Change {
        route: usize,
        /// Arc length fraction where the vehicle is (0 = no pose: the whole route).
        at: f64,
        /// Fraction of the route near which the change lies.
        near: f64,
        di: i64,
        dj: i64,
        w: i64,
        h: i64,
        kind: u8,
        headings: u8,
    }

    fn change() -> impl Strategy<Value = Change> {
        (
            0usize..16,
            prop_oneof![Just(0.0), 0.0f64..0.9],
            0.0f64..1.0,
            (-10i64..10, -10i64..10, 1i64..7, 1i64..7),
            0u8..4,
            1u8..=255,
        )
            .prop_map(|(route, at, near, (di, dj, w, h), kind, headings)| Change {
                route,
                at,
                near,
                di,
                dj,
                w,
                h,
                kind,
                headings,
            })
    }

    /// Applies `c` to copies of the fixture's inputs: the changed field and
    /// obstacles, and the sorted changed cells.
    fn apply(f: &Fixture, route: &Route, c: &Change) -> (QueryField, Obstacles, Vec<u32>) {
        let g = *f.field.geometry();
        let mut field = f.field.clone();
        let mut obstruction = f.obstruction.clone();
        let k = ((route.samples.len() - 1) as f64 * c.near) as usize;
        let s = route.samples[k];
        let (ci, cj) = g.cell_at(s.x_m, s.y_m).unwrap();
        let mut changed = Vec::new();
        for j in (i64::from(cj) + c.dj)..(i64::from(cj) + c.dj + c.h) {
            for i in (i64::from(ci) + c.di)..(i64::from(ci) + c.di + c.w) {
                if !g.contains(i, j) {
                    continue;
                }
                let idx = (j * i64::from(g.width) + i) as usize;
                changed.push(idx as u32);
                let cell = &mut field.cells_mut()[idx];
                for (b, hc) in cell.headings.iter_mut().enumerate() {
                    if c.headings & (1 << b) == 0 {
                        continue;
                    }
                    match c.kind {
                        0 => {}
                        1 => hc.reasons |= 1,
                        2 => {
                            hc.pitch_rad = 1.0;
                            hc.unknown = 0;
                        }
                        _ => hc.k += 0.5,
                    }
                }
                if c.kind == 0 {
                    obstruction[idx] = true;
                }
            }
        }
        (field, Obstacles::new(g, obstruction), changed)
    }

    #[test]
    fn bounded_check_gives_the_full_verdict_on_random_routes_and_changes() {
        let f = fixture();
        let verdicts = std::cell::Cell::new([0u32; 2]);
        let skipped = std::cell::Cell::new(0usize);
        let mut runner = TestRunner::new(Config {
            cases: 160,
            failure_persistence: None,
            ..Config::default()
        });
        runner
            .run(&change(), |c| {
                let whole = &f.routes[c.route % f.routes.len()];
                let route = if c.at == 0.0 {
                    whole.clone()
                } else {
                    crate::progress::remaining(
                        whole,
                        f.planner.primitive_set(),
                        c.at * whole.length_m,
                    )
                };
                // The check's premise: what is left of a clear route is clear.
                prop_assert!(
                    f.planner.route_feasible(&route, &f.field, &f.obstacles),
                    "{:?}",
                    c
                );
                let (field, obstacles, changed) = apply(&f, &route, &c);
                let full = f.planner.route_feasible(&route, &field, &obstacles);
                let (bounded, st) = route_feasible_after(
                    &f.planner, &f.vehicle, &route, &field, &obstacles, &changed,
                );
                prop_assert_eq!(bounded, full, "{:?} {:?}", c, st);
                let mut v = verdicts.get();
                v[usize::from(full)] += 1;
                verdicts.set(v);
                skipped.set(skipped.get() + st.segments - st.checked);
                Ok(())
            })
            .unwrap();
        // Both verdicts occurred, and the bounded check did skip segments.
        let v = verdicts.get();
        assert!(v[0] > 10 && v[1] > 10, "{v:?}");
        assert!(skipped.get() > 0);
    }

    /// What is left of a clear route wherever the vehicle is on it (on a start or
    /// final connection too) is clear: the bounded check's premise. A cut connection
    /// once took its speeds from later samples and failed the turning test.
    #[test]
    fn every_remainder_of_a_clear_route_is_clear() {
        let f = fixture();
        for (n, whole) in f.routes.iter().enumerate() {
            for k in 0..=400 {
                let s_m = whole.length_m * f64::from(k) / 400.0;
                let rest = crate::progress::remaining(whole, f.planner.primitive_set(), s_m);
                assert!(
                    f.planner.route_feasible(&rest, &f.field, &f.obstacles),
                    "route {n} cut at {s_m:.3} of {:.3} m",
                    whole.length_m
                );
            }
        }
    }

    #[test]
    fn a_change_away_from_the_route_checks_no_segment_and_one_on_it_few() {
        let f = fixture();
        let route = &f.routes[0];
        let g = *f.field.geometry();
        let boxes = segment_boxes(route, f.planner.primitive_set(), &g, &f.vehicle);
        // A cell no box reaches: untouched.
        let far = (0..g.len() as u32)
            .find(|&k| !boxes.iter().any(|b| ChangedCells::new(&g, &[k]).touches(b)))
            .unwrap();
        let (ok, st) = route_feasible_after(
            &f.planner,
            &f.vehicle,
            route,
            &f.field,
            &Obstacles::new(g, f.obstruction.clone()),
            &[far],
        );
        assert!(ok);
        assert_eq!(st.checked, 0);
        // A cell under the route's middle: only a few of its segments.
        let mid = route.samples[route.samples.len() / 2];
        let (i, j) = g.cell_at(mid.x_m, mid.y_m).unwrap();
        let cell = [g.index(i, j) as u32];
        let runs = touched_runs(&boxes, &ChangedCells::new(&g, &cell));
        let n: usize = runs.iter().map(|r| r.len()).sum();
        assert!(n >= 1 && n < boxes.len() / 2, "{n} of {}", boxes.len());
    }
}
