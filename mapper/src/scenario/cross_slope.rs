//! Cross-slope routing (paper Sec. IV-B): a grass hillside whose contour lines run
//! along x. Start (5, 12) m heading +x, goal (35, 12) m.
//!
//! ```text
//!  y=24 ┌──────────────────────────────────────────┐  plateau (flat), edge 6–7.5 m above the line
//!       │ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─  │
//!  y=12 │ S ──────── off-camber direct line ───── G│  hillside at θ = 8.5–12.5° (roll ≈ θ)
//!       │  ╲                                    ╱  │
//!       │ ─ ╲─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─╱─ ─ │  floor edge 5–6.5 m below the line
//!  y=0  └────╲────── longer, flat bend ──────╱─────┘  valley floor (flat)
//! ```
//!
//! Between the floor edge and the plateau edge the ground rises at θ (towards +y, or
//! towards −y when the variant is mirrored), joined to the flat floor and plateau by
//! 1.5 m C¹ blends, so every cell-to-cell step stays ≤ 0.2 m · tan θ ≈ 0.04 m and
//! nothing is stamped as an obstruction. The direct line is admissible (roll < 15°)
//! but costly; the bend drops to the floor (pitch ≈ θ < 20°, roll ≈ 0), runs flat
//! and climbs back, trading roll for ~14 m of extra length. Fully observed, four row
//! bands.

use super::canvas::{ground_cell, soft_ramp, surface_ids as sid, Canvas, Sequencer};
use super::rng::SplitMix64;
use super::Layout;
use crate::grid::GridGeometry;

/// Width of the C¹ blends at the floor and plateau edges, m.
const BLEND_M: f64 = 1.5;

pub(crate) fn build(g: &GridGeometry, map_id: u64, _variant: u32, rng: &mut SplitMix64) -> Layout {
    let (start, goal) = ((5.0, 12.0, 0.0), (35.0, 12.0));
    let line_y = start.1;
    let theta_rad = rng.uniform(8.5, 12.5).to_radians();
    let floor_edge = line_y - rng.uniform(5.0, 6.5);
    let plateau_edge = line_y + rng.uniform(6.0, 7.5);
    let mirror = rng.sign();
    let tan = theta_rad.tan();
    let mut canvas = Canvas::new(*g);
    canvas.paint(|_x, y| {
        // Uphill coordinate: y itself, or y mirrored about the line.
        let u = line_y + mirror * (y - line_y);
        let z = tan
            * (soft_ramp(u, floor_edge, BLEND_M) - soft_ramp(u, plateau_edge - BLEND_M, BLEND_M));
        ground_cell(z, sid::GRASS)
    });
    let mut seq = Sequencer::new(g, map_id);
    seq.push_row_bands(&canvas, 4);
    Layout {
        start,
        goal,
        increments: seq.finish(),
    }
}
