//! Golden runs on the paper's scenario families: every variant reaches the goal under
//! policy A or B with zero fine-checker violations; hidden-object repair.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use common::compile;
use plannerd::Obstacles;
use plannerd::{assess, AssessInputs};
use plannerd::{Outcome, Planner, PlannerParams, Pose, RetainDecision};
use std::sync::atomic::AtomicBool;
use terrain::scenario::{self, Family, VARIANTS};
use terrain::QueryField;
use terrain::{Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

mod common;

fn build(incs: &[terrain::Increment]) -> TerrainMap {
    common::scenario_map(incs)
}

fn inputs<'a>(
    map: &'a TerrainMap,
    f: &'a QueryField,
    o: &'a Obstacles,
    p: &'a Planner,
    cat: &'a SurfaceCatalogue,
    goal: (f64, f64),
) -> AssessInputs<'a> {
    AssessInputs {
        map,
        field: f,
        obstacles: o,
        prims: p.primitive_set(),
        vehicle: p.vehicle(),
        policy: p.policy(),
        catalogue: cat,
        goal_xy_m: goal,
        goal_tolerance_m: 1.0,
        check_spacing_m: 0.0125,
        check_angle_rad: 0.5f64.to_radians(),
    }
}

#[test]
fn every_variant_of_every_family_reaches_the_goal_without_violations() {
    let cat = SurfaceCatalogue::builtin();
    let mut failures = Vec::new();
    let mut flooded = Vec::new();
    for family in Family::ALL {
        for variant in 0..VARIANTS {
            let sc = scenario::generate(family, variant).unwrap();
            let map = build(&sc.increments);
            let o = Obstacles::from_map(&map);
            let info = &sc.info;
            let start = Pose {
                x_m: info.start_x_m,
                y_m: info.start_y_m,
                psi_rad: info.start_psi_deg.to_radians(),
            };
            let goal = (info.goal_x_m, info.goal_y_m);
            let mut ok = false;
            for name in ["A", "B"] {
                let policy = Policy::builtin(name).unwrap();
                let (_, f) = compile(&map, &policy);
                let mut p = Planner::new(
                    VehicleParams::default(),
                    policy,
                    PlannerParams::default(),
                    0.2,
                )
                .unwrap();
                let r = p
                    .plan(&f, &o, start, goal, &AtomicBool::new(false))
                    .unwrap();
                // The paper's scenarios finish before the lattice search's flood
                // schedule turns greedy (docs/design.md §6): their routes are the
                // plain search's.
                if r.search_phases != 0 {
                    flooded.push((family, variant, name, r.lattice_expansions));
                }
                if r.outcome != Outcome::Reached {
                    continue;
                }
                let route = r.route.unwrap();
                let a = assess(&route, &inputs(&map, &f, &o, &p, &cat, goal)).unwrap();
                assert!(a.metrics.reached);
                assert!((a.metrics.length_m - route.length_m).abs() < 1e-6);
                assert_eq!(
                    a.violations.count(),
                    0,
                    "{family:?} {variant} {name}: {:?}",
                    a.violations
                );
                ok = true;
                break;
            }
            if !ok {
                failures.push((family, variant));
            }
        }
    }
    assert!(failures.is_empty(), "not reached: {failures:?}");
    assert!(flooded.is_empty(), "flood phase entered: {flooded:?}");
}

#[test]
fn hidden_object_route_is_withdrawn_and_repaired_identically() {
    // Lattice routes (no shortcuts): a repair rejoins the withdrawn route at one of
    // its lattice states, and a shortcut route to the goal has none left to join
    // (docs/design.md §6 "Shortcuts"). Shortcut routes are covered by the
    // retained-vs-fresh equality below in `shortcut_routes_repair_identically`.
    hidden_object_repairs(PlannerParams {
        shortcut_checks: 0,
        ..PlannerParams::default()
    });
}

