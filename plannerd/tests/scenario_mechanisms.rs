//! Each simulation family offers the mechanism it is meant to isolate (paper
//! Sec. III-E; docs/scenarios.md): the properties of the maps *and* fields that the
//! method comparisons rely on, checked through the library APIs. These test the
//! scenario, not which method wins.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use common::planner;
use costd::{Compiler, Method, QueryField};
use plannerd::Route;
use plannerd::{primitive_k_integral, Obstacles};
use plannerd::{Direction, Primitive, Shape};
use plannerd::{Outcome, Planner, Pose};
use std::sync::atomic::AtomicBool;
use terrain::catalogue::vehicle_sinkage;
use terrain::scenario::{self, surface_ids as sid, Family, Scenario, VARIANTS};
use terrain::{Heading, MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

mod common;

fn build(s: &Scenario) -> TerrainMap {
    let incs = &s.increments;
    let mut map = TerrainMap::new(
        scenario::geometry(),
        incs[0].header.map_id,
        MapParams::default(),
    )
    .unwrap();
    for inc in incs {
        map.apply(&inc.header, &inc.cells).unwrap();
    }
    map
}

fn field(map: &TerrainMap, policy: &Policy, method: Method) -> QueryField {
    Compiler::new(
        &VehicleParams::default(),
        policy,
        method,
        &SurfaceCatalogue::builtin(),
        0.2,
    )
    .unwrap()
    .full(map)
    .unwrap()
}

fn plan(s: &Scenario, map: &TerrainMap, policy: &Policy, method: Method) -> (Route, QueryField) {
    plan_with(s, map, policy, method, planner(policy))
}

/// [`plan`] with a given planner.
fn plan_with(
    s: &Scenario,
    map: &TerrainMap,
    policy: &Policy,
    method: Method,
    mut p: plannerd::Planner,
) -> (Route, QueryField) {
    let f = field(map, policy, method);
    let o = Obstacles::from_map(map);
    let info = &s.info;
    let start = Pose {
        x_m: info.start_x_m,
        y_m: info.start_y_m,
        psi_rad: info.start_psi_deg.to_radians(),
    };
    let r = p
        .plan(
            &f,
            &o,
            start,
            (info.goal_x_m, info.goal_y_m),
            &AtomicBool::new(false),
        )
        .unwrap();
    assert_eq!(
        r.outcome,
        Outcome::Reached,
        "{} v{} {method}",
        info.family,
        info.variant
    );
    (r.route.unwrap(), f)
}

fn cell(map: &TerrainMap, x: f64, y: f64) -> usize {
    let g = map.geometry();
    let (i, j) = g.cell_at(x, y).unwrap();
    g.index(i, j)
}

/// Cross-slope: along the Baseline (straight) route the binding attitude term is roll
/// (|β|/β_safe > |α|/α_safe) and F ≈ (θ/15°)²; the heading-independent attitude costs
/// are the same everywhere, so nothing draws them off the direct line.
#[test]
fn cross_slope_direct_route_is_bound_by_roll_and_has_no_flat_way_around() {
    let policy = Policy::builtin("B").unwrap();
    let (a_safe, b_safe) = (policy.pitch_max_rad(), policy.roll_max_rad());
    for variant in [0, 3, 6] {
        let s = scenario::generate(Family::CrossSlope, variant).unwrap();
        let map = build(&s);
        let (route, f) = plan(&s, &map, &policy, Method::Baseline);
        assert!(
            (29.0..=30.5).contains(&route.length_m),
            "v{variant}: Baseline L {}",
            route.length_m
        );
        let theta = f64::from(f.get(cell(&map, 20.0, 12.0), Heading::new(0)).roll_rad).abs();
        let mut f_sum = 0.0;
        for q in &route.samples {
            assert!((q.y_m - 12.0).abs() < 0.3, "v{variant}: left the line");
            let h = f.get(cell(&map, q.x_m, q.y_m), Heading::nearest(q.psi_rad));
            let (pitch, roll) = (f64::from(h.pitch_rad).abs(), f64::from(h.roll_rad).abs());
            assert!(
                roll / b_safe > pitch / a_safe,
                "v{variant}: at ({}, {}) pitch {pitch} binds, not roll {roll}",
                q.x_m,
                q.y_m
            );
            f_sum += (roll / b_safe).min(1.0).powi(2);
        }
        let f_bar = f_sum / route.samples.len() as f64;
        let expected = (theta / b_safe).powi(2);
        assert!(
            (f_bar - expected).abs() < 0.02 && (0.55..=0.72).contains(&f_bar),
            "v{variant}: F̄ {f_bar} vs (θ/15°)² {expected}"
        );
        // Heading-independent attitude costs are uniform: Slope magnitude and Heading
        // average price every interior cell and heading alike.
        for method in [Method::SlopeMagnitude, Method::HeadingAverage] {
            let fm = field(&map, &policy, method);
            let g = map.geometry();
            let (mut lo, mut hi) = (f32::MAX, f32::MIN);
            for j in (15..g.height - 15).step_by(3) {
                for i in (15..g.width - 15).step_by(3) {
                    for h in Heading::ALL {
                        let k = fm.k(g.index(i, j), h).unwrap();
                        lo = lo.min(k);
                        hi = hi.max(k);
                    }
                }
            }
            assert!(hi - lo < 1e-3, "v{variant} {method}: K spans {lo}..{hi}");
        }
        // VCTP's directional cost, by contrast, is cheaper obliquely than along the line.
        let fv = field(&map, &policy, Method::Vctp);
        let c = cell(&map, 20.0, 12.0);
        let along = fv.k(c, Heading::new(0)).unwrap();
        let oblique = fv
            .k(c, Heading::new(1))
            .unwrap()
            .min(fv.k(c, Heading::new(7)).unwrap());
        assert!(
            f64::from(oblique) * std::f64::consts::SQRT_2 < f64::from(along),
            "v{variant}: oblique K {oblique} × √2 vs along {along}"
        );
    }
}

/// The forward primitive of `shape` from heading `h`.
fn prim(p: &Planner, h: u8, shape: Shape) -> &Primitive {
    p.primitive_set()
        .from_heading(Heading::new(h))
        .iter()
        .find(|q| q.dir == Direction::Forward && q.shape == shape)
        .unwrap()
}

/// A chain of primitives from cell (i, j): the cells each starts at.
fn chain<'a>(
    p: &'a Planner,
    (mut i, mut j): (i64, i64),
    steps: &[(u8, Shape, usize)],
) -> Vec<(&'a Primitive, i64, i64)> {
    let mut out = Vec::new();
    for &(h, shape, n) in steps {
        let q = prim(p, h, shape);
        for _ in 0..n {
            out.push((q, i, j));
            i += i64::from(q.end_di);
            j += i64::from(q.end_dj);
        }
    }
    out
}

