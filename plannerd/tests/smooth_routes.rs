//! Smooth routes on rough terrain (issue 21 item 3; docs/design.md §6 "Shortcuts").
//!
//! Property: between two poses whose straight connection is admissible (every K
//! sample on an admissible pair, the swept rectangle clear) and no costlier (∫K ds)
//! than the parallel lines 1 m and 2 m to either side, the route is within 3 % of
//! the straight length. Maps: `vctp scenario rough` (value-noise hills, rocks and
//! stumps), four seeds; queries: random start positions, the goal 15–40 m away at a
//! random bearing, the start heading along it. Without shortcuts an 8-heading
//! lattice route at a bearing between lattice headings is up to 8 % longer (octile
//! distance): the same queries are counted for lattice routes too, to show what the
//! shortcuts change.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use plannerd::{connector_accepted, Obstacles};
use plannerd::{Connector, Direction, Piece};
use plannerd::{Outcome, Planner, PlannerParams, Pose};
use std::sync::atomic::AtomicBool;
use terrain::scenario::rough::{generate, RoughParams};
use terrain::{Policy, TerrainMap, VehicleParams};

/// A straight connection of `len` m from (x, y) at heading `psi`.
fn straight(x: f64, y: f64, psi: f64, len: f64) -> Connector {
    Connector {
        x_m: x,
        y_m: y,
        psi_rad: psi,
        dir: Direction::Forward,
        pieces: vec![Piece {
            kappa: 0.0,
            length_m: len,
        }],
    }
}

/// SplitMix64, for reproducible queries.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn routes_are_straight_where_the_straight_line_is_admissible_and_cheapest() {
    let policy = Policy::builtin("A").unwrap();
    let (mut qualified, mut straight_ok, mut lattice_ok) = (0, 0, 0);
    let mut worst: f64 = 0.0;
    let mut failures = Vec::new();
    for seed in 1..=4u32 {
        let rough = generate(&RoughParams {
            size_m: 60.0,
            seed,
            ..RoughParams::default()
        })
        .unwrap();
        let mut map = TerrainMap::new(
            rough.geometry,
            rough.increments[0].header.map_id,
            terrain::MapParams::default(),
        )
        .unwrap();
        for inc in &rough.increments {
            map.apply(&inc.header, &inc.cells).unwrap();
        }
        let (_, field) = common::compile(&map, &policy);
        let obstacles = Obstacles::from_map(&map);
        let mut with = common::planner(&policy);
        let mut without = Planner::new(
            VehicleParams::default(),
            policy.clone(),
            PlannerParams {
                shortcut_checks: 0,
                ..PlannerParams::default()
            },
            0.2,
        )
        .unwrap();
        let prims = with.primitive_set().clone();
        let mut rng = Rng(u64::from(seed) * 7919);
        for _ in 0..400 {
            let (x, y) = (5.0 + 50.0 * rng.next(), 5.0 + 50.0 * rng.next());
            let psi = std::f64::consts::TAU * rng.next() - std::f64::consts::PI;
            let len = 15.0 + 25.0 * rng.next();
            let goal = (x + len * psi.cos(), y + len * psi.sin());
            if !(4.0..56.0).contains(&goal.0) || !(4.0..56.0).contains(&goal.1) {
                continue;
            }
            let line = |offset: f64| {
                let (ox, oy) = (-psi.sin() * offset, psi.cos() * offset);
                connector_accepted(
                    &field,
                    &obstacles,
                    &prims,
                    &straight(x + ox, y + oy, psi, len),
                )
            };
            let Some(k0) = line(0.0) else { continue };
            if [-2.0, -1.0, 1.0, 2.0]
                .iter()
                .any(|&o| line(o).is_some_and(|k| k < k0))
            {
                continue;
            }
            qualified += 1;
            let start = Pose {
                x_m: x,
                y_m: y,
                psi_rad: psi,
            };
            let never = AtomicBool::new(false);
            let r = with.plan(&field, &obstacles, start, goal, &never).unwrap();
            let l = without
                .plan(&field, &obstacles, start, goal, &never)
                .unwrap();
            assert_eq!(
                r.outcome,
                Outcome::Reached,
                "seed {seed} {start:?} → {goal:?}"
            );
            let ratio = r.route.as_ref().unwrap().length_m / len;
            worst = worst.max(ratio);
            if ratio <= 1.03 {
                straight_ok += 1;
            } else {
                failures.push(format!("seed {seed}: {start:?} → {goal:?}: {ratio:.3}"));
            }
            if l.outcome == Outcome::Reached && l.route.as_ref().unwrap().length_m / len <= 1.03 {
                lattice_ok += 1;
            }
        }
    }
    println!(
        "{qualified} qualifying queries: {straight_ok} within 3 % with shortcuts (worst {worst:.3}), \
         {lattice_ok} without"
    );
    assert!(qualified >= 20, "only {qualified} queries qualified");
    assert!(
        failures.is_empty(),
        "longer than 3 %:\n{}",
        failures.join("\n")
    );
}

#[test]
fn any_shortcut_budget_plans_a_checked_route() {
    // Budgets 1 and 2 leave less than one try per shortcut kind by halving.
    let (_, o, f) = common::open_ground();
    for checks in [1, 2, 3, 64] {
        let mut p = Planner::new(
            VehicleParams::default(),
            Policy::default(),
            PlannerParams {
                shortcut_checks: checks,
                ..PlannerParams::default()
            },
            0.2,
        )
        .unwrap();
        let start = Pose {
            x_m: 4.1,
            y_m: 4.1,
            psi_rad: 0.0,
        };
        let r = p
            .plan(&f, &o, start, (35.0, 19.0), &AtomicBool::new(false))
            .unwrap();
        assert_eq!(r.outcome, Outcome::Reached, "{checks}");
    }
}
