//! Cross-slope routing (paper Sec. III-E): a direct off-camber crossing of a uniform
//! side slope with no flat way around. Start (5, 12) m heading +x, goal (35, 12) m.
//!
//! ```text
//!  y=24 ┌──────────────────────────────────────────┐  z = z₀ + tan θ · u,
//!       │ ─ ─ ─ ─ ─ ─ ─ contour lines along x ─ ─ ─│  u = ±(y − 12) (uphill +y or −y)
//!  y=12 │ S ──────── off-camber direct line ───── G│  θ = 11.5–12.5° everywhere
//!       │ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─│
//!  y=0  └──────────────────────────────────────────┘  (the whole 40 × 24 m map)
//! ```
//! Every parameter, why it has its value, and the calibration (θ against the
//! Baseline F̄ 0.637): docs/scenarios.md "Cross-slope". One plane over the whole map:
//! heading choice (pitch allowed 20°, roll 15°) is the only relief, so the heading-
//! independent attitude costs see no reason to leave the line. Grass, inert under
//! policy B; fully observed, sent as four row bands.

use super::canvas::{ground_cell, surface_ids as sid, Canvas};
use super::rng::SplitMix64;
use super::{Layout, GOAL, START};
use crate::grid::GridGeometry;

/// Side-slope angle range, degrees.
const THETA_DEG: (f64, f64) = (11.5, 12.5);

pub(crate) fn build(g: &GridGeometry, map_id: u64, _variant: u32, rng: &mut SplitMix64) -> Layout {
    let line_y = START.1;
    let tan = rng.uniform(THETA_DEG.0, THETA_DEG.1).to_radians().tan();
    let uphill = rng.sign();
    let mut canvas = Canvas::new(*g);
    canvas.paint(|_x, y| ground_cell(tan * uphill * (y - line_y), sid::GRASS));
    Layout::fully_observed(START, GOAL, map_id, &canvas)
}