fn k_integral(f: &QueryField, c: &[(&Primitive, i64, i64)]) -> f64 {
    c.iter()
        .map(|&(q, i, j)| primitive_k_integral(f, q, i, j).unwrap())
        .sum()
}

/// Contact placement: a lattice path of straight and 45° turn primitives follows the
/// two-track, its contacts at the primitives' heading bins stand on the compacted
/// strips, and only a contact-sampled surface cost sees it as cheaper than the
/// straight route (the centre between the strips is gravel).
#[test]
fn contact_placement_strips_are_followable_at_the_heading_bins() {
    let policy = Policy::builtin("A").unwrap();
    let p = planner(&policy);
    let v = VehicleParams::default();
    for variant in 0..VARIANTS {
        let s = scenario::generate(Family::ContactPlacement, variant).unwrap();
        let map = build(&s);
        let g = *map.geometry();
        // The top run's centreline from the strips at x = 20.1 m.
        let i20 = g.cell_at(20.1, 12.0).unwrap().0;
        let ys: Vec<f64> = (0..g.height)
            .filter(|&j| map.surface()[g.index(i20, j)] == sid::COMPACTED)
            .map(|j| g.cell_center(i20, j).1)
            .collect();
        let top = ys.iter().sum::<f64>() / ys.len() as f64;
        let up = top > 12.0;
        let bulge_cells = (((top - 12.0).abs() - 0.1) / 0.2).round() as usize;
        let k = bulge_cells - 10; // diagonal cells beyond the two turns' 2.0 m
        let (l, r, h_up, h_down) = if up {
            (Shape::Left, Shape::Right, 1, 7)
        } else {
            (Shape::Right, Shape::Left, 7, 1)
        };
        assert_eq!(
            (prim(&p, 0, l).end_di, prim(&p, 0, l).end_dj.abs()),
            (12, 5)
        );
        let start = (25, if up { 60 } else { 59 });
        let track = chain(
            &p,
            start,
            &[
                (0, l, 1),
                (h_up, Shape::Straight, k),
                (h_up, r, 1),
                (0, Shape::Straight, 101 - 2 * k),
                (0, r, 1),
                (h_down, Shape::Straight, k),
                (h_down, l, 1),
            ],
        );
        let straight = chain(&p, start, &[(0, Shape::Straight, 149)]);
        let end = |c: &[(&Primitive, i64, i64)]| {
            let &(q, i, j) = c.last().unwrap();
            (i + i64::from(q.end_di), j + i64::from(q.end_dj))
        };
        assert_eq!(
            end(&track),
            end(&straight),
            "v{variant}: chain misses the goal row"
        );
        // Contacts at each sample's heading bin.
        let (mut on, mut all) = (0usize, 0usize);
        for &(q, i, j) in &track {
            for smp in &q.samples {
                let (ci, cj) = (i + i64::from(smp.di), j + i64::from(smp.dj));
                let (x, y) = g.cell_center(ci as u32, cj as u32);
                let psi = smp.heading.psi_rad();
                for c in &v.contacts {
                    let px = x + psi.cos() * c.x_m - psi.sin() * c.y_m;
                    let py = y + psi.sin() * c.x_m + psi.cos() * c.y_m;
                    all += 1;
                    if map.surface()[cell(&map, px, py)] == sid::COMPACTED {
                        on += 1;
                    } else {
                        assert!(
                            q.shape != Shape::Straight || !(7.0..33.0).contains(&x),
                            "v{variant}: off the strips on a run at ({x}, {y})"
                        );
                    }
                }
            }
        }
        // Every straight-run sample is on the strips (asserted above); inside the four
        // turns the bin-placed contacts drift off while the body heading is between
        // bins, leaving ~80 % of all contact samples on the strips.
        let share = on as f64 / all as f64;
        assert!(
            share > 0.75,
            "v{variant}: {share} of contact samples on the strips"
        );
        // Contact-sampled cost (VCTP) prefers the track; centre-sampled (Center-cell)
        // sees gravel on both and prefers the shorter straight.
        let vctp = field(&map, &policy, Method::Vctp);
        let (kt, ks) = (k_integral(&vctp, &track), k_integral(&vctp, &straight));
        assert!(
            kt < 0.85 * ks,
            "v{variant}: VCTP ∫K track {kt} vs straight {ks}"
        );
        let cc = field(&map, &policy, Method::CenterCell);
        let (kt, ks) = (k_integral(&cc, &track), k_integral(&cc, &straight));
        assert!(
            kt > ks,
            "v{variant}: Center-cell ∫K track {kt} vs straight {ks}"
        );
    }
}

