//! Why a search ended without reaching the goal (issue 21, docs/design.md §6 "Explained
//! failures"). Pure: reads the query field only.
//!
//! Two floods over the guidance graph (the D* Lite edges of [`FieldEdges`]: a move is
//! open when forward or reverse travel is admissible at both ends) answer it: the
//! cells the start reaches, and the cells from which the goal region is reached.
//! Disjoint floods: the smaller side is *enclosed*, and the blocked moves on its
//! frontier say by what (the reason bits of the inadmissible pairs, unknown support,
//! the map's edge). Overlapping floods: the grid connects start and goal, so the
//! vehicle's manoeuvres (turning radius, swept body, gear changes) are what fail.

use crate::field::CostView;
use crate::guidance::{goal_cells, FieldEdges};
use crate::planner::Pose;
use crate::EdgeCosts;
use ipc_types::{reasons, route_flags};
use serde::Serialize;
use terrain::{GridGeometry, Heading};

/// A region of cells the guidance graph connects.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Region {
    /// Cells in the region.
    pub cells: usize,
    /// Their area, m².
    pub area_m2: f64,
    /// Bounding box `[x_min, y_min, x_max, y_max]` of the cells, m (cell edges).
    pub bbox_m: [f64; 4],
    /// Whether a move of the region leaves the map.
    pub touches_map_edge: bool,
}

/// Blocked moves on an enclosed region's frontier, by cause. A move counts once under
/// each reason its blocking pairs carry.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct FrontierMix {
    /// Blocked moves on the frontier.
    pub moves: usize,
    /// Pitch above the policy limit.
    pub pitch: usize,
    /// Roll above the policy limit.
    pub roll: usize,
    /// Support residual above ρ_max (uneven support).
    pub residual: usize,
    /// Height departure under the body above δ_max.
    pub departure: usize,
    /// An obstruction within d_safe of the body.
    pub clearance: usize,
    /// The footprint leaves the map's bilinear domain.
    pub outside: usize,
    /// The blocking pair's support is unknown (no data to fit).
    pub unknown_support: usize,
    /// Moves that would leave the map.
    pub map_edge: usize,
}

impl FrontierMix {
    /// `(words, count)` of every cause present, most frequent first (ties: the order
    /// of the route-flag bits, as [`flags_in_words`] names them).
    pub fn ranked(&self) -> Vec<(&'static str, usize)> {
        let mut v: Vec<(&'static str, usize)> = self
            .by_flag()
            .into_iter()
            .filter(|&(_, n)| n > 0)
            .flat_map(|(bit, n)| blocked_by(bit).map(move |words| (words, n)))
            .collect();
        v.sort_by_key(|&(_, n)| std::cmp::Reverse(n));
        v
    }

    /// The count of each cause against its route-flag bit, in the order of
    /// [`BLOCKING`].
    fn by_flag(&self) -> [(u32, usize); 8] {
        let reason = |bit: u8| u32::from(bit) << route_flags::BLOCKED_REASONS_SHIFT;
        [
            (reason(reasons::CLEARANCE), self.clearance),
            (reason(reasons::ROLL), self.roll),
            (reason(reasons::PITCH), self.pitch),
            (reason(reasons::RESIDUAL), self.residual),
            (reason(reasons::DEPARTURE), self.departure),
            (reason(reasons::OUTSIDE), self.outside),
            (route_flags::BLOCKED_UNKNOWN, self.unknown_support),
            (route_flags::BLOCKED_MAP_EDGE, self.map_edge),
        ]
    }

    fn add(&mut self, bits: u8, unknown: bool) {
        self.moves += 1;
        for (bit, n) in [
            (reasons::PITCH, &mut self.pitch),
            (reasons::ROLL, &mut self.roll),
            (reasons::RESIDUAL, &mut self.residual),
            (reasons::DEPARTURE, &mut self.departure),
            (reasons::CLEARANCE, &mut self.clearance),
            (reasons::OUTSIDE, &mut self.outside),
        ] {
            if bits & bit != 0 {
                *n += 1;
            }
        }
        if unknown {
            self.unknown_support += 1;
        }
    }

    /// The route-flag bits of this mix (docs/ipc.md §4.5).
    fn flags(&self) -> u32 {
        self.by_flag()
            .into_iter()
            .filter(|&(_, n)| n > 0)
            .fold(0, |f, (bit, _)| f | bit)
    }
}

/// The blocking causes a route's flags can carry (docs/ipc.md §4.5): the route-flag
/// bit and its words, in the order they are named.
const BLOCKING: [(u32, &str); 8] = {
    const fn reason(bit: u8) -> u32 {
        (bit as u32) << route_flags::BLOCKED_REASONS_SHIFT
    }
    [
        (
            reason(reasons::CLEARANCE),
            "obstruction within d_safe (clearance)",
        ),
        (reason(reasons::ROLL), "roll"),
        (reason(reasons::PITCH), "pitch"),
        (reason(reasons::RESIDUAL), "support residual"),
        (reason(reasons::DEPARTURE), "height departure"),
        (reason(reasons::OUTSIDE), "footprint outside the map"),
        (route_flags::BLOCKED_UNKNOWN, "unknown support"),
        (route_flags::BLOCKED_MAP_EDGE, "the map edge"),
    ]
};

/// The words for each blocking cause whose bit is set in `flags` (route-flag bits,
/// docs/ipc.md §4.5), in a fixed order.
fn blocked_by(flags: u32) -> impl Iterator<Item = &'static str> {
    BLOCKING
        .into_iter()
        .filter(move |&(bit, _)| flags & bit != 0)
        .map(|(_, words)| words)
}

