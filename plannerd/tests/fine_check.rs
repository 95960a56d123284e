//! The independent fine checker on deliberately broken routes: breaks of the step
//! chain, a start away from the requested pose, speeds beyond the lateral bound.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::*;
use plannerd::Shape;
use plannerd::{fine_check, Obstacles, Violations};
use plannerd::{Outcome, Planner, PlannerParams, Pose, Route};
use std::sync::atomic::AtomicBool;
use terrain::QueryField;
use terrain::{Heading, Policy, VehicleParams};

const START: Pose = Pose {
    x_m: 4.1,
    y_m: 4.1,
    psi_rad: 0.0,
};

/// A planner and a checked, turning route with speeds on open ground, made of
/// lattice steps (no shortcuts: the tests break the step chain).
fn setup() -> (Planner, QueryField, Obstacles, Route) {
    let (_, o, f) = open_ground();
    let v = VehicleParams::default();
    let params = PlannerParams {
        shortcut_checks: 0,
        ..PlannerParams::default()
    };
    let mut p = Planner::new(v, Policy::default(), params, 0.2).unwrap();
    let r = p
        .plan(&f, &o, START, (35.0, 19.0), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    (p, f, o, r.route.unwrap())
}

fn check(p: &Planner, r: &Route, f: &QueryField, o: &Obstacles) -> Violations {
    let q = p.params();
    fine_check(
        r,
        p.primitive_set(),
        f,
        o,
        p.vehicle(),
        p.policy(),
        q.check_spacing_m,
        q.check_angle_rad,
    )
}

#[test]
fn the_planned_route_is_clear_and_records_its_start() {
    let (p, f, o, r) = setup();
    assert_eq!(r.requested_start, Some(START));
    let v = check(&p, &r, &f, &o);
    assert!(v.is_clear(), "{v:?}");
    assert!(v.samples > 0);
}

#[test]
fn a_gap_between_steps_is_a_discontinuity() {
    let (p, f, o, mut r) = setup();
    // Shift every step from the third on (and the final connection) by one cell
    // east: one join breaks.
    for st in &mut r.steps[2..] {
        st.cell += 1;
    }
    if let Some(t) = r.tail.as_mut() {
        t.x_m += 0.2;
    }
    let v = check(&p, &r, &f, &o);
    assert!(!v.is_clear(), "{v:?}");
    assert_eq!(v.discontinuities, 1, "{v:?}");
    assert_eq!(v.count(), 1, "the shifted steps are otherwise fine: {v:?}");
}

#[test]
fn a_heading_jump_between_steps_is_a_discontinuity() {
    let (p, f, o, mut r) = setup();
    // Turn a straight step (not the first) to the next heading bin: the body heading
    // no longer continues from the previous step's end.
    let k = 1 + r.steps[1..]
        .iter()
        .position(|st| {
            p.primitive_set().from_heading(st.start)[st.prim as usize].shape == Shape::Straight
        })
        .expect("a straight step after the first");
    let st = &mut r.steps[k];
    st.start = Heading::new((st.start.index() as u8 + 1) % 8);
    let v = check(&p, &r, &f, &o);
    assert!(!v.is_clear(), "{v:?}");
    assert!(v.discontinuities >= 1, "{v:?}");
}

#[test]
fn a_step_naming_no_primitive_is_reported_not_a_panic() {
    let (p, f, o, mut r) = setup();
    r.steps[1].prim = 200;
    assert!(check(&p, &r, &f, &o).discontinuities >= 1);
    assert!(!p.route_feasible(&r, &f, &o));
    let (p, f, o, mut r) = setup();
    r.steps[1].cell = u32::MAX;
    assert!(check(&p, &r, &f, &o).discontinuities >= 1);
}

#[test]
fn the_route_must_start_at_the_requested_pose_within_the_snap() {
    let (p, f, o, r) = setup();
    // Within the snap of the start cell (half a diagonal, half a bin): clear.
    let near = Pose {
        x_m: 4.05,
        y_m: 4.19,
        psi_rad: 20f64.to_radians(),
    };
    assert!(check(&p, &r.clone().with_requested_start(near), &f, &o).is_clear());
    for far in [
        Pose { x_m: 5.1, ..START },
        Pose {
            psi_rad: 30f64.to_radians(),
            ..START
        },
        Pose {
            psi_rad: f64::NAN,
            ..START
        },
    ] {
        let v = check(&p, &r.clone().with_requested_start(far), &f, &o);
        assert_eq!(v.discontinuities, 1, "{far:?}: {v:?}");
    }
    // A stationary route is checked against its requested start too.
    let still = Route::stationary(4.1, 4.1, 0.0);
    assert!(check(&p, &still.clone().with_requested_start(START), &f, &o).is_clear());
    let moved = Pose { x_m: 6.0, ..START };
    assert_eq!(
        check(&p, &still.with_requested_start(moved), &f, &o).discontinuities,
        1
    );
}

#[test]
fn speeds_beyond_the_lateral_bound_on_arcs_are_turning_violations() {
    let (p, f, o, mut r) = setup();
    let veh = p.vehicle();
    // The profile caps arcs at √(a_safe·R_turn) < v_nom: going faster violates u ≤ 1.
    let cap = (veh.a_safe_mps2 * veh.turning_radius_m).sqrt();
    assert!(cap < veh.v_nom_mps);
    let conn_arc_m: f64 = r
        .head
        .iter()
        .chain(r.tail.iter())
        .flat_map(|c| c.pieces.iter())
        .filter(|pc| pc.kappa != 0.0)
        .map(|pc| pc.length_m)
        .sum();
    let arc_m: f64 = r
        .steps
        .iter()
        .map(|st| p.primitive_set().from_heading(st.start)[st.prim as usize].arc_m)
        .sum::<f64>()
        + conn_arc_m;
    assert!(arc_m > 0.0, "the route turns");
    for s in &mut r.samples {
        s.v_mps = veh.v_nom_mps;
    }
    let v = check(&p, &r, &f, &o);
    assert!(v.turning > 0, "{v:?}");
    assert!(!v.is_clear());
    // Only the arcs (plus at most one fine interval at each of their ends) violate.
    assert!(v.turning_m <= arc_m + 1e-6, "{} > {arc_m}", v.turning_m);
    assert!(v.turning_m > 0.9 * arc_m, "{} vs {arc_m}", v.turning_m);
}
