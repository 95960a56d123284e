//! The bounded guidance (D* Lite with the octile heuristic scaled by the field's
//! smallest admissible K) settles the same exact cost-to-go as the unscaled search
//! and as a fresh A*, expands no more cells, and gives the planner the same routes,
//! before and after a block appears on the route (retained graph == fresh graph) and
//! after a change that lowers K below the graph's scale (the graph is rebuilt).
//! The lattice search's flood schedule (a weighted phase ε > 1 after some expansions,
//! docs/design.md §6) reaches whenever the plain search does, with a route cost
//! within ε × the plain search's.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::*;
use plannerd::astar_cost;
use plannerd::goal_cells;
use plannerd::Obstacles;
use plannerd::{DStarLite, EdgeTable, Outcome, Planner, PlannerParams, Pose};
use proptest::prelude::*;
use std::sync::atomic::AtomicBool;
use terrain::QueryField;
use terrain::{Policy, VehicleParams};

const W_M: f64 = 14.0;
const H_M: f64 = 9.0;
const START: (f64, f64) = (2.5, 2.5);
const GOAL: (f64, f64) = (11.5, 6.5);

/// A random map: ground K = base + a·sin-bumps (per heading), a few blocked boxes
/// away from start and goal.
#[derive(Debug, Clone)]
struct MapCase {
    base: f32,
    amp: f32,
    wave_m: f64,
    boxes: Vec<(f64, f64, f64, f64)>,
}

fn map_case() -> impl Strategy<Value = MapCase> {
    (
        1.0f32..2.5,
        0.0f32..1.5,
        1.0f64..6.0,
        prop::collection::vec((4.5f64..9.5, 0.5f64..8.5, 0.4f64..1.6, 0.4f64..2.5), 0..4),
    )
        .prop_map(|(base, amp, wave_m, b)| MapCase {
            base,
            amp,
            wave_m,
            boxes: b
                .into_iter()
                .map(|(x, y, w, h)| (x, y, x + w, y + h))
                .collect(),
        })
}

fn build(case: &MapCase, extra_block: Option<(f64, f64, f64, f64)>) -> (QueryField, Obstacles) {
    let g = geometry(W_M, H_M);
    let mut boxes = case.boxes.clone();
    boxes.extend(extra_block);
    let obstacles = Obstacles::new(g, blocked_regions(&g, &boxes));
    let v = VehicleParams::default();
    let (base, amp, wave) = (case.base, case.amp, case.wave_m);
    let field = field(&g, &obstacles, &v, move |x, y, h| {
        let phase = 0.7 * h.index() as f64;
        let bump = ((x / wave + phase).sin() * (y / wave).cos()).abs() as f32;
        base + amp * bump
    });
    (field, obstacles)
}

fn planner(scaled: bool) -> Planner {
    let params = PlannerParams {
        scaled_guidance_heuristic: scaled,
        ..PlannerParams::default()
    };
    Planner::new(VehicleParams::default(), Policy::default(), params, 0.2).unwrap()
}

fn start_pose() -> Pose {
    Pose {
        x_m: START.0,
        y_m: START.1,
        psi_rad: 0.0,
    }
}

/// Cost-to-go of the start by D* Lite over `table`, and the expansions spent.
fn settle(field: &QueryField, table: &EdgeTable) -> (f64, u64) {
    let g = *field.geometry();
    let (si, sj) = g.cell_at(START.0, START.1).unwrap();
    let start = g.index(si, sj);
    let goals = goal_cells(&g, GOAL, 1.0);
    let mut d = DStarLite::new(&g, &goals, start, table);
    let c = d.cost_to_go(start, table, u64::MAX).unwrap();
    (c, d.expansions())
}