/// A route's failure flags in words (docs/ipc.md §4.5): which side is enclosed and by
/// what, or that the manoeuvres fail; `None` when the flags carry no failure cause.
///
/// ```
/// use ipc_types::route_flags as f;
/// assert_eq!(plannerd::flags_in_words(0), None);
/// let w = plannerd::flags_in_words(f::START_ENCLOSED | f::BLOCKED_MAP_EDGE);
/// assert_eq!(w.as_deref(), Some("the start is enclosed, walled in by the map edge"));
/// ```
pub fn flags_in_words(flags: u32) -> Option<String> {
    let side = if flags & route_flags::START_ENCLOSED != 0 {
        "the start is enclosed"
    } else if flags & route_flags::GOAL_ENCLOSED != 0 {
        "the goal is enclosed"
    } else if flags & route_flags::MANOEUVRE != 0 {
        return Some(
            "the grid connects start and goal; the vehicle's manoeuvres (turning radius, \
             swept body) do not, or the search ran out of budget"
                .to_string(),
        );
    } else {
        return None;
    };
    let by: Vec<&str> = blocked_by(flags).collect();
    Some(if by.is_empty() {
        side.to_string()
    } else {
        format!("{side}, walled in by {}", by.join(", "))
    })
}

/// Which side the guidance graph cuts off, or that it does not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// Start and goal are disconnected and the start's region is the smaller.
    StartEnclosed,
    /// Start and goal are disconnected and the goal's region is the smaller.
    GoalEnclosed,
    /// The grid connects start and goal: the vehicle's manoeuvres (turning radius,
    /// swept body with d_safe, the lattice's headings) do not.
    Manoeuvre,
    /// The start cell is outside the map or its heading is not a number.
    NoStartCell,
}

/// The nearest point of the start's region to the goal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NearestPoint {
    /// Cell centre, m.
    pub x_m: f64,
    /// Cell centre, m.
    pub y_m: f64,
    /// Distance to the goal position, m.
    pub distance_m: f64,
}

/// Where and why a search ended short of the goal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Explanation {
    /// Which side is cut off, or that the manoeuvres fail.
    pub cause: Cause,
    /// The cells the start reaches.
    pub start_region: Option<Region>,
    /// The cells from which the goal region is reached (`None`: the goal region has
    /// no cell in the map).
    pub goal_region: Option<Region>,
    /// The blocked moves on the enclosed region's frontier (zero unless enclosed).
    pub frontier: FrontierMix,
    /// The start region's cell nearest the goal.
    pub nearest_to_goal: Option<NearestPoint>,
    /// The vehicle's minimum turning radius, m (named when the manoeuvres fail).
    pub turning_radius_m: f64,
}

