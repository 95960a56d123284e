//! plannerd's compact field (`plannerd::CompactField`, 7 B per pair) answers
//! every question the planner, its checkers and the assessment ask exactly as the
//! whole 36-byte field does — except the attitude use F, rounded to 1/65535 — so
//! plans, retention decisions and repairs on it are the same to the bit, on every
//! family of the paper's scenarios.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use common::{compile, planner};
use plannerd::Obstacles;
use plannerd::{assess, AssessInputs};
use plannerd::{AttitudeLimits, CompactField, CostView, FieldStore, RectWrite};
use plannerd::{Planner, Pose};
use std::sync::atomic::AtomicBool;
use terrain::scenario::{self, Family};
use terrain::QueryField;
use terrain::{Heading, Policy, SurfaceCatalogue, TerrainMap};

mod common;

fn assess_on<F: CostView + ?Sized>(
    route: &plannerd::Route,
    map: &TerrainMap,
    field: &F,
    obstacles: &Obstacles,
    p: &Planner,
    goal: (f64, f64),
) -> plannerd::Assessment {
    let cat = SurfaceCatalogue::builtin();
    assess(
        route,
        &AssessInputs::for_planner(p, p.params(), map, field, obstacles, &cat, goal),
    )
    .unwrap()
}

/// Every pair: K (bits), reasons, support, the checker's attitude test and the
/// edge table's rows agree; F within half a quantum.
fn assert_same_answers(q: &QueryField, c: &CompactField, limits: &AttitudeLimits, what: &str) {
    assert_eq!(CostView::geometry(q), CostView::geometry(c));
    let mut over = 0;
    for cell in 0..q.geometry().len() {
        assert_eq!(
            CostView::k_row(q, cell).map(f32::to_bits),
            c.k_row(cell).map(f32::to_bits),
            "{what}: k row of cell {cell}"
        );
        for h in Heading::ALL {
            assert_eq!(
                CostView::k(q, cell, h).map(f32::to_bits),
                c.k(cell, h).map(f32::to_bits),
                "{what}: K of ({cell}, {h:?})"
            );
            assert_eq!(q.reasons(cell, h), c.reasons(cell, h));
            assert_eq!(q.support_known(cell, h), c.support_known(cell, h));
            let ex = q.attitude_exceeded(cell, h, limits);
            over += usize::from(ex);
            assert_eq!(ex, c.attitude_exceeded(cell, h, limits));
            let d = (q.attitude_use(cell, h, limits) - c.attitude_use(cell, h, limits)).abs();
            assert!(d <= 0.5 / 65535.0 + 1e-12, "{what}: F off by {d}");
        }
    }
    eprintln!("{what}: {over} pairs over the attitude limits");
}

