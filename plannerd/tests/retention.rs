//! Retention after a field update judges the route by the plan-time acceptance: the
//! search's coarse checks and the independent fine checker (docs/design.md §6).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::*;
use ipc_types::reasons;
use plannerd::PrimitiveSet;
use plannerd::{fine_check, primitive_clear, primitive_k_integral, Obstacles};
use plannerd::{Outcome, Planner, PlannerParams, Pose, RetainDecision, Route};
use std::collections::BTreeSet;
use std::sync::atomic::AtomicBool;
use terrain::QueryField;
use terrain::{GridGeometry, Heading, Policy, VehicleParams};

/// (cell, heading bin) pairs of the search's K samples.
fn coarse_pairs(route: &Route, prims: &PrimitiveSet, g: &GridGeometry) -> BTreeSet<(usize, u8)> {
    let mut out = BTreeSet::new();
    for st in &route.steps {
        let p = &prims.from_heading(st.start)[st.prim as usize];
        let (ci, cj) = g.cell_of(st.cell as usize);
        for q in &p.samples {
            let i = (i64::from(ci) + i64::from(q.di)) as u32;
            let j = (i64::from(cj) + i64::from(q.dj)) as u32;
            out.insert((g.index(i, j), q.heading.index() as u8));
        }
    }
    out
}

/// (cell, heading bin) pairs at the nearest cell of poses along the exact geometry
/// every `spacing_m`.
fn fine_pairs(
    route: &Route,
    prims: &PrimitiveSet,
    g: &GridGeometry,
    spacing_m: f64,
) -> BTreeSet<(usize, u8)> {
    let r = f64::from(g.resolution_m);
    let mut out = BTreeSet::new();
    for st in &route.steps {
        let p = &prims.from_heading(st.start)[st.prim as usize];
        let (ci, cj) = g.cell_of(st.cell as usize);
        let (cx, cy) = g.cell_center(ci, cj);
        let len = p.length_m;
        let n = (len / spacing_m).ceil() as usize;
        for k in 0..=n {
            let (x, y, psi) = prims.body_pose_at(p, cx, cy, len * k as f64 / n as f64);
            let i = ((x - g.origin_x_m) / r - 0.5).round() as u32;
            let j = ((y - g.origin_y_m) / r - 0.5).round() as u32;
            let h = Heading::nearest(psi);
            out.insert((g.index(i, j), h.index() as u8));
        }
    }
    out
}

fn forbid(f: &QueryField, cell: usize, h: u8) -> QueryField {
    let mut f2 = f.clone();
    let hc = &mut f2.cells_mut()[cell].headings[usize::from(h)];
    hc.reasons = reasons::PITCH;
    hc.k = f32::INFINITY;
    f2
}