/// Marks of one flood: 1 bit per cell in a byte, and the cells in visit order.
struct Flood {
    seen: Vec<bool>,
    order: Vec<u32>,
}

impl Flood {
    fn new(n: usize) -> Self {
        Self {
            seen: vec![false; n],
            order: Vec::new(),
        }
    }

    fn visit(&mut self, c: usize) {
        if !self.seen[c] {
            self.seen[c] = true;
            self.order.push(c as u32);
        }
    }

    /// Breadth-first along open moves; `backward` follows them into each cell.
    fn run<E: EdgeCosts>(&mut self, geo: &GridGeometry, edges: &E, backward: bool) {
        let mut head = 0;
        while head < self.order.len() {
            let c = self.order[head] as usize;
            head += 1;
            for h in Heading::ALL {
                let Some(v) = step(geo, c, h, if backward { -1 } else { 1 }) else {
                    continue;
                };
                let from = if backward { v } else { c };
                if edges.cost(from, h).is_finite() {
                    self.visit(v);
                }
            }
        }
    }

    fn region(&self, geo: &GridGeometry, edges_leave_map: bool) -> Region {
        let r = f64::from(geo.resolution_m);
        let mut bbox = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for &c in &self.order {
            let (i, j) = geo.cell_of(c as usize);
            let (x, y) = geo.cell_center(i, j);
            bbox = [
                bbox[0].min(x - r / 2.0),
                bbox[1].min(y - r / 2.0),
                bbox[2].max(x + r / 2.0),
                bbox[3].max(y + r / 2.0),
            ];
        }
        Region {
            cells: self.order.len(),
            area_m2: self.order.len() as f64 * r * r,
            bbox_m: bbox,
            touches_map_edge: edges_leave_map,
        }
    }
}

/// The neighbour of `c` one grid step along `h` (× `sign`), if in the map.
fn step(geo: &GridGeometry, c: usize, h: Heading, sign: i64) -> Option<usize> {
    let (w, ht) = (i64::from(geo.width), i64::from(geo.height));
    let (di, dj) = h.grid_step();
    let i = c as i64 % w + sign * i64::from(di);
    let j = c as i64 / w + sign * i64::from(dj);
    (i >= 0 && j >= 0 && i < w && j < ht).then(|| (j * w + i) as usize)
}

/// Explains why a search from `start` towards the goal region (cell centres within
/// `goal_tolerance_m` of `goal_xy_m`, as D* Lite's) ends short of it, on `field`
/// priced with `reverse_multiplier` (as the planner's guidance).
/// `turning_radius_m` is only reported. O(cells) time and one byte per cell.
pub fn explain<F: CostView + ?Sized>(
    field: &F,
    start: Pose,
    goal_xy_m: (f64, f64),
    goal_tolerance_m: f64,
    reverse_multiplier: f64,
    turning_radius_m: f64,
) -> Explanation {
    let geo = *field.geometry();
    let edges = FieldEdges::new(field, reverse_multiplier);
    let n = geo.len();
    let mut out = Explanation {
        cause: Cause::NoStartCell,
        start_region: None,
        goal_region: None,
        frontier: FrontierMix::default(),
        nearest_to_goal: None,
        turning_radius_m,
    };
    let goals = goal_cells(&geo, goal_xy_m, goal_tolerance_m);
    let mut into_goal = Flood::new(n);
    for &g in &goals {
        into_goal.visit(g);
    }
    into_goal.run(&geo, &edges, true);
    if !goals.is_empty() {
        let leaves = leaves_map(&geo, &into_goal, true);
        out.goal_region = Some(into_goal.region(&geo, leaves));
    }
    let start_cell = start
        .psi_rad
        .is_finite()
        .then(|| geo.cell_at(start.x_m, start.y_m))
        .flatten()
        .map(|(i, j)| geo.index(i, j));
    let Some(s) = start_cell else {
        return out;
    };
    let mut from_start = Flood::new(n);
    from_start.visit(s);
    from_start.run(&geo, &edges, false);
    let leaves = leaves_map(&geo, &from_start, false);
    out.start_region = Some(from_start.region(&geo, leaves));
    out.nearest_to_goal = from_start
        .order
        .iter()
        .map(|&c| {
            let (i, j) = geo.cell_of(c as usize);
            let (x, y) = geo.cell_center(i, j);
            NearestPoint {
                x_m: x,
                y_m: y,
                distance_m: (x - goal_xy_m.0).hypot(y - goal_xy_m.1),
            }
        })
        .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m));
    let connected = from_start.order.iter().any(|&c| into_goal.seen[c as usize]);
    if connected {
        out.cause = Cause::Manoeuvre;
        return out;
    }
    let start_smaller = from_start.order.len() <= into_goal.order.len() || goals.is_empty();
    out.cause = if start_smaller {
        Cause::StartEnclosed
    } else {
        Cause::GoalEnclosed
    };
    let enclosed = if start_smaller {
        &from_start
    } else {
        &into_goal
    };
    out.frontier = frontier(field, &geo, &edges, enclosed, !start_smaller);
    out
}

