//! Shortcuts after the search (docs/design.md §6 "Shortcuts", issue 21 item 3).
//!
//! A reached route is offered two continuous replacements, each checked like the
//! search's own connections (admissible pairs at the K samples, the swept
//! rectangle, then the fine checker on the whole route) and kept only if J (Eq. 4)
//! drops: a final connection to the goal from the requested start pose, else from
//! the earliest lattice state that has a cheaper one; then a start connection (Dubins
//! CSC) from the start pose to the farthest lattice state left. J of a prefix is
//! re-priced as the search priced it (m(d)·∫K ds, L_g, w_g × distance from Π_g).
//! At most `shortcut_checks` connections are tried per route (0: off).

use super::search::{travel_m, SearchInputs};
use super::{connect_point, connect_pose, Connector, Direction};
use crate::check;
use crate::dstar::EdgeCosts;
use crate::field::CostView;
use crate::route::{Route, RouteStep};

/// A lattice state of a route: the pose at the start of step `k` (or the end of the
/// last step), the direction it is reached in, its cell and J up to it.
#[derive(Debug, Clone, Copy)]
struct Knot {
    pose: (f64, f64, f64),
    dir: Direction,
    cell: usize,
    g: f64,
}

/// The route's lattice states with their J, or `None` when a step cannot be priced
/// (it always can for a route the search built on the same field).
fn knots<E: EdgeCosts, F: CostView + ?Sized>(
    inp: &SearchInputs<'_, E, F>,
    route: &Route,
) -> Option<Vec<Knot>> {
    let geo = *inp.field.geometry();
    let p = inp.params;
    let guide = |cell: usize| {
        let g = p.guidance_weight * f64::from(inp.guidance_distance_m.at(cell));
        if g.is_finite() {
            g
        } else {
            0.0
        }
    };
    let first = route.steps.first()?;
    let first_prim = inp
        .prims
        .from_heading(first.start)
        .get(usize::from(first.prim))?;
    let (dir0, g0) = match &route.head {
        Some(c) => (
            c.dir,
            travel_m(p, c.dir) * check::connector_accepted(inp.field, inp.obstacles, inp.prims, c)?
                + guide(first.cell as usize),
        ),
        None => (first_prim.dir, 0.0),
    };
    let pose_of = |cell: usize, psi: f64| {
        let (i, j) = geo.cell_of(cell);
        let (x, y) = geo.cell_center(i, j);
        (x, y, psi)
    };
    let mut out = vec![Knot {
        pose: pose_of(first.cell as usize, first.start.psi_rad()),
        dir: dir0,
        cell: first.cell as usize,
        g: g0,
    }];
    for (k, st) in route.steps.iter().enumerate() {
        let prim = inp.prims.from_heading(st.start).get(usize::from(st.prim))?;
        let (i, j) = geo.cell_of(st.cell as usize);
        let (ci, cj) = (i64::from(i), i64::from(j));
        let kint = check::primitive_k_integral(inp.field, prim, ci, cj)?;
        let here = out[k];
        let gear = if prim.dir == here.dir {
            0.0
        } else {
            p.gear_change_penalty_m
        };
        let (ei, ej) = (ci + i64::from(prim.end_di), cj + i64::from(prim.end_dj));
        if !geo.contains(ei, ej) {
            return None;
        }
        let end = geo.index(ei as u32, ej as u32);
        out.push(Knot {
            pose: pose_of(end, prim.end.psi_rad()),
            dir: prim.dir,
            cell: end,
            g: here.g + travel_m(p, prim.dir) * kint + gear + guide(end),
        });
    }
    Some(out)
}

fn fine_clear<E: EdgeCosts, F: CostView + ?Sized>(inp: &SearchInputs<'_, E, F>, r: &Route) -> bool {
    check::fine_check(
        r,
        inp.prims,
        inp.field,
        inp.obstacles,
        inp.vehicle,
        inp.policy,
        inp.params.check_spacing_m,
        inp.params.check_angle_rad,
    )
    .is_clear()
}

