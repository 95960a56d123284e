//! `vctp plan` explains a search that ends short of the goal (issue 21 item 1): the
//! enclosed side, the reason mix on its frontier, the regions and the nearest
//! reachable point, in text and JSON. Two hand-built maps of flat ground: a goal
//! walled in by a ring of obstructions, a start boxed in by a ring of steep banks.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use terrain::{GridGeometry, ScenarioInfo};
use vctp_tests::{map_cells, unique_prefix, ScratchDir};

fn info(start: (f64, f64), goal: (f64, f64)) -> ScenarioInfo {
    ScenarioInfo {
        family: "enclosure".into(),
        variant: 0,
        start_x_m: start.0,
        start_y_m: start.1,
        start_psi_deg: 0.0,
        goal_x_m: goal.0,
        goal_y_m: goal.1,
    }
}

/// Ring of cells at Chebyshev distance `r` ± half a `thick` band around `c`.
fn on_ring((x, y): (f64, f64), c: (f64, f64), r: f64, thick: f64) -> bool {
    ((x - c.0).abs().max((y - c.1).abs()) - r).abs() <= thick / 2.0
}

fn plan(dir: &ScratchDir, map: &str) -> (Option<i32>, String, Value) {
    let o = dir.vctp(&["plan", "--map", map, "--json", "p.json"]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let json: Value = serde_json::from_slice(&std::fs::read(dir.join("p.json")).unwrap()).unwrap();
    (o.status.code(), text, json)
}

#[test]
fn a_walled_in_goal_is_explained() {
    let dir = ScratchDir::new(&unique_prefix("explain-goal"));
    let g = GridGeometry::new(0.0, 0.0, 0.5, 80, 80).unwrap();
    let ground = map_cells::ground(2);
    let wall = map_cells::wall(ground);
    map_cells::write_map(
        &dir.join("g.mcap"),
        g,
        |x, y| {
            if on_ring((x, y), (30.0, 30.0), 5.0, 1.0) {
                wall
            } else {
                ground
            }
        },
        info((5.0, 5.0), (30.0, 30.0)),
    )
    .unwrap();
    let (code, text, json) = plan(&dir, "g.mcap");
    println!("{text}");
    assert_eq!(code, Some(3), "{text}");
    assert!(text.contains("outcome    no_route"), "{text}");
    assert!(text.contains("why        the goal is enclosed"), "{text}");
    assert!(
        text.contains(
            "blocked moves around the goal's region: obstruction within d_safe (clearance) 100 %"
        ),
        "{text}"
    );
    assert!(text.contains("reachable  from the start:"), "{text}");
    assert!(
        text.contains("nearest    reachable point to the goal:"),
        "{text}"
    );
    let x = &json["explanation"];
    assert_eq!(x["cause"], "goal_enclosed", "{x}");
    assert!(x["frontier"]["clearance"].as_u64().unwrap() > 0, "{x}");
    assert_eq!(x["frontier"]["clearance"], x["frontier"]["moves"], "{x}");
    // The goal side is the pocket inside the ring (less than its 10 × 10 m square);
    // the start side is the rest of the map, the nearest point of it outside the ring.
    let goal_side = x["goal_region"]["area_m2"].as_f64().unwrap();
    let start_side = x["start_region"]["area_m2"].as_f64().unwrap();
    assert!(goal_side > 0.0 && goal_side < 100.0, "{x}");
    assert!(start_side > 1000.0, "{x}");
    let d = x["nearest_to_goal"]["distance_m"].as_f64().unwrap();
    assert!(d > 5.0, "{x}");
}

#[test]
fn an_enclosed_start_names_its_frontier_mix() {
    let dir = ScratchDir::new(&unique_prefix("explain-start"));
    let g = GridGeometry::new(0.0, 0.0, 0.5, 80, 80).unwrap();
    let ground = map_cells::ground(2);
    // A round ridge around the start, 6 m wide and 1.8 m high: its flanks (31°)
    // are steeper than policy A's limits (pitch 20°, roll 15°) at every heading
    // (tan 31° · cos θ > tan 20° and tan 31° · sin θ > tan 15° have no common
    // escape), yet no step between cells is an obstruction.
    map_cells::write_map(
        &dir.join("s.mcap"),
        g,
        |x, y| {
            let mut c = ground;
            let d = (x - 10.0).hypot(y - 10.0);
            if (d - 7.0).abs() < 3.0 {
                c.z_support_m = (1.8 * (1.0 - (d - 7.0).abs() / 3.0)) as f32;
                c.z_upper_m = c.z_support_m;
            }
            c
        },
        info((10.0, 10.0), (32.0, 32.0)),
    )
    .unwrap();
    let (code, text, json) = plan(&dir, "s.mcap");
    println!("{text}");
    assert!(matches!(code, Some(3 | 4)), "{text}");
    assert!(text.contains("why        the start is enclosed"), "{text}");
    let x = &json["explanation"];
    assert_eq!(x["cause"], "start_enclosed", "{x}");
    let f = &x["frontier"];
    assert!(f["moves"].as_u64().unwrap() > 0, "{x}");
    assert_eq!(f["map_edge"], 0, "{x}");
    assert!(
        f["pitch"].as_u64().unwrap()
            + f["roll"].as_u64().unwrap()
            + f["departure"].as_u64().unwrap()
            + f["residual"].as_u64().unwrap()
            > 0,
        "{x}"
    );
    let bbox: Vec<f64> = x["start_region"]["bbox_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(bbox[0] > 1.0 && bbox[2] < 19.0, "{bbox:?}");
}