/// Whether a move of the region leaves the map (out of it, or into it when
/// `backward`).
fn leaves_map(geo: &GridGeometry, f: &Flood, backward: bool) -> bool {
    f.order.iter().any(|&c| {
        Heading::ALL
            .into_iter()
            .any(|h| step(geo, c as usize, h, if backward { -1 } else { 1 }).is_none())
    })
}

/// The blocked moves across the boundary of `region` (out of it; into it when
/// `backward`), with the reasons of the pairs that block them.
fn frontier<F: CostView + ?Sized, E: EdgeCosts>(
    field: &F,
    geo: &GridGeometry,
    edges: &E,
    region: &Flood,
    backward: bool,
) -> FrontierMix {
    let mut mix = FrontierMix::default();
    for &c in &region.order {
        let c = c as usize;
        for h in Heading::ALL {
            let Some(v) = step(geo, c, h, if backward { -1 } else { 1 }) else {
                mix.moves += 1;
                mix.map_edge += 1;
                continue;
            };
            if region.seen[v] {
                continue;
            }
            // The move from → to along h, and the cell it enters.
            let (from, to) = if backward { (v, c) } else { (c, v) };
            if edges.cost(from, h).is_finite() {
                continue;
            }
            // Forward travel needs (from, h) and (to, h); reverse (from, h+4) and
            // (to, h+4). The pair entered is named first; the one left otherwise.
            let mut bits = 0u8;
            let mut unknown = false;
            for hh in [h, h.opposite()] {
                for cell in [to, from] {
                    if field.k(cell, hh).is_none() {
                        bits |= field.reasons(cell, hh);
                        unknown |= !field.support_known(cell, hh);
                        break;
                    }
                }
            }
            mix.add(bits, unknown);
        }
    }
    mix
}

impl Explanation {
    /// The route-flag bits of this explanation (docs/ipc.md §4.5): the cause and the
    /// blocked reasons of an enclosed side.
    pub fn route_flags(&self) -> u32 {
        let cause = match self.cause {
            Cause::StartEnclosed => route_flags::START_ENCLOSED,
            Cause::GoalEnclosed => route_flags::GOAL_ENCLOSED,
            Cause::Manoeuvre => route_flags::MANOEUVRE,
            Cause::NoStartCell => 0,
        };
        cause | self.frontier.flags()
    }

