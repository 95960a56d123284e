//! Contact placement (paper Sec. III-E): curved compacted wheel strips on gravel and a
//! paved bypass. Start (5, 12) m heading +x, goal (35, 12) m.
//!
//! ```text
//!  y=24 ┌──────────────────────────────────────────┐
//!       │ gravel     V2 ════════════════ V3        │  two-track: two compacted strips
//!       │           ╱╱                    ╲╲       │  0.5 m wide, 1.2 m apart (the
//!  y=12 │ S ══ V1 ╱╱ ─ ─ ─ direct line ─ ─ ╲╲ V4 ══ G│  track), bulging D = 2.6–4.0 m
//!       │                                          │
//!       │▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒ paved road ▒▒▒▒▒▒▒▒▒▒▒▒▒▒│  near edge E = 4–5 m off the
//!  y=0  └──────────────────────────────────────────┘  line, 4 m wide, full length
//! ```
//!
//! Parameters and why (docs/scenarios.md has the calibration):
//! - **Field: gravel** (calibrated c = 0.147), flat (z = 0), fully observed.
//! - **The two-track follows the eight heading bins.** Its centreline is a polyline
//!   of runs at 0° and ±45° — (5, y₀) → V1 (6.5, y₀) → V2 (6.5 + D, y₀ + D) →
//!   V3 (33.5 − D, y₀ + D) → V4 (33.5, y₀) → (35, y₀), y₀ = 12.1 m — with every corner
//!   rounded by an arc of the vehicle's 3 m turning radius. All runs pass through
//!   cell centres and D is a multiple of the 0.2 m cell, so each rounded corner is
//!   exactly the lattice's 45° turn primitive (tangent, 3 m arc, tangent) between two
//!   lattice poses: a lattice path of straight and turn primitives drives the
//!   centreline exactly, and on every run the contacts placed at that run's heading
//!   bin (±0.60 m lateral, ±0.96 m longitudinal) lie on the strips. Only inside the
//!   arcs, where the body heading is between bins, do bin-placed contacts drift
//!   ≤ 0.4 m off the strip lines. (A smooth curve, e.g. a sine bend, changes direction
//!   continuously, so contacts at the 8 bins leave 0.5 m strips wherever its direction
//!   is more than ~10° from a bin.)
//! - **Strips: compacted two-track** (ID 8, c = 0.012), cells whose centre lies within
//!   0.25 m of the two lines ±0.60 m from the centreline (three 0.2 m cells on the
//!   axis-aligned runs). The centre line of the track stays gravel: a surface read at
//!   the body centre sees gravel all along it, one read at the contacts sees the
//!   strips.
//! - **Bulge D = 2.6–4.0 m (seeded, 0.2 m steps), to the left or right (seeded).** The
//!   track leaves the direct line right after the start and rejoins it just before the
//!   goal, so the straight Baseline route is on gravel except for ~1.5 m of strip
//!   near each end: 92 % gravel, 8 % two-track, Baseline T̄ = 0.923 · 0.147 + 0.077 ·
//!   0.012 ≈ 0.137 (paper: 0.137), the row gravel's c was calibrated against. Following the track adds 1.1 + 0.83·(D − 2) m.
//! - **Paved road (c = 0) on the other side**, parallel to the line over the whole
//!   map, 4 m wide (more than twice the track, so a vehicle on it has all four wheels
//!   on pavement with margin), its near edge E = 4.0–5.0 m from the line (seeded).
//!   Reaching it costs a lateral shift of ≥ E: it is the preferred surface for a
//!   centre-sampled cost, which sees no benefit in the two-track. The road lies
//!   farther out than the two-track; this choice of scene, not the method, decides
//!   which detour is shorter (paper: Center-cell's paved detour is the longer one,
//!   33.08 m vs VCTP's 32.20 m).
//!
//! Sent as four row bands.

use super::canvas::{ground_cell, surface_ids as sid, Canvas, Sequencer};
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

pub(crate) fn build(g: &GridGeometry, map_id: u64, _variant: u32, rng: &mut SplitMix64) -> Layout {
    let line_y = START.1;
    // `side` = +1: the track bulges towards +y and the road lies towards −y.
    let side = rng.sign();
    let steps = rng.uniform(f64::from(BULGE_STEPS.0), f64::from(BULGE_STEPS.1 + 1));
    let bulge_m = 2.0 + 0.2 * steps.floor();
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
    let mut seq = Sequencer::new(g, map_id);
    seq.push_row_bands(&canvas, 4);
    Layout {
        start: START,
        goal: GOAL,
        increments: seq.finish(),
    }
}
