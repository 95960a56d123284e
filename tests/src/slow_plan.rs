//! A map on which planning is slow, for the tests that cancel a plan in flight: a
//! chicane that the 8-connected grid guidance passes (it turns on the spot) but the
//! Ackermann lattice does not (a 90° turn in the 4.4 m corridor needs more room than
//! the 4.4 × 3.4 m clearance rectangle has), so the lattice search explores the
//! whole start side before it gives up.

use std::path::Path;
use terrain::recording::{write_recording, Recording};
use terrain::{GridGeometry, Increment, MapParams, ScenarioInfo, TerrainMap};

/// Grid resolution, m.
const RES_M: f32 = 0.2;
/// Map size, cells (140 × 96 m).
const W: u32 = 700;
const H: u32 = 480;
/// Wall rows (cells): wall 1 at 80–85 m, the corridor 85–89.6 m, wall 2 above.
const WALL1: (u32, u32) = (400, 425);
const WALL2: (u32, u32) = (448, 453);
/// Gap columns (cells) in wall 1 and wall 2 (3.6 m wide, 10 m apart).
const GAP1: (u32, u32) = (80, 98);
const GAP2: (u32, u32) = (130, 148);

fn solid(i: u32, j: u32) -> bool {
    let in_rows = |r: (u32, u32)| j >= r.0 && j < r.1;
    let in_cols = |c: (u32, u32)| i >= c.0 && i < c.1;
    (in_rows(WALL1) && !in_cols(GAP1)) || (in_rows(WALL2) && !in_cols(GAP2))
}

/// The chicane map as one `NEW_MAP` increment, with the start south and the goal
/// north of the chicane.
pub fn chicane() -> (Increment, ScenarioInfo) {
    let geometry = GridGeometry::new(0.0, 0.0, RES_M, W, H).expect("geometry");
    let map = TerrainMap::new(geometry, 11, MapParams::default()).expect("map");
    let ground = crate::map_cells::ground(1);
    let wall = crate::map_cells::wall(ground);
    let mut cells = Vec::with_capacity((W * H) as usize);
    for j in 0..H {
        for i in 0..W {
            cells.push(if solid(i, j) { wall } else { ground });
        }
    }
    let info = ScenarioInfo {
        family: "chicane".into(),
        variant: 0,
        start_x_m: 30.0,
        start_y_m: 10.0,
        start_psi_deg: 90.0,
        goal_x_m: 30.0,
        goal_y_m: 94.0,
    };
    (crate::map_cells::whole_map(&map, cells, 10_000_000), info)
}

/// Writes [`chicane`] as a recording to `path`; returns its start and goal.
pub fn write_chicane(path: &Path) -> ScenarioInfo {
    let (inc, info) = chicane();
    write_recording(
        path,
        &Recording {
            increments: vec![inc],
            scenario: Some(info.clone()),
        },
    )
    .expect("write recording");
    info
}