    /// The explanation in words, one line per fact (for `vctp plan`, plannerd's log);
    /// `search_finished`: the lattice search ran out of states (`no_route`,
    /// `partial`) rather than out of budget.
    pub fn lines(&self, search_finished: bool) -> Vec<String> {
        let mut out = Vec::new();
        let region = |r: &Region| {
            format!(
                "{:.0} m² ({} cells) in x {:.1}…{:.1}, y {:.1}…{:.1}",
                r.area_m2, r.cells, r.bbox_m[0], r.bbox_m[2], r.bbox_m[1], r.bbox_m[3]
            )
        };
        match self.cause {
            Cause::NoStartCell => out.push("the start lies outside the map".to_string()),
            Cause::StartEnclosed | Cause::GoalEnclosed => {
                let who = if self.cause == Cause::StartEnclosed {
                    "start"
                } else {
                    "goal"
                };
                out.push(format!(
                    "the {who} is enclosed: no move sequence admissible at any heading joins start and goal"
                ));
                let mix = self
                    .frontier
                    .ranked()
                    .iter()
                    .map(|(name, k)| {
                        format!(
                            "{name} {:.0} %",
                            100.0 * *k as f64 / self.frontier.moves.max(1) as f64
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", ");
                out.push(format!(
                    "frontier   {} blocked moves around the {who}'s region: {mix}",
                    self.frontier.moves
                ));
            }
            Cause::Manoeuvre if search_finished => out.push(format!(
                "the grid connects start and goal, but no forward/reverse manoeuvre of the vehicle \
                 does (turning radius {:.2} m, swept body with d_safe): a passage too tight or too \
                 crooked to turn in",
                self.turning_radius_m
            )),
            Cause::Manoeuvre => out
                .push("the grid connects start and goal: a larger budget may reach it".to_string()),
        }
        if let Some(r) = &self.start_region {
            out.push(format!("reachable  from the start: {}", region(r)));
        }
        match &self.goal_region {
            Some(r) => out.push(format!(
                "goal side  cells that reach the goal: {}",
                region(r)
            )),
            None => out.push("goal side  no cell of the goal region is in the map".to_string()),
        }
        if let Some(p) = &self.nearest_to_goal {
            out.push(format!(
                "nearest    reachable point to the goal: ({:.2}, {:.2}), {:.2} m from it",
                p.x_m, p.y_m, p.distance_m
            ));
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use ipc_types::HeadingCost;
    use terrain::QueryField;

    fn field(w: u32, h: u32, blocked: impl Fn(u32, u32) -> Option<u8>) -> QueryField {
        let geo = GridGeometry::new(0.0, 0.0, 1.0, w, h).unwrap();
        let mut f = QueryField::new(geo);
        for c in 0..geo.len() {
            let (i, j) = geo.cell_of(c);
            for hd in Heading::ALL {
                let hc = &mut f.cells_mut()[c].headings[hd.index()];
                *hc = HeadingCost {
                    k: 1.0,
                    ..HeadingCost::default()
                };
                if let Some(bits) = blocked(i, j) {
                    hc.k = f32::INFINITY;
                    hc.reasons = bits;
                }
            }
        }
        f
    }

    fn pose(x: f64, y: f64) -> Pose {
        Pose {
            x_m: x,
            y_m: y,
            psi_rad: 0.0,
        }
    }

    #[test]
    fn a_walled_in_goal_is_named_with_its_wall() {
        // A ring of clearance cells at Chebyshev distance 3 around (15, 15).
        let f = field(30, 30, |i, j| {
            let d = (i as i64 - 15).abs().max((j as i64 - 15).abs());
            (d == 3).then_some(reasons::CLEARANCE)
        });
        let e = explain(&f, pose(2.5, 2.5), (15.5, 15.5), 1.0, 1.25, 4.0);
        assert_eq!(e.cause, Cause::GoalEnclosed);
        assert_eq!(e.goal_region.unwrap().cells, 25);
        assert!(e.frontier.moves > 0);
        assert_eq!(e.frontier.clearance, e.frontier.moves);
        assert_eq!(
            e.frontier.ranked()[0].0,
            "obstruction within d_safe (clearance)"
        );
        let n = e.nearest_to_goal.unwrap();
        assert!(n.distance_m > 3.0 && n.distance_m < 6.0, "{n:?}");
        assert!(e.route_flags() & route_flags::GOAL_ENCLOSED != 0);
        assert_eq!(
            e.route_flags() >> route_flags::BLOCKED_REASONS_SHIFT & 0xff,
            u32::from(reasons::CLEARANCE)
        );
        assert!(e.lines(true)[0].contains("goal is enclosed"));
    }

    #[test]
    fn an_enclosed_start_names_the_mix_of_its_frontier() {
        // The start in a 3 × 3 pocket: roll on the left and right walls, pitch above
        // and below, the map's own edge nowhere near.
        let f = field(20, 20, |i, j| {
            let (di, dj) = (i as i64 - 5, j as i64 - 5);
            if di.abs().max(dj.abs()) != 2 {
                return None;
            }
            Some(if di.abs() == 2 {
                reasons::ROLL
            } else {
                reasons::PITCH
            })
        });
        let e = explain(&f, pose(5.5, 5.5), (15.5, 15.5), 1.0, 1.25, 4.0);
        assert_eq!(e.cause, Cause::StartEnclosed);
        let r = e.start_region.unwrap();
        assert_eq!(r.cells, 9);
        assert_eq!(r.bbox_m, [4.0, 4.0, 7.0, 7.0]);
        assert!(!r.touches_map_edge);
        assert!(e.frontier.roll > 0 && e.frontier.pitch > 0);
        assert_eq!(e.frontier.map_edge, 0);
        let words = e.lines(true).join("\n");
        assert!(
            words.contains("start is enclosed") && words.contains("roll"),
            "{words}"
        );
        assert!(e.route_flags() & route_flags::START_ENCLOSED != 0);
    }

    #[test]
    fn a_connected_grid_blames_the_manoeuvres() {
        let f = field(20, 20, |_, _| None);
        let e = explain(&f, pose(2.5, 2.5), (15.5, 15.5), 1.0, 1.25, 4.0);
        assert_eq!(e.cause, Cause::Manoeuvre);
        assert_eq!(e.frontier, FrontierMix::default());
        assert!(e.lines(true)[0].contains("turning radius 4.00 m"));
        assert!(e.lines(false)[0].contains("larger budget"));
        assert_eq!(e.route_flags(), route_flags::MANOEUVRE);
        assert!(e.nearest_to_goal.unwrap().distance_m < 1.0);
    }

    #[test]
    fn a_start_outside_the_map_has_no_region() {
        let f = field(10, 10, |_, _| None);
        let e = explain(&f, pose(-5.0, 2.0), (5.5, 5.5), 1.0, 1.25, 4.0);
        assert_eq!(e.cause, Cause::NoStartCell);
        assert!(e.start_region.is_none() && e.goal_region.is_some());
    }

    #[test]
    fn route_flags_in_words() {
        use route_flags as f;
        assert_eq!(flags_in_words(0), None);
        assert_eq!(flags_in_words(f::UNKNOWN_SUPPORT), None);
        let w = flags_in_words(
            f::GOAL_ENCLOSED
                | u32::from(reasons::CLEARANCE | reasons::ROLL) << f::BLOCKED_REASONS_SHIFT
                | f::BLOCKED_MAP_EDGE,
        )
        .unwrap_or_default();
        assert_eq!(
            w,
            "the goal is enclosed, walled in by obstruction within d_safe (clearance), roll, the map edge"
        );
        assert!(flags_in_words(f::MANOEUVRE).is_some_and(|w| w.contains("turning radius")));
    }

    #[test]
    fn the_mix_and_its_flags_name_the_same_causes() {
        let mix = FrontierMix {
            moves: 9,
            roll: 2,
            outside: 3,
            map_edge: 4,
            ..FrontierMix::default()
        };
        let ranked: Vec<&str> = mix.ranked().into_iter().map(|(w, _)| w).collect();
        assert_eq!(
            ranked,
            ["the map edge", "footprint outside the map", "roll"]
        );
        let mut from_flags: Vec<&str> = blocked_by(mix.flags()).collect();
        from_flags.sort_unstable();
        let mut sorted = ranked.clone();
        sorted.sort_unstable();
        assert_eq!(from_flags, sorted);
    }
}