#[test]
fn compact_field_plans_retains_and_repairs_like_the_whole_field() {
    let cancel = AtomicBool::new(false);
    for family in Family::ALL {
        for policy_name in ["A", "B"] {
            let policy = Policy::builtin(policy_name).unwrap();
            let limits = AttitudeLimits::of(&policy);
            let sc = scenario::generate(family, 1).unwrap();
            let n = sc.increments.len();
            // Hidden object: plan before the last increment, which reveals the block.
            let before = if family == Family::HiddenObject {
                n - 1
            } else {
                n
            };
            let mut map = common::scenario_map(&sc.increments[..before]);
            let (mut comp, mut qf) = compile(&map, &policy);
            let mut cf = CompactField::from_query_field(&qf, limits);
            let what = format!("{family:?} policy {policy_name}");
            assert_same_answers(&qf, &cf, &limits, &what);
            let o = Obstacles::from_map(&map);
            let info = &sc.info;
            let start = Pose {
                x_m: info.start_x_m,
                y_m: info.start_y_m,
                psi_rad: info.start_psi_deg.to_radians(),
            };
            let goal = (info.goal_x_m, info.goal_y_m);
            let (mut pq, mut pc) = (planner(&policy), planner(&policy));
            let rq = pq.plan(&qf, &o, start, goal, &cancel).unwrap();
            let rc = pc.plan(&cf, &o, start, goal, &cancel).unwrap();
            assert_eq!(rq.outcome, rc.outcome, "{what}");
            assert_eq!(rq.grid_expansions, rc.grid_expansions, "{what}");
            assert_eq!(rq.lattice_expansions, rc.lattice_expansions, "{what}");
            let (Some(routeq), Some(routec)) = (rq.route.as_ref(), rc.route.as_ref()) else {
                assert!(rq.route.is_none() && rc.route.is_none(), "{what}");
                continue;
            };
            assert_eq!(routeq.steps, routec.steps, "{what}");
            assert_eq!(routeq.samples, routec.samples, "{what}");
            let (aq, ac) = (
                assess_on(routeq, &map, &qf, &o, &pq, goal),
                assess_on(routec, &map, &cf, &o, &pc, goal),
            );
            assert_eq!(aq.violations, ac.violations, "{what}");
            let (mq, mc) = (&aq.metrics, &ac.metrics);
            assert_eq!((mq.c_z, mq.c_s, mq.c_f), (mc.c_z, mc.c_s, mc.c_f), "{what}");
            assert_eq!(
                (mq.t_known, mq.u_bar, mq.g_bar),
                (mc.t_known, mc.u_bar, mc.g_bar)
            );
            let df = (mq.f_bar.unwrap_or(0.0) - mc.f_bar.unwrap_or(0.0)).abs();
            assert!(df <= 1e-5, "{what}: F̄ differs by {df}");
            if family != Family::HiddenObject {
                continue;
            }
            // The block appears: the whole field is updated by the compiler, the
            // compact one by writing costd's rectangle, as plannerd's mirror does.
            let last = &sc.increments[n - 1];
            let changes = map.apply(&last.header, &last.cells).unwrap();
            let stats = comp.update(&map, &changes, &mut qf).unwrap();
            let rect = stats.rect.unwrap();
            let w = qf.geometry().width as usize;
            let cells: Vec<_> = (rect.j0..rect.j0 + rect.h)
                .flat_map(|j| {
                    let row = j as usize * w;
                    qf.cells()[row + rect.i0 as usize..row + (rect.i0 + rect.w) as usize].to_vec()
                })
                .collect();
            let mut changed = Vec::new();
            cf.write_rect(
                RectWrite {
                    i0: rect.i0,
                    j0: rect.j0,
                    w: rect.w,
                },
                &cells,
                &mut changed,
            );
            assert!(!changed.is_empty(), "{what}: the block changes the field");
            assert_same_answers(&qf, &cf, &limits, &format!("{what}, after the block"));
            let o2 = Obstacles::from_map(&map);
            let dq = pq
                .on_field_update(&qf, &o2, &stats.recomputed_cells)
                .unwrap();
            let dc = pc.on_field_update(&cf, &o2, &changed).unwrap();
            assert_eq!(dq, dc, "{what}: retention decision");
            let here = routeq.samples[20];
            let here = Pose {
                x_m: here.x_m,
                y_m: here.y_m,
                psi_rad: here.psi_rad,
            };
            let (Some(fq), Some(fc)) = (
                pq.repair(&qf, &o2, here, &cancel).unwrap(),
                pc.repair(&cf, &o2, here, &cancel).unwrap(),
            ) else {
                panic!("{what}: a goal is held, a repair runs");
            };
            assert_eq!(fq.outcome, fc.outcome, "{what}: repair");
            assert_eq!(fq.rejoined, fc.rejoined, "{what}: repair");
            assert_eq!(
                fq.route.as_ref().map(|r| &r.samples),
                fc.route.as_ref().map(|r| &r.samples),
                "{what}: repaired route"
            );
        }
    }
}

#[test]
fn the_compact_field_holds_seven_bytes_per_pair() {
    let policy = Policy::builtin("A").unwrap();
    let sc = scenario::generate(Family::CrossSlope, 0).unwrap();
    let map = common::scenario_map(&sc.increments);
    let (_, qf) = compile(&map, &policy);
    let cf = CompactField::from_query_field(&qf, AttitudeLimits::of(&policy));
    let pairs = qf.geometry().len() * 8;
    assert_eq!(cf.heap_bytes(), 7 * pairs);
    assert!(cf.k_rows().is_some_and(|r| r.len() == qf.geometry().len()));
}
