//! Exact endpoints over random admissible start/goal pairs on scenario maps: a
//! `Reached` route begins at the requested start pose and ends at the goal position
//! (≤ 5 cm), or, if the goal-tolerance fallback was used, within the tolerance with
//! `goal_distance_m` saying so truthfully; the fine checker finds no violation.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use costd::{Compiler, Method, QueryField};
use plannerd::{fine_check, Obstacles};
use plannerd::{Outcome, Planner, PlannerParams, Pose};
use proptest::prelude::*;
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;
use terrain::scenario::{self, Family};
use terrain::{Heading, Policy, SurfaceCatalogue, VehicleParams};

struct Case {
    field: QueryField,
    obstacles: Obstacles,
}

fn case(family: Family) -> Case {
    let map = common::scenario_map(&scenario::generate(family, 0).unwrap().increments);
    let c = Compiler::new(
        &VehicleParams::default(),
        &Policy::default(),
        Method::Vctp,
        &SurfaceCatalogue::builtin(),
        0.2,
    )
    .unwrap();
    Case {
        field: c.full(&map).unwrap(),
        obstacles: Obstacles::from_map(&map),
    }
}

fn cases() -> &'static [Case; 2] {
    static CASES: OnceLock<[Case; 2]> = OnceLock::new();
    CASES.get_or_init(|| [case(Family::SurfaceAvoidance), case(Family::HiddenObject)])
}

fn wrap(a: f64) -> f64 {
    a.sin().atan2(a.cos())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn reached_routes_begin_at_the_start_and_end_at_the_goal(
        which in 0usize..2,
        sx in 0.05f64..0.95, sy in 0.1f64..0.9, psi in -std::f64::consts::PI..std::f64::consts::PI,
        gx in 0.05f64..0.95, gy in 0.1f64..0.9,
    ) {
        let c = &cases()[which];
        let g = *c.field.geometry();
        let (w, h) = (f64::from(g.width) * f64::from(g.resolution_m),
                      f64::from(g.height) * f64::from(g.resolution_m));
        let start = Pose { x_m: g.origin_x_m + sx * w, y_m: g.origin_y_m + sy * h, psi_rad: psi };
        let goal = (g.origin_x_m + gx * w, g.origin_y_m + gy * h);
        // Only admissible starts (the planner's test: the start cell, nearest bin).
        let (i, j) = g.cell_at(start.x_m, start.y_m).unwrap();
        prop_assume!(c.field.k(g.index(i, j), Heading::nearest(psi)).is_some());
        let params = PlannerParams::default();
        let mut p = Planner::new(VehicleParams::default(), Policy::default(), params, 0.2).unwrap();
        let r = p.plan(&c.field, &c.obstacles, start, goal, &AtomicBool::new(false)).unwrap();
        if r.outcome != Outcome::Reached {
            return Ok(());
        }
        let route = r.route.as_ref().unwrap();
        let first = route.samples.first().unwrap();
        let last = route.samples.last().unwrap();
        let off = (first.x_m - start.x_m).hypot(first.y_m - start.y_m);
        prop_assert!((r.start_offset_m.unwrap() - off).abs() < 1e-12);
        if route.head.is_some() || route.steps.is_empty() {
            prop_assert!(off <= 1e-6, "start offset {off}");
            prop_assert!(wrap(first.psi_rad - psi).abs() <= 1e-6, "heading {} vs {psi}", first.psi_rad);
        } else {
            // A lattice start (no connection needed) or the documented snap fallback
            // (no admissible start connection): reported truthfully, within the snap.
            prop_assert!(off <= 0.5 * 0.2 * std::f64::consts::SQRT_2 + 1e-6, "snap {off}");
        }
        let gd = (last.x_m - goal.0).hypot(last.y_m - goal.1);
        prop_assert!((r.goal_distance_m.unwrap() - gd).abs() < 1e-12);
        if route.tail.is_some() {
            prop_assert!(gd <= 0.05, "exact final connection ends {gd} m from the goal");
        } else {
            prop_assert!(gd <= params.goal_tolerance_m + 1e-9, "fallback ends {gd} m away");
        }
        // Eq. 5: the vehicle stands at both ends.
        prop_assert_eq!(first.v_mps, 0.0);
        prop_assert_eq!(last.v_mps, 0.0);
        let v = fine_check(route, p.primitive_set(), &c.field, &c.obstacles, p.vehicle(),
            p.policy(), params.check_spacing_m, params.check_angle_rad);
        prop_assert!(v.is_clear(), "{v:?}");
    }
}
