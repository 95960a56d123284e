//! Lattice planning on synthetic fields: open ground, forced reverse manoeuvres,
//! withdraw-and-repair with retained versus fresh D* Lite graphs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::*;
use plannerd::Direction;
use plannerd::{fine_check, Obstacles};
use plannerd::{Outcome, Planner, PlannerParams, Pose, RetainDecision};
use std::sync::atomic::AtomicBool;
use terrain::{Policy, VehicleParams};

fn planner() -> Planner {
    Planner::new(
        VehicleParams::default(),
        Policy::default(),
        PlannerParams::default(),
        0.2,
    )
    .unwrap()
}

fn no_violations(p: &Planner, r: &plannerd::Route, f: &terrain::QueryField, o: &Obstacles) {
    let v = fine_check(
        r,
        p.primitive_set(),
        f,
        o,
        p.vehicle(),
        p.policy(),
        0.0125,
        0.5f64.to_radians(),
    );
    assert!(v.is_clear(), "{v:?}");
}

#[test]
fn open_ground_reaches_the_goal_forward() {
    let (_, o, f) = open_ground();
    let mut p = planner();
    let cancel = AtomicBool::new(false);
    let start = Pose {
        x_m: 4.1,
        y_m: 4.1,
        psi_rad: 0.0,
    };
    let r = p.plan(&f, &o, start, (35.0, 19.0), &cancel).unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    let route = r.route.unwrap();
    let (x, y, _) = route.end_pose().unwrap();
    assert!((x - 35.0).hypot(y - 19.0) <= 1.0);
    assert_eq!(route.gear_changes, 0);
    assert!(route.samples.iter().all(|s| s.dir == Direction::Forward));
    // Straight-line distance 34.9 m; the lattice route is not much longer.
    assert!(
        route.length_m > 33.0 && route.length_m < 40.0,
        "{}",
        route.length_m
    );
    for w in route.samples.windows(2) {
        assert!(w[1].s_m - w[0].s_m <= 0.1 + 1e-9);
    }
    no_violations(&p, &route, &f, &o);
}