#[test]
fn shortcut_routes_repair_identically() {
    hidden_object_repairs(PlannerParams::default());
}

fn hidden_object_repairs(params: PlannerParams) {
    let policy = Policy::builtin("A").unwrap();
    let mut rejoined = 0;
    for variant in 0..VARIANTS {
        let sc = scenario::generate(Family::HiddenObject, variant).unwrap();
        let n = sc.increments.len();
        let mut map = build(&sc.increments[..n - 1]);
        let (mut comp, mut f) = compile(&map, &policy);
        let o = Obstacles::from_map(&map);
        let info = &sc.info;
        let start = Pose {
            x_m: info.start_x_m,
            y_m: info.start_y_m,
            psi_rad: info.start_psi_deg.to_radians(),
        };
        let goal = (info.goal_x_m, info.goal_y_m);
        let c = AtomicBool::new(false);
        let mut p = Planner::new(VehicleParams::default(), policy.clone(), params, 0.2).unwrap();
        let r = p.plan(&f, &o, start, goal, &c).unwrap();
        assert_eq!(r.outcome, Outcome::Reached, "variant {variant}");
        // Drive a little along the route, then the object is revealed.
        let here = r.route.as_ref().unwrap().samples[20];
        let here = Pose {
            x_m: here.x_m,
            y_m: here.y_m,
            psi_rad: here.psi_rad,
        };
        let last = &sc.increments[n - 1];
        let changes = map.apply(&last.header, &last.cells).unwrap();
        let stats = comp.update(&map, &changes, &mut f).unwrap();
        let o2 = Obstacles::from_map(&map);
        // The default repair rejoins the withdrawn route beyond the object
        // (docs/design.md §6): reached, clear, and the old route's last step kept.
        let mut joined = p.clone();
        assert_eq!(
            joined
                .on_field_update(&f, &o2, &stats.recomputed_cells)
                .unwrap(),
            RetainDecision::Withdraw
        );
        let rj = joined.repair(&f, &o2, here, &c).unwrap().unwrap();
        assert_eq!(rj.outcome, Outcome::Reached, "variant {variant}");
        let rjr = rj.route.unwrap();
        let cat = SurfaceCatalogue::builtin();
        let a = assess(&rjr, &inputs(&map, &f, &o2, &joined, &cat, goal)).unwrap();
        assert_eq!(a.violations.count(), 0, "variant {variant}");
        if rj.rejoined {
            rejoined += 1;
            let old = r.route.as_ref().unwrap();
            assert_eq!(rjr.steps.last(), old.steps.last(), "variant {variant}");
            assert_eq!(rjr.tail, old.tail, "variant {variant}");
        }
        // The plain repair (no rejoin) on the retained graph == a fresh plan.
        p.set_repair_rejoin(false);
        let d = p.on_field_update(&f, &o2, &stats.recomputed_cells).unwrap();
        assert_eq!(d, RetainDecision::Withdraw, "variant {variant}");
        let rep = p.repair(&f, &o2, here, &c).unwrap().unwrap();
        assert_eq!(rep.outcome, Outcome::Reached, "variant {variant}");
        let rr = rep.route.unwrap();
        let a = assess(&rr, &inputs(&map, &f, &o2, &p, &cat, goal)).unwrap();
        assert_eq!(a.violations.count(), 0);
        let mut fresh =
            Planner::new(VehicleParams::default(), policy.clone(), params, 0.2).unwrap();
        let rf = fresh.plan(&f, &o2, here, goal, &c).unwrap();
        assert_eq!(rf.outcome, Outcome::Reached);
        let rf = rf.route.unwrap();
        assert_eq!(
            rr.steps, rf.steps,
            "variant {variant}: retained and fresh graphs differ"
        );
    }
    eprintln!("hidden object: {rejoined} of {VARIANTS} repairs rejoined the withdrawn route");
    if params.shortcut_checks == 0 {
        assert!(rejoined > 0, "no repair rejoined the withdrawn route");
    }
}