fn close(a: f64, b: f64) -> bool {
    (a.is_infinite() && b.is_infinite() && a.signum() == b.signum())
        || (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

/// Documented bound on the route-cost difference between two planners whose
/// guidance differs only in tie-breaking (scaled vs unscaled heuristic, a kept graph
/// vs a fresh one): both settle the same cost-to-go, but on ground of uniform K many
/// grid paths tie and each search extracts its own; the lattice search follows its
/// guidance path and claims no optimality (docs/decisions.md), so the routes may
/// differ by a little. Seen: 1.1 % on a flat map with one box.
const ROUTE_COST_BOUND: f64 = 0.05;

fn within_bound(a: f64, b: f64) -> bool {
    close(a, b) || (a - b).abs() <= ROUTE_COST_BOUND * a.abs().max(b.abs())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn scaled_guidance_equals_unscaled_and_fresh_astar(case in map_case()) {
        let (field, _) = build(&case, None);
        let g = *field.geometry();
        let scaled = EdgeTable::from_field(&field, 1.25);
        let unscaled = scaled.clone().with_scaled_heuristic(false);
        prop_assert!(scaled.min_multiplier() >= f64::from(case.base) - 1e-6);
        prop_assert_eq!(unscaled.min_multiplier(), 1.0);
        let (cs, es) = settle(&field, &scaled);
        let (cu, eu) = settle(&field, &unscaled);
        let (si, sj) = g.cell_at(START.0, START.1).unwrap();
        let a = astar_cost(&g, &unscaled, g.index(si, sj), &goal_cells(&g, GOAL, 1.0))
            .unwrap_or(f64::INFINITY);
        prop_assert!(close(cs, cu), "scaled {cs} vs unscaled {cu}");
        // The A* sums integer micro-costs: agreement to 1e-4 relative.
        prop_assert!((cs - a).abs() <= 1e-4 * (1.0 + a.abs()) || (cs.is_infinite() && a.is_infinite()),
            "scaled {cs} vs A* {a}");
        prop_assert!(es <= eu, "scaled expanded {es} > unscaled {eu}");
    }

    #[test]
    fn planner_routes_are_the_same_with_the_scaled_heuristic(
        case in map_case(),
        block_x in 5.0f64..9.0,
    ) {
        let (field, obstacles) = build(&case, None);
        let cancel = AtomicBool::new(false);
        let (mut ps, mut pu) = (planner(true), planner(false));
        let rs = ps.plan(&field, &obstacles, start_pose(), GOAL, &cancel).unwrap();
        let ru = pu.plan(&field, &obstacles, start_pose(), GOAL, &cancel).unwrap();
        prop_assert_eq!(rs.outcome, ru.outcome);
        // No expansion-count claim here: the planner's count includes the lattice's
        // on-demand cost-to-go lookups off the guidance path, which follow the
        // route each search takes (the D* Lite count itself is compared above).
        let cost = |r: &plannerd::PlanResult| r.route.as_ref().map(|x| x.cost_j);
        prop_assert_eq!(cost(&rs).is_some(), cost(&ru).is_some());
        if let (Some(a), Some(b)) = (cost(&rs), cost(&ru)) {
            prop_assert!(within_bound(a, b), "route cost scaled {a} vs unscaled {b}");
        }
        // The guidance *cells* may differ: on ground of uniform K many grid paths tie
        // at the same cost, and the heuristic decides which one D* Lite extracts
        // (a flat map with no boxes showed it). Equal cost-to-go is the invariant
        // (`scaled_guidance_equals_unscaled_and_fresh_astar`); equal route cost above.
        prop_assert_eq!(rs.guidance.is_empty(), ru.guidance.is_empty());
        if rs.outcome != Outcome::Reached {
            return Ok(());
        }
        // A block across the middle: the retained (updated) scaled graph plans the
        // same route as a fresh planner on the new field.
        let block = (block_x, 0.0, block_x + 1.0, 0.6 * H_M);
        let (f2, o2) = build(&case, Some(block));
        let changed = changed_cells(&field, &f2);
        ps.on_field_update(&f2, &o2, &changed).unwrap();
        let rr = ps.plan(&f2, &o2, start_pose(), GOAL, &cancel).unwrap();
        let rf = planner(false).plan(&f2, &o2, start_pose(), GOAL, &cancel).unwrap();
        prop_assert_eq!(rr.outcome, rf.outcome);
        if let (Some(a), Some(b)) = (cost(&rr), cost(&rf)) {
            prop_assert!(within_bound(a, b), "repaired {a} vs fresh {b}");
        }
        // Lowering K everywhere below the graph's scale: the graph is rebuilt and
        // the result still equals a fresh plan.
        let cheaper = MapCase { base: 0.5 * case.base, ..case.clone() };
        let (f3, o3) = build(&cheaper, Some(block));
        let changed = changed_cells(&f2, &f3);
        ps.on_field_update(&f3, &o3, &changed).unwrap();
        let r3 = ps.plan(&f3, &o3, start_pose(), GOAL, &cancel).unwrap();
        let f3r = planner(true).plan(&f3, &o3, start_pose(), GOAL, &cancel).unwrap();
        prop_assert_eq!(r3.outcome, f3r.outcome);
        if let (Some(a), Some(b)) = (cost(&r3), cost(&f3r)) {
            prop_assert!(within_bound(a, b), "after lowering K: retained {a} vs fresh {b}");
        }
    }

    #[test]
    fn flood_schedule_cost_is_within_its_weight_of_the_plain_search(
        case in map_case(),
        after in prop::sample::select(vec![0u64, 40, 200]),
        weighted in prop::sample::select(vec![30u64, u64::MAX]),
        eps in 1.25f64..3.0,
    ) {
        let (field, obstacles) = build(&case, None);
        let cancel = AtomicBool::new(false);
        let plain = PlannerParams {
            flood_heuristic_weight: 1.0,
            ..PlannerParams::default()
        };
        let flood = PlannerParams {
            flood_after_expansions: after,
            flood_heuristic_weight: eps,
            flood_expansions: weighted,
            ..PlannerParams::default()
        };
        let run = |params: PlannerParams| {
            Planner::new(VehicleParams::default(), Policy::default(), params, 0.2)
                .unwrap()
                .plan(&field, &obstacles, start_pose(), GOAL, &cancel)
                .unwrap()
        };
        let (rp, rf) = (run(plain), run(flood));
        prop_assert_eq!(rp.search_phases, 0);
        if after == 0 && rf.lattice_expansions > 0 {
            prop_assert!(rf.search_phases >= 1, "the weighted phase never began");
        }
        prop_assert_eq!(rp.outcome, rf.outcome);
        let cost = |r: &plannerd::PlanResult| r.route.as_ref().map(|x| x.cost_j);
        if let (Some(a), Some(b)) = (cost(&rp), cost(&rf)) {
            prop_assert!(b <= eps * a + 1e-9, "flood {b} > {eps} × plain {a} (phases {})", rf.search_phases);
        }
    }
}
