//! Contact placement (paper Sec. III-E): curved compacted wheel strips on gravel and a
//! paved bypass. Start (5, 12) m heading +x, goal (35, 12) m.
//!
//! ```text
//!  y=24 ┌──────────────────────────────────────────┐
//!       │ gravel     V2 ════════════════ V3        │  two-track: two compacted strips,
//!       │           ╱╱                    ╲╲       │  0.5 m wide, 1.2 m apart, bulging
//!  y=12 │ S ══ V1 ╱╱ ─ ─ ─ direct line ─ ─ ╲╲ V4 ══ G│  D = 2.6 + 0.2·v m off the line
//!       │▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒ paved road ▒▒▒▒▒▒▒▒▒▒▒▒▒▒│  road 4 m wide, 4–5 m off it
//!  y=0  └──────────────────────────────────────────┘
//! ```
//! Every parameter, why it has its value, and the calibration (Baseline T̄ 0.137):
//! docs/scenarios.md "Contact placement". The track is runs at 0° and ±45° joined by
//! the lattice's own 45° turn primitive, so contacts placed at a run's heading bin
//! stand on the strips. Sent as four row bands.

use super::canvas::{ground_cell, surface_ids as sid, Canvas};
use super::rng::SplitMix64;
use super::track::FilletedPath;
use super::{Layout, GOAL, START};
use crate::grid::GridGeometry;

/// Half the track width: lateral offset of the wheel strips' centres, m.
pub(crate) const HALF_TRACK_M: f64 = 0.60;
/// Half the width of a wheel strip, m.
const HALF_STRIP_M: f64 = 0.25;
/// Radius of the track's rounded corners: the Table II turning radius, m.
const CORNER_RADIUS_M: f64 = 3.0;
/// The track's centreline row, m: the cell-centre row just beside the direct line.
const TRACK_ROW_M: f64 = 12.1;
/// x of the first and last corners (V1, V4), m: 1.4 m (seven cells) after the first
/// lattice pose beside the start, as the 45° turn primitive from (5.1, 12.1) places it.
const CORNER_X_M: (f64, f64) = (6.5, 33.5);
/// Bulge range, in 0.2 m steps above 2.0 m (the smallest lattice shift): 2.6–4.0 m.
const BULGE_STEPS: (u32, u32) = (3, 10);
/// Near edge of the road from the line, m.
const ROAD_EDGE_M: (f64, f64) = (4.0, 5.0);
/// Road width, m.
const ROAD_W_M: f64 = 4.0;

/// The two-track centreline (bulging towards +y) for a bulge of `d_m`.
pub(crate) fn centreline(d_m: f64) -> FilletedPath {
    let (y0, (x1, x4)) = (TRACK_ROW_M, CORNER_X_M);
    FilletedPath::new(
        &[
            (START.0, y0),
            (x1, y0),
            (x1 + d_m, y0 + d_m),
            (x4 - d_m, y0 + d_m),
            (x4, y0),
            (GOAL.0, y0),
        ],
        CORNER_RADIUS_M,
    )
}

/// The bulge (m) and side (+1: the track bulges towards +y) of a variant: every
/// variant its own bulge step (2.6 + 0.2·v m, each step of the range once) and the
/// sides alternating, so no two variants draw the same map (seeded draws had made
/// variants 0 and 1 identical but for the road, which no method uses).
pub(crate) fn bulge_and_side(variant: u32) -> (f64, f64) {
    let span = BULGE_STEPS.1 - BULGE_STEPS.0;
    let steps = BULGE_STEPS.0 + variant % (span + 1);
    let side = if variant % 2 == 0 { 1.0 } else { -1.0 };
    (2.0 + 0.2 * f64::from(steps), side)
}

pub(crate) fn build(g: &GridGeometry, map_id: u64, variant: u32, rng: &mut SplitMix64) -> Layout {
    let line_y = START.1;
    // `side` = +1: the track bulges towards +y and the road lies towards −y.
    let (bulge_m, side) = bulge_and_side(variant);
    let road_edge_m = rng.uniform(ROAD_EDGE_M.0, ROAD_EDGE_M.1);
    let track = centreline(bulge_m);
    let mut canvas = Canvas::new(*g);
    canvas.paint(|x, y| {
        // Local lateral coordinate: the layout is drawn for side = +1 and mirrored
        // about the line (cell centres map onto cell centres).
        let v = line_y + side * (y - line_y);
        let on_strip = (START.0..=GOAL.0).contains(&x)
            && (track.distance_m((x, v)) - HALF_TRACK_M).abs() <= HALF_STRIP_M;
        let on_road = (line_y - road_edge_m - ROAD_W_M..line_y - road_edge_m).contains(&v);
        let surface = if on_road {
            sid::PAVEMENT
        } else if on_strip {
            sid::COMPACTED
        } else {
            sid::GRAVEL
        };
        ground_cell(0.0, surface)
    });
    Layout::fully_observed(START, GOAL, map_id, &canvas)
}
