//! Where a repair may rejoin the withdrawn route (docs/design.md §6, ours).
//!
//! A route is withdrawn because some of its steps became blocked; the steps beyond
//! the last blocked one are usually still good. The repair's lattice search from
//! the vehicle's pose therefore also ends at the first expanded state that is the
//! start state (cell, body heading) of such a step: the candidate route is the
//! search's path to it, then the old route from that step on (its primitives and its
//! final connection, re-priced on the current field), and it is accepted only when
//! the whole route passes the fine checker. The table holds, for every step from the
//! one nearest the vehicle to the end whose whole continuation is still admissible,
//! the cost of that continuation — the search's own prices: m(d)·∫K ds, the guidance
//! term of each end cell on the current Π_g, gear changes, the final connection.

use super::search::{travel_m, SearchInputs};
use crate::check;
use crate::dstar::EdgeCosts;
use crate::field::CostView;
use crate::lattice::Direction;
use crate::params::PlannerParams;
use crate::route::Route;
use std::collections::HashMap;
use terrain::Heading;

/// Rejoining the old route at one of its steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Join {
    /// Index of the old route's step that starts at the joined state.
    pub step: usize,
    /// Travel direction of that step.
    first_dir: Direction,
    /// Cost of the old route from that step on (steps, gear changes between them,
    /// final connection), cost metres.
    rest: f64,
}

impl Join {
    /// The continuation's cost for a state last driven in `d` (a gear change onto
    /// the joined step is charged like any other).
    pub(crate) fn cost_from(&self, d: Direction, p: &PlannerParams) -> f64 {
        let gear = if d == self.first_dir {
            0.0
        } else {
            p.gear_change_penalty_m
        };
        self.rest + gear
    }
}

/// The joinable states of a withdrawn route, by `cell · 8 + heading bin`.
#[derive(Debug, Clone, Default)]
pub(crate) struct RejoinTable {
    joins: HashMap<u32, Join>,
}

impl RejoinTable {
    /// The table of `old` on the search's field, obstacles and guidance; steps
    /// before the one whose start cell is nearest `from_xy_m` (the repair's start)
    /// are behind the vehicle and never joined. Empty when the final connection is
    /// no longer accepted.
    pub(crate) fn new<E: EdgeCosts, F: CostView + ?Sized>(
        old: &Route,
        inp: &SearchInputs<'_, E, F>,
        from_xy_m: (f64, f64),
    ) -> Self {
        let geo = inp.field.geometry();
        let p = inp.params;
        let mut joins = HashMap::new();
        let centre_d = |cell: u32| {
            let (i, j) = geo.cell_of(cell as usize);
            let (x, y) = geo.cell_center(i, j);
            (x - from_xy_m.0).hypot(y - from_xy_m.1)
        };
        let nearest = old
            .steps
            .iter()
            .enumerate()
            .min_by(|a, b| centre_d(a.1.cell).total_cmp(&centre_d(b.1.cell)))
            .map_or(0, |(k, _)| k);
        let (mut rest, mut next_dir) = (0.0, None);
        if let Some(t) = &old.tail {
            let Some(k) = check::connector_accepted(inp.field, inp.obstacles, inp.prims, t) else {
                return Self::default();
            };
            rest = travel_m(p, t.dir) * k;
            next_dir = Some(t.dir);
        }
        for k in (nearest..old.steps.len()).rev() {
            let st = old.steps[k];
            let Some(prim) = inp.prims.from_heading(st.start).get(usize::from(st.prim)) else {
                break;
            };
            let (ci, cj) = geo.cell_of(st.cell as usize);
            let (ci, cj) = (i64::from(ci), i64::from(cj));
            let (ei, ej) = (ci + i64::from(prim.end_di), cj + i64::from(prim.end_dj));
            if !geo.contains(ei, ej) {
                break;
            }
            let Some(kint) = check::primitive_k_integral(inp.field, prim, ci, cj) else {
                break;
            };
            if !check::primitive_clear(inp.obstacles, prim, ci, cj) {
                break;
            }
            let end_cell = geo.index(ei as u32, ej as u32);
            let guide = p.guidance_weight * f64::from(inp.guidance_distance_m.at(end_cell));
            let gear = if next_dir.is_some_and(|d| d != prim.dir) {
                p.gear_change_penalty_m
            } else {
                0.0
            };
            rest +=
                travel_m(p, prim.dir) * kint + gear + if guide.is_finite() { guide } else { 0.0 };
            next_dir = Some(prim.dir);
            // The later step wins when the route passes a state twice.
            if let Some(key) = key(st.cell as usize, st.start) {
                joins.entry(key).or_insert(Join {
                    step: k,
                    first_dir: prim.dir,
                    rest,
                });
            }
        }
        Self { joins }
    }

    /// The join at state (`cell`, `heading`), if any.
    pub(crate) fn at(&self, cell: usize, heading: Heading) -> Option<Join> {
        self.joins.get(&key(cell, heading)?).copied()
    }
}

/// The table's key of state (`cell`, `heading`): `cell · 8 + heading bin` (`None`
/// beyond u32, where no search state index exists either).
fn key(cell: usize, heading: Heading) -> Option<u32> {
    u32::try_from(cell.checked_mul(8)? + heading.index()).ok()
}
