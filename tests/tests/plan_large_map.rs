//! `vctp plan` on a map whose full field would exceed 256 MiB (issue 21 item 4): the
//! field is held compactly, the plan is tried first in a corridor around the
//! start–goal line and on the whole map only if that does not reach. A 200 × 200 m
//! map at 0.2 m (1 M cells) with a wall across the corridor whose ends lie outside
//! it: the corridor plan cannot reach, the whole-map plan goes round the wall.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use terrain::{GridGeometry, ScenarioInfo};
use vctp_tests::{map_cells, unique_prefix, ScratchDir};

#[test]
fn a_large_map_plans_in_a_corridor_then_falls_back_to_the_whole_map() {
    let dir = ScratchDir::new(&unique_prefix("plan-large"));
    let g = GridGeometry::new(0.0, 0.0, 0.2, 1000, 1000).unwrap();
    let ground = map_cells::ground(2);
    let wall = map_cells::wall(ground);
    // The corridor is 30 m either side of y = 100 (15 % of 160 m is less than the
    // 30 m minimum); the wall spans y 40–160 at x = 99–101.
    map_cells::write_map(
        &dir.join("big.mcap"),
        g,
        |x, y| {
            if (99.0..101.0).contains(&x) && (40.0..160.0).contains(&y) {
                wall
            } else {
                ground
            }
        },
        ScenarioInfo {
            family: "large".into(),
            variant: 0,
            start_x_m: 20.0,
            start_y_m: 100.0,
            start_psi_deg: 0.0,
            goal_x_m: 180.0,
            goal_y_m: 100.0,
        },
    )
    .unwrap();
    let o = dir.vctp(&["plan", "--map", "big.mcap"]);
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    println!("{out}\n{err}");
    assert!(
        err.contains("the corridor 30 m either side of the start–goal line gave")
            && err.contains("planning on the whole map"),
        "{err}"
    );
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(out.contains("outcome    reached"), "{out}");
    // Round the wall's end at y = 160 (or 40): at least twice hypot(80, 60) m.
    let len: f64 = out
        .lines()
        .find_map(|l| l.strip_prefix("route      L "))
        .and_then(|l| l.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(len > 195.0, "{len}");
}