/// Surface avoidance: the strip costs more than the field for this vehicle; in the
/// crossing variants Center-cell cost and VCTP both leave the line on the bypass side
/// (the centre never on snow; VCTP's wheels neither); in the tie variants the line is
/// clear and both drive Baseline's straight route.
#[test]
fn surface_avoidance_strip_is_costly_and_the_bypass_is_broad() {
    let cat = SurfaceCatalogue::builtin();
    let v = VehicleParams::default();
    let c = |id| vehicle_sinkage(cat.get(id).unwrap(), &v).c;
    assert!(
        c(sid::SNOW) > 5.0 * c(sid::DIRT),
        "snow {} dirt {}",
        c(7),
        c(3)
    );
    let policy = Policy::builtin("A").unwrap();
    for variant in 0..VARIANTS {
        let s = scenario::generate(Family::SurfaceAvoidance, variant).unwrap();
        let map = build(&s);
        let snow: Vec<f64> = (0..map.geometry().len())
            .filter(|&k| map.surface()[k] == sid::SNOW)
            .map(|k| {
                let (i, j) = map.geometry().cell_of(k);
                map.geometry().cell_center(i, j).1
            })
            .collect();
        // The bypass side: away from the edge the strip comes from.
        let from_bottom = snow.iter().any(|&y| y < 0.2);
        let side = if from_bottom { 1.0 } else { -1.0 };
        let mut routes = Vec::new();
        // Lattice routes (no shortcuts): with them, VCTP's route on variant 4 cuts
        // the strip's corner with its inner wheels, because that shorter line is
        // cheaper in J at w_s = 4 (T̄ 0.143 vs 0.119, EXPERIMENTS.md) — the
        // objective's trade, not a sampling miss; the mechanism tested here is the
        // contact sampling that lets a route keep every wheel off the strip.
        let lattice = plannerd::Planner::new(
            VehicleParams::default(),
            policy.clone(),
            plannerd::PlannerParams {
                shortcut_checks: 0,
                ..plannerd::PlannerParams::default()
            },
            0.2,
        )
        .unwrap();
        for method in [Method::Baseline, Method::CenterCell, Method::Vctp] {
            routes.push((
                method,
                plan_with(&s, &map, &policy, method, lattice.clone()).0,
            ));
        }
        let crossing = variant % 2 == 0;
        for (method, route) in &routes {
            let reach = route
                .samples
                .iter()
                .map(|q| side * (q.y_m - 12.0))
                .fold(f64::MIN, f64::max);
            let contacts_on_snow = route.samples.iter().any(|q| {
                let (cs, sn) = (q.psi_rad.cos(), q.psi_rad.sin());
                v.contacts.iter().any(|c| {
                    let (px, py) = (
                        q.x_m + cs * c.x_m - sn * c.y_m,
                        q.y_m + sn * c.x_m + cs * c.y_m,
                    );
                    map.surface()[cell(&map, px, py)] == sid::SNOW
                })
            });
            match (method, crossing) {
                (Method::Baseline, _) | (_, false) => {
                    assert!(
                        reach < 0.3,
                        "v{variant} {method}: left the line ({reach} m)"
                    );
                    assert_eq!(contacts_on_snow, crossing, "v{variant} {method}");
                }
                (_, true) => {
                    assert!(reach > 1.5, "v{variant} {method}: no detour ({reach} m)");
                    let centre_on_snow = route
                        .samples
                        .iter()
                        .any(|q| map.surface()[cell(&map, q.x_m, q.y_m)] == sid::SNOW);
                    assert!(!centre_on_snow, "v{variant} {method}: centre on snow");
                    if *method == Method::Vctp {
                        assert!(!contacts_on_snow, "v{variant} {method}: wheels on snow");
                    }
                }
            }
        }
        if !crossing {
            let l: Vec<f64> = routes.iter().map(|(_, r)| r.length_m).collect();
            assert!(
                l.iter().all(|x| (x - l[0]).abs() < 0.05),
                "v{variant}: tie lengths {l:?}"
            );
        }
    }
}
