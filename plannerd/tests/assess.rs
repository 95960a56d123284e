//! Assessment metrics on a synthetic flat map compiled by costd.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use costd::{Compiler, Method, QueryField};
use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
use plannerd::Obstacles;
use plannerd::{assess, AssessInputs};
use plannerd::{AssessError, Outcome, Planner, PlannerParams, Pose, Route};
use std::sync::atomic::AtomicBool;
use terrain::catalogue::sinkage_cost;
use terrain::{GridGeometry, MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Flat dirt (ID 3, γ = 1); cells with x < `inferred_below_m` carry the INFERRED
/// flag; cells with x > `unlabelled_above_m` have no surface label.
fn map(inferred_below_m: f64, unlabelled_above_m: f64) -> TerrainMap {
    let g = GridGeometry::new(0.0, 0.0, 0.2, 200, 120).unwrap();
    let mut m = TerrainMap::new(g, 7, MapParams::default()).unwrap();
    let cells: Vec<MapCell> = (0..g.len())
        .map(|c| {
            let (i, j) = g.cell_of(c);
            let (x, _) = g.cell_center(i, j);
            let mut flags = cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED;
            if x < inferred_below_m {
                flags |= cell_flags::INFERRED;
            }
            let labelled = x <= unlabelled_above_m;
            if !labelled {
                flags &= !cell_flags::SURFACE_OBSERVED;
            }
            MapCell {
                z_support_m: 0.0,
                z_upper_m: 0.0,
                confidence: if labelled { 1.0 } else { 0.0 },
                surface: if labelled { 3 } else { 0 },
                flags,
                reserved: 0,
            }
        })
        .collect();
    let h = MapIncrementHeader {
        flags: increment_flags::NEW_MAP,
        patch_w: g.width,
        patch_h: g.height,
        ..m.header_template()
    };
    m.apply(&h, &cells).unwrap();
    m
}

fn plan(m: &TerrainMap, start: Pose, goal: (f64, f64)) -> (Planner, QueryField, Obstacles, Route) {
    let v = VehicleParams::default();
    let policy = Policy::builtin("A").unwrap();
    let cat = SurfaceCatalogue::builtin();
    let f = Compiler::new(&v, &policy, Method::Vctp, &cat, 0.2)
        .unwrap()
        .full(m)
        .unwrap();
    let o = Obstacles::from_map(m);
    let mut p = Planner::new(v, policy, PlannerParams::default(), 0.2).unwrap();
    let r = p
        .plan(&f, &o, start, goal, &AtomicBool::new(false))
        .unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    (p, f, o, r.route.unwrap())
}

fn inputs<'a>(
    m: &'a TerrainMap,
    f: &'a QueryField,
    o: &'a Obstacles,
    p: &'a Planner,
    cat: &'a SurfaceCatalogue,
    goal: (f64, f64),
) -> AssessInputs<'a> {
    AssessInputs {
        map: m,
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

fn run(m: &TerrainMap, start: Pose, goal: (f64, f64)) -> plannerd::Assessment {
    let (p, f, o, route) = plan(m, start, goal);
    let cat = SurfaceCatalogue::builtin();
    assess(&route, &inputs(m, &f, &o, &p, &cat, goal)).unwrap()
}

#[test]
fn straight_route_on_flat_dirt() {
    let m = map(-1.0, 100.0);
    let a = run(
        &m,
        Pose {
            x_m: 5.1,
            y_m: 12.1,
            psi_rad: 0.0,
        },
        (30.0, 12.1),
    );
    let x = &a.metrics;
    let v = VehicleParams::default();
    let dirt = SurfaceCatalogue::builtin().get(3).cloned().unwrap();
    let c = sinkage_cost(
        &dirt,
        v.wheel_loads_kn()[0],
        v.wheel_radius_m,
        v.wheel_width_m,
    );
    assert!(x.reached);
    // The route ends at the goal itself (exact final connection): 30.0 − 5.1 m.
    assert!((x.length_m - 24.9).abs() < 1e-6, "{}", x.length_m);
    assert_eq!(x.gear_changes, 0);
    assert!((x.c_z - 1.0).abs() < 1e-12 && (x.c_s - 1.0).abs() < 1e-12);
    assert!((x.t_known.unwrap() - c).abs() < 1e-9);
    assert!(x.f_bar.unwrap().abs() < 1e-6);
    assert!(x.u_bar.abs() < 1e-12);
    assert!(x.g_bar.abs() < 1e-12, "straight: no turning demand");
    let w: f64 = 4.0 + 4.0 + 0.5 + 1.0;
    assert!((x.q.unwrap() - 4.0 * c / w).abs() < 1e-6);
    assert!((x.t_bounds.0 - c).abs() < 1e-9 && (x.t_bounds.1 - c).abs() < 1e-9);
    assert_eq!(a.violations.count(), 0);
}

#[test]
fn coverage_excludes_inferred_and_unlabelled_ground_and_turns_cost() {
    // Inferred start patch x < 10 m; no labels beyond x = 25 m; goal off-axis.
    let m = map(10.0, 25.0);
    let a = run(
        &m,
        Pose {
            x_m: 5.1,
            y_m: 6.1,
            psi_rad: 0.0,
        },
        (34.0, 16.0),
    );
    let x = &a.metrics;
    assert!(x.c_z > 0.5 && x.c_z < 0.95, "C_Z {}", x.c_z);
    assert!(x.c_s > 0.4 && x.c_s < 0.95, "C_S {}", x.c_s);
    // Unlabelled contacts are unknown evidence: Ū = 1 − C_S here (γ = 1 elsewhere).
    assert!((x.u_bar - (1.0 - x.c_s)).abs() < 1e-9);
    assert!(x.g_bar > 0.0, "the route turns");
    let (lo, hi) = x.t_bounds;
    assert!((hi - lo - (1.0 - x.c_s)).abs() < 1e-12);
    assert_eq!(a.violations.count(), 0);
}

#[test]
fn grids_that_differ_are_an_error_not_a_panic() {
    let m = map(-1.0, 100.0);
    let goal = (30.0, 12.1);
    let start = Pose {
        x_m: 5.1,
        y_m: 12.1,
        psi_rad: 0.0,
    };
    let (p, f, o, route) = plan(&m, start, goal);
    let cat = SurfaceCatalogue::builtin();
    // A field and an obstruction layer of a smaller grid than the map's.
    let small = GridGeometry::new(0.0, 0.0, 0.2, 50, 50).unwrap();
    let f_small = QueryField::from_cells(small, vec![Default::default(); small.len()]).unwrap();
    let o_small = Obstacles::new(small, vec![false; small.len()]);
    for (field, obstacles) in [(&f_small, &o_small), (&f_small, &o), (&f, &o_small)] {
        let r = assess(&route, &inputs(&m, field, obstacles, &p, &cat, goal));
        assert!(
            matches!(r, Err(AssessError::GeometryMismatch { .. })),
            "{r:?}"
        );
    }
    assert!(assess(&route, &inputs(&m, &f, &o, &p, &cat, goal)).is_ok());
}

/// F̄ is the directional attitude use of the fitted pitch/roll, the same for every
/// method: a route assessed on the Baseline field (whose finite F is 0) must get the
/// F̄ it gets on the VCTP field.
#[test]
fn f_bar_does_not_depend_on_the_planning_method() {
    use terrain::scenario::{generate, Family};
    let sc = generate(Family::CrossSlope, 0).unwrap();
    let rec = terrain::recording::Recording {
        increments: sc.increments,
        scenario: None,
    };
    let m = terrain::recording::validate(&rec).unwrap();
    let v = VehicleParams::default();
    let policy = Policy::builtin("B").unwrap();
    let cat = SurfaceCatalogue::builtin();
    let field = |method| {
        Compiler::new(&v, &policy, method, &cat, 0.2)
            .unwrap()
            .full(&m)
            .unwrap()
    };
    let (base, vctp) = (field(Method::Baseline), field(Method::Vctp));
    let o = Obstacles::from_map(&m);
    let mut p = Planner::new(v.clone(), policy.clone(), PlannerParams::default(), 0.2).unwrap();
    let start = Pose {
        x_m: sc.info.start_x_m,
        y_m: sc.info.start_y_m,
        psi_rad: sc.info.start_psi_deg.to_radians(),
    };
    let goal = (sc.info.goal_x_m, sc.info.goal_y_m);
    let r = p
        .plan(&base, &o, start, goal, &AtomicBool::new(false))
        .unwrap();
    let route = r.route.unwrap();
    let on_base = assess(&route, &inputs(&m, &base, &o, &p, &cat, goal)).unwrap();
    let on_vctp = assess(&route, &inputs(&m, &vctp, &o, &p, &cat, goal)).unwrap();
    let (fb, fv) = (
        on_base.metrics.f_bar.unwrap(),
        on_vctp.metrics.f_bar.unwrap(),
    );
    assert!(
        fv > 0.05,
        "the direct off-camber route uses attitude: F̄ = {fv}"
    );
    assert!(
        (fb - fv).abs() < 1e-12,
        "baseline field F̄ {fb} vs vctp field {fv}"
    );
}
