//! Contact placement (paper Sec. IV-B): a flat gravel field with a curved two-track.
//! Start (5, 12) m heading +x, goal (35, 12) m.
//!
//! ```text
//!  y=24 ┌──────────────────────────────────────────┐
//!       │ gravel        ══════════════             │  two compacted wheel strips
//!       │         ══════              ══════       │  (pavement, 0.30–0.40 m wide)
//!  y=12 │ S ══════ ─ ─ ─ direct line ─ ─ ─ ═══════ G│  at ±0.60 m of the centreline
//!       │  ▒▒▒▒▒▒                        ▒▒▒▒▒▒    │
//!       │        ▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒▒          │  3 m paved bypass lane
//!  y=0  └──────────────────────────────────────────┘
//! ```
//!
//! The two-track centreline is y = 12 + s·A·sin(π (x − 5)/30) for x ∈ [5, 35]
//! (A = 3.5–5 m, s = ±1 seeded; curvature ≤ A·(π/30)² ≈ 0.055 /m, far within the 3 m
//! turning radius) and y = 12 on 2 m straight extensions past start and goal. The
//! strips lie where the lateral offset from the centreline is 0.60 ± w/2 m, so the
//! vehicle's contacts (track 1.2 m) ride on pavement while its centre cell is gravel.
//! A paved lane 3 m wide follows y = 12 − s·B·sin(π (x − 5)/30) (B = 5.5–6.5 m) on
//! the other side: cheap for centre-cell sampling, but longer. Flat (z = 0), fully
//! observed, four row bands.

use super::canvas::{ground_cell, surface_ids as sid, Canvas, Sequencer};
use super::rng::SplitMix64;
use super::Layout;
use crate::grid::GridGeometry;
use std::f64::consts::PI;

/// Half the track width: lateral offset of the wheel strips' centres, m.
const HALF_TRACK_M: f64 = 0.60;
/// Width of the paved bypass lane, m.
const LANE_W_M: f64 = 3.0;
/// Straight extension of the two-track past start and goal, m.
const EXTENSION_M: f64 = 2.0;

/// A sine bend from (x0, y0) to (x1, y0) with amplitude `amp_m`: (y, dy/dx) at x.
fn bend(x: f64, x0: f64, x1: f64, y0: f64, amp_m: f64) -> (f64, f64) {
    if !(x0..=x1).contains(&x) {
        return (y0, 0.0);
    }
    let k = PI / (x1 - x0);
    (
        y0 + amp_m * (k * (x - x0)).sin(),
        amp_m * k * (k * (x - x0)).cos(),
    )
}

pub(crate) fn build(g: &GridGeometry, map_id: u64, _variant: u32, rng: &mut SplitMix64) -> Layout {
    let (start, goal) = ((5.0, 12.0, 0.0), (35.0, 12.0));
    let side = rng.sign();
    let track_amp_m = side * rng.uniform(3.5, 5.0);
    let lane_amp_m = -side * rng.uniform(5.5, 6.5);
    let strip_w_m = rng.uniform(0.30, 0.40);
    let mut canvas = Canvas::new(*g);
    canvas.paint(|x, y| {
        let (yc, slope) = bend(x, start.0, goal.0, start.1, track_amp_m);
        let lateral = (y - yc).abs() / (1.0 + slope * slope).sqrt();
        let on_track = (start.0 - EXTENSION_M..=goal.0 + EXTENSION_M).contains(&x)
            && (lateral - HALF_TRACK_M).abs() <= 0.5 * strip_w_m;
        let (yl, lane_slope) = bend(x, start.0, goal.0, start.1, lane_amp_m);
        let lane_offset = (y - yl).abs() / (1.0 + lane_slope * lane_slope).sqrt();
        let on_lane = (start.0..=goal.0).contains(&x) && lane_offset <= 0.5 * LANE_W_M;
        let surface = if on_track || on_lane {
            sid::PAVEMENT
        } else {
            sid::GRAVEL
        };
        ground_cell(0.0, surface)
    });
    let mut seq = Sequencer::new(g, map_id);
    seq.push_row_bands(&canvas, 4);
    Layout {
        start,
        goal,
        increments: seq.finish(),
    }
}