#[test]
fn goal_behind_in_a_dead_end_corridor_is_reached_in_reverse() {
    let g = geometry(40.0, 12.0);
    // Corridor 3.8 m wide: too narrow to turn the 4.4 × 3.4 m clearance rectangle.
    let obst = free_regions(&g, &[(0.0, 4.0, 30.0, 8.0)]);
    let o = Obstacles::new(g, obst);
    let f = field(&g, &o, &VehicleParams::default(), |_, _, _| 1.0);
    let mut p = planner();
    let start = Pose {
        x_m: 20.1,
        y_m: 6.1,
        psi_rad: 0.0,
    };
    let r = p
        .plan(&f, &o, start, (6.0, 6.0), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    let route = r.route.unwrap();
    assert_eq!(route.gear_changes, 0);
    assert!(route.samples.iter().all(|s| s.dir == Direction::Reverse));
    // The body keeps facing east on the lattice; the final connection to the goal
    // (6.0, 6.0), half a cell off the lattice row, turns it by a degree or two.
    assert!(route.steps.iter().all(|st| st.start.index() == 0));
    assert!(
        route
            .samples
            .iter()
            .all(|s| s.psi_rad.abs() < 3f64.to_radians()),
        "body keeps facing east"
    );
    let end = route.end_pose().unwrap();
    assert!(
        (end.0 - 6.0).hypot(end.1 - 6.0) < 1e-6,
        "exact goal: {end:?}"
    );
    no_violations(&p, &route, &f, &o);
}

#[test]
fn t_junction_needs_exactly_one_gear_change() {
    // Start facing a dead end in a narrow corridor; the goal lies up a long side
    // branch behind the start. Reverse out past the branch, then drive forward up it.
    let g = geometry(30.0, 40.0);
    let obst = free_regions(&g, &[(1.0, 3.0, 20.0, 7.0), (1.0, 1.0, 12.0, 39.0)]);
    let o = Obstacles::new(g, obst);
    let f = field(&g, &o, &VehicleParams::default(), |_, _, _| 1.0);
    let mut p = planner();
    let start = Pose {
        x_m: 16.1,
        y_m: 5.1,
        psi_rad: 0.0,
    };
    let r = p
        .plan(&f, &o, start, (6.5, 35.0), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(r.outcome, Outcome::Reached, "{:?}", r.lattice_expansions);
    let route = r.route.unwrap();
    assert_eq!(route.gear_changes, 1);
    assert_eq!(route.samples[0].dir, Direction::Reverse);
    assert_eq!(route.samples.last().unwrap().dir, Direction::Forward);
    // Speeds: zero at start, goal and on both sides of the gear change.
    let s = &route.samples;
    assert_eq!(s[0].v_mps, 0.0);
    assert_eq!(s.last().unwrap().v_mps, 0.0);
    let k = s.windows(2).position(|w| w[0].dir != w[1].dir).unwrap();
    assert_eq!((s[k].v_mps, s[k + 1].v_mps), (0.0, 0.0));
    assert!(s.iter().any(|x| x.v_mps > 1.0));
    no_violations(&p, &route, &f, &o);
}

#[test]
fn outcomes_for_bad_queries() {
    let g = geometry(20.0, 12.0);
    let o = Obstacles::new(g, blocked_regions(&g, &[(9.0, 0.0, 11.0, 12.0)]));
    let f = field(&g, &o, &VehicleParams::default(), |_, _, _| 1.0);
    let mut p = planner();
    let c = AtomicBool::new(false);
    let start = Pose {
        x_m: 4.1,
        y_m: 6.1,
        psi_rad: 0.0,
    };
    assert_eq!(
        p.plan(&f, &o, start, (50.0, 6.0), &c).unwrap().outcome,
        Outcome::GoalOutsideMap
    );
    let bad = Pose {
        x_m: 9.5,
        y_m: 6.0,
        psi_rad: 0.0,
    };
    assert_eq!(
        p.plan(&f, &o, bad, (16.0, 6.0), &c).unwrap().outcome,
        Outcome::StartInadmissible
    );
    // A wall across the map: no route.
    assert_eq!(
        p.plan(&f, &o, start, (16.0, 6.0), &c).unwrap().outcome,
        Outcome::NoRoute
    );
    // Already within the goal tolerance (but inside the turning circle): reached
    // exactly all the same.
    let r = p.plan(&f, &o, start, (4.5, 6.5), &c).unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    assert!(r.goal_distance_m.unwrap() < 1e-6);
    assert!(r.start_offset_m.unwrap() < 1e-6);
    // At the goal (within 5 cm): reached, a one-sample route at the start pose.
    let r = p.plan(&f, &o, start, (4.13, 6.12), &c).unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    assert_eq!(r.route.unwrap().samples.len(), 1);
    let cancelled = AtomicBool::new(true);
    let o2 = Obstacles::new(g, vec![false; g.len()]);
    let f2 = field(&g, &o2, &VehicleParams::default(), |_, _, _| 1.0);
    let far = Pose {
        x_m: 3.1,
        y_m: 3.1,
        psi_rad: 0.0,
    };
    let r = p.plan(&f2, &o2, far, (17.0, 9.0), &cancelled).unwrap();
    assert_eq!(r.outcome, Outcome::Cancelled);
    // The grid guidance itself stops at its next cancel check, before the lattice.
    assert!(r.grid_expansions <= plannerd::CANCEL_CHECK_EVERY);
    assert_eq!(r.lattice_expansions, 0);
    let no_time = PlannerParams {
        time_budget: std::time::Duration::ZERO,
        ..Default::default()
    };
    let mut z = Planner::new(VehicleParams::default(), Policy::default(), no_time, 0.2).unwrap();
    assert_eq!(
        z.plan(&f2, &o2, far, (17.0, 9.0), &c).unwrap().outcome,
        Outcome::BudgetExhausted
    );
    let tight = PlannerParams {
        lattice_expansions: 10,
        ..Default::default()
    };
    let mut q = Planner::new(VehicleParams::default(), Policy::default(), tight, 0.2).unwrap();
    assert_eq!(
        q.plan(&f2, &o2, far, (17.0, 9.0), &c).unwrap().outcome,
        Outcome::BudgetExhausted
    );
}

#[test]
fn hidden_object_withdraws_and_repairs_identically_on_retained_and_fresh_graphs() {
    let (g, o1, f1) = open_ground();
    let v = VehicleParams::default();
    let mut p = planner();
    // Graph reuse: the repair is a plain replan (no rejoin), equal to a fresh one.
    p.set_repair_rejoin(false);
    let c = AtomicBool::new(false);
    let start = Pose {
        x_m: 4.1,
        y_m: 12.1,
        psi_rad: 0.0,
    };
    let goal = (36.0, 12.0);
    let r1 = p.plan(&f1, &o1, start, goal, &c).unwrap();
    assert_eq!(r1.outcome, Outcome::Reached);
    // A soft-cost change elsewhere keeps the route.
    let f_soft = field(&g, &o1, &v, |x, _, _| if x < 2.0 { 1.5 } else { 1.0 });
    let soft = changed_cells(&f1, &f_soft);
    assert_eq!(
        p.on_field_update(&f_soft, &o1, &soft).unwrap(),
        RetainDecision::Retain
    );
    // A hidden object appears on the route.
    let obj = (19.0, 11.0, 21.0, 13.0);
    let o2 = Obstacles::new(g, blocked_regions(&g, &[obj]));
    let f2 = field(&g, &o2, &v, |x, _, _| if x < 2.0 { 1.5 } else { 1.0 });
    let changed = changed_cells(&f_soft, &f2);
    assert_eq!(
        p.on_field_update(&f2, &o2, &changed).unwrap(),
        RetainDecision::Withdraw
    );
    assert!(p.route().is_none());
    let here = Pose {
        x_m: 8.1,
        y_m: 12.1,
        psi_rad: 0.0,
    };
    let repaired = p.repair(&f2, &o2, here, &c).unwrap().unwrap();
    assert_eq!(repaired.outcome, Outcome::Reached);
    let rr = repaired.route.unwrap();
    no_violations(&p, &rr, &f2, &o2);
    // Fresh graph from the same pose.
    let mut fresh = planner();
    let rf = fresh.plan(&f2, &o2, here, goal, &c).unwrap();
    assert_eq!(rf.outcome, Outcome::Reached);
    let rf = rf.route.unwrap();
    assert_eq!(rr.steps, rf.steps);
    assert_eq!(rr.cost_j.to_bits(), rf.cost_j.to_bits());
    // The repaired route avoids the object by its clearance.
    for s in &rr.samples {
        assert!(!o2.rect_hits(s.x_m, s.y_m, s.psi_rad, 2.2, 1.7));
    }
}

#[test]
fn primitives_follow_the_field_resolution_not_the_constructor_guess() {
    let (g, o, f) = open_ground();
    let c = AtomicBool::new(false);
    let start = Pose {
        x_m: 4.1,
        y_m: 4.1,
        psi_rad: 0.0,
    };
    let goal = (35.0, 19.0);
    // Built for 0.5 m; the first field is 0.2 m.
    let mut p = Planner::new(
        VehicleParams::default(),
        Policy::default(),
        PlannerParams::default(),
        0.5,
    )
    .unwrap();
    let r = p.plan(&f, &o, start, goal, &c).unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    assert_eq!(
        p.primitive_set().params().resolution_m,
        f64::from(g.resolution_m)
    );
    let route = r.route.unwrap();
    for w in route.samples.windows(2) {
        let d = (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m);
        assert!(d <= 0.1 + 1e-6, "sample gap {d} m");
    }
    no_violations(&p, &route, &f, &o);
    let fresh = planner().plan(&f, &o, start, goal, &c).unwrap();
    assert_eq!(fresh.route.unwrap().steps, route.steps);
}

#[test]
fn non_finite_start_or_goal_is_a_closed_outcome() {
    let g = geometry(20.0, 12.0);
    let o = Obstacles::new(g, vec![false; g.len()]);
    let f = field(&g, &o, &VehicleParams::default(), |_, _, _| 1.0);
    let mut p = planner();
    let c = AtomicBool::new(false);
    let start = Pose {
        x_m: 4.1,
        y_m: 6.1,
        psi_rad: 0.0,
    };
    let goal = (16.0, 6.0);
    assert_eq!(
        p.plan(&f, &o, start, goal, &c).unwrap().outcome,
        Outcome::Reached
    );
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for s in [
            Pose {
                psi_rad: bad,
                ..start
            },
            Pose { x_m: bad, ..start },
            Pose { y_m: bad, ..start },
        ] {
            let r = p.plan(&f, &o, s, goal, &c).unwrap();
            assert_eq!(r.outcome, Outcome::StartInadmissible, "{s:?}");
            assert!(r.route.is_none() && p.route().is_none());
        }
        for gl in [(bad, 6.0), (16.0, bad)] {
            let r = p.plan(&f, &o, start, gl, &c).unwrap();
            assert_eq!(r.outcome, Outcome::GoalOutsideMap, "{gl:?}");
        }
    }
}

#[test]
fn an_off_lattice_start_is_left_exactly_in_reverse_when_forward_is_blocked() {
    let g = geometry(40.0, 12.0);
    let obst = free_regions(&g, &[(0.0, 4.0, 30.0, 8.0)]);
    let o = Obstacles::new(g, obst);
    let f = field(&g, &o, &VehicleParams::default(), |_, _, _| 1.0);
    let mut p = planner();
    // Half a cell off the lattice and 3° off the bin, facing the corridor's end wall.
    let start = Pose {
        x_m: 26.0,
        y_m: 6.05,
        psi_rad: 3f64.to_radians(),
    };
    let r = p
        .plan(&f, &o, start, (8.0, 6.0), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    let route = r.route.unwrap();
    let head = route.head.as_ref().expect("a start connection");
    assert_eq!(head.dir, Direction::Reverse);
    let s0 = route.samples[0];
    assert!((s0.x_m - start.x_m).hypot(s0.y_m - start.y_m) < 1e-9);
    assert!((s0.psi_rad - start.psi_rad).abs() < 1e-9);
    assert!(r.start_offset_m.unwrap() < 1e-9);
    assert!(r.goal_distance_m.unwrap() < 1e-6);
    assert_eq!(s0.v_mps, 0.0);
    assert_eq!(route.samples.last().unwrap().v_mps, 0.0);
    no_violations(&p, &route, &f, &o);
}