#[test]
fn a_pair_only_the_fine_checker_sees_withdraws_the_route() {
    let (g, o, f) = open_ground();
    let v = VehicleParams::default();
    // A route of lattice steps (no shortcuts): the test compares the steps' K
    // samples with the fine checker's.
    let params = PlannerParams {
        shortcut_checks: 0,
        ..PlannerParams::default()
    };
    let mut p = Planner::new(v.clone(), Policy::default(), params, 0.2).unwrap();
    let start = Pose {
        x_m: 4.1,
        y_m: 4.1,
        psi_rad: 0.0,
    };
    let r = p
        .plan(&f, &o, start, (35.0, 19.0), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    let route = r.route.unwrap();
    let prims = p.primitive_set().clone();
    let params = *p.params();
    let coarse = coarse_pairs(&route, &prims, &g);
    let fine = fine_pairs(&route, &prims, &g, params.check_spacing_m);
    // A pair the fine checker flags once inadmissible but no K sample touches.
    let (cell, h, f2) = fine
        .difference(&coarse)
        .map(|&(cell, h)| (cell, h, forbid(&f, cell, h)))
        .find(|(_, _, f2)| {
            fine_check(
                &route,
                &prims,
                f2,
                &o,
                &v,
                p.policy(),
                params.check_spacing_m,
                params.check_angle_rad,
            )
            .inadmissible
                > 0
        })
        .expect("the route crosses a pair between its 10 cm K samples");
    // The search's own checks still pass on the updated field.
    assert!(route.steps.iter().all(|st| {
        let prim = &prims.from_heading(st.start)[st.prim as usize];
        let (i, j) = g.cell_of(st.cell as usize);
        primitive_k_integral(&f2, prim, i64::from(i), i64::from(j)).is_some()
            && primitive_clear(&o, prim, i64::from(i), i64::from(j))
    }));
    assert!(!p.route_feasible(&route, &f2, &o));
    assert_eq!(
        p.on_field_update(&f2, &o, &[cell as u32]).unwrap(),
        RetainDecision::Withdraw,
        "cell {cell} h{h}"
    );
    assert!(p.route().is_none());
}

#[test]
fn a_soft_cost_change_on_the_route_keeps_it() {
    let (g, o, f) = open_ground();
    let v = VehicleParams::default();
    let mut p = Planner::new(v.clone(), Policy::default(), PlannerParams::default(), 0.2).unwrap();
    let start = Pose {
        x_m: 4.1,
        y_m: 4.1,
        psi_rad: 0.0,
    };
    let r = p
        .plan(&f, &o, start, (35.0, 19.0), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    let f2 = field(&g, &o, &v, |_, _, _| 1.7);
    let changed = changed_cells(&f, &f2);
    assert_eq!(
        p.on_field_update(&f2, &o, &changed).unwrap(),
        RetainDecision::Retain
    );
    assert_eq!(p.route(), r.route.as_ref());
}

/// A wall closing the goal's pocket: the repair answers `NoRoute` with the
/// reachability probe as without it (crate::reach), but without D* Lite raising the
/// region it had settled (no grid expansions).
#[test]
fn a_goal_cut_off_by_an_update_is_no_route_from_the_probe_as_from_d_star_lite() {
    let (g, o, f) = open_ground();
    let v = VehicleParams::default();
    let start = Pose {
        x_m: 4.1,
        y_m: 4.1,
        psi_rad: 0.0,
    };
    let goal = (35.0, 19.0);
    // A closed 0.4 m thick square ring, 3 m from the goal on each side.
    let ring = [
        (31.8, 15.8, 38.2, 16.2),
        (31.8, 21.8, 38.2, 22.2),
        (31.8, 15.8, 32.2, 22.2),
        (37.8, 15.8, 38.2, 22.2),
    ];
    let o2 = Obstacles::new(g, blocked_regions(&g, &ring));
    let f2 = field(&g, &o2, &v, |_, _, _| 1.0);
    let changed = changed_cells(&f, &f2);
    let mut outcomes = Vec::new();
    // 1024 cells per side hold the ring's inside (≈ 900 cells) and make the probe
    // run after 1024 D* Lite expansions (the default waits for 16,384).
    for probe_cells in [1024, 0] {
        let params = PlannerParams {
            reach_probe_cells: probe_cells,
            ..PlannerParams::default()
        };
        let mut p = Planner::new(v.clone(), Policy::default(), params, 0.2).unwrap();
        let cancel = AtomicBool::new(false);
        let r = p.plan(&f, &o, start, goal, &cancel).unwrap();
        assert_eq!(r.outcome, Outcome::Reached);
        assert_eq!(
            p.on_field_update(&f2, &o2, &changed).unwrap(),
            RetainDecision::Withdraw
        );
        let repair = p.repair(&f2, &o2, start, &cancel).unwrap().unwrap();
        assert!(repair.route.is_none());
        outcomes.push((repair.outcome, repair.grid_expansions));
    }
    assert_eq!(outcomes[0], (Outcome::NoRoute, 1024), "with the probe");
    assert_eq!(outcomes[1].0, Outcome::NoRoute, "D* Lite alone");
    assert!(
        outcomes[1].1 > 4 * 1024,
        "D* Lite raised its region: {outcomes:?}"
    );
}