/// J below which a replacement counts as cheaper: a relative 1e-9 under `j`, so that
/// rounding never trades a route for an equal one.
fn below(j: f64) -> f64 {
    j - 1e-9 * j.abs().max(1.0)
}

/// `route` (reached, built by the search from `inp`) with the cheaper shortcuts of
/// the module docs applied; the route itself when none is cheaper or it has no
/// lattice steps. Returns the number of connections tried as well.
pub(super) fn shortcut<E: EdgeCosts, F: CostView + ?Sized>(
    inp: &SearchInputs<'_, E, F>,
    goal_xy_m: (f64, f64),
    route: Route,
) -> (Route, u32) {
    let p = inp.params;
    let mut tries = 0u32;
    if p.shortcut_checks == 0 || route.steps.is_empty() {
        return (route, tries);
    }
    let Some(knots) = knots(inp, &route) else {
        return (route, tries);
    };
    let geo = *inp.field.geometry();
    let assemble = |head: Option<Connector>, steps: &[RouteStep], tail, j| {
        Route::assemble(head, steps.to_vec(), tail, inp.prims, &geo, j)
            .with_requested_start(inp.start)
    };
    let radius_m = inp.vehicle.turning_radius_m;
    let mut best = route;
    // First the final connection from the requested start pose itself (forward, as
    // the search's analytic expansion from the start): the route is then one curve.
    let st = inp.start;
    tries += 1;
    if let Some(c) = connect_point(
        (st.x_m, st.y_m, st.psi_rad),
        goal_xy_m,
        Direction::Forward,
        radius_m,
        p.analytic_max_turn_rad,
    ) {
        if let Some(kint) = check::connector_accepted(inp.field, inp.obstacles, inp.prims, &c) {
            if kint < below(best.cost_j) {
                let r = assemble(None, &[], Some(c), kint);
                if fine_clear(inp, &r) {
                    return (r, tries);
                }
            }
        }
    }
    // The final connection from the earliest state that has a cheaper one. States
    // are tried in an even spread when there are more than the check budget.
    let n = knots.len();
    // Half the budget for each of the two shortcuts (at least one try each).
    let per_kind = (p.shortcut_checks as usize / 2).max(1);
    let stride = n.div_ceil(per_kind).max(1);
    let mut end_at = n - 1;
    for k in (0..n).step_by(stride) {
        let kn = knots[k];
        if kn.g >= below(best.cost_j) {
            break;
        }
        tries += 1;
        let Some(c) = connect_point(
            kn.pose,
            goal_xy_m,
            kn.dir,
            radius_m,
            p.analytic_max_turn_rad,
        ) else {
            continue;
        };
        let Some(kint) = check::connector_accepted(inp.field, inp.obstacles, inp.prims, &c) else {
            continue;
        };
        let j = kn.g + travel_m(p, kn.dir) * kint;
        if j >= below(best.cost_j) {
            continue;
        }
        let r = assemble(best.head.clone(), &best.steps[..k], Some(c), j);
        if fine_clear(inp, &r) {
            best = r;
            end_at = k;
            break;
        }
    }
    // The start connection to the farthest state of what is left that has a
    // cheaper one (the J after a state is unchanged by what comes before it).
    let stride = end_at.div_ceil(per_kind).max(1);
    let mut m = end_at;
    while m >= 1 {
        let kn = knots[m];
        tries += 1;
        let st = inp.start;
        if let Some(c) = connect_pose((st.x_m, st.y_m, st.psi_rad), kn.pose, kn.dir, radius_m) {
            if let Some(kint) = check::connector_accepted(inp.field, inp.obstacles, inp.prims, &c) {
                let guide = p.guidance_weight * f64::from(inp.guidance_distance_m.at(kn.cell));
                let guide = if guide.is_finite() { guide } else { 0.0 };
                let j = travel_m(p, kn.dir) * kint + guide + (best.cost_j - kn.g);
                if j < below(best.cost_j) {
                    let r = assemble(Some(c), &best.steps[m..], best.tail.clone(), j);
                    if fine_clear(inp, &r) {
                        best = r;
                        break;
                    }
                }
            }
        }
        m = m.saturating_sub(stride);
    }
    (best, tries)
}
