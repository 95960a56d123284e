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
//!
//! Parameters and why (docs/scenarios.md has the calibration):
//! - **One plane over the whole map, contours along the direct line.** Driving the
//!   line at ψ = 0 gives pitch 0 and roll θ; heading up or down the slope trades roll
//!   for pitch (at 45°: pitch ≈ roll ≈ 8.5° for θ = 12°). Pitch is allowed 20° but
//!   roll only 15°, so the directional attitude term F (Eq. 2) falls from (θ/15°)² on
//!   the line to ≈ (8.5°/15°)² on an oblique heading. There is no flat ground to
//!   escape to: the gradient magnitude, and the mean of the eight directional F, are
//!   the same everywhere, so the heading-independent attitude costs (Slope
//!   magnitude, Heading average) see no reason to leave the line, and heading choice
//!   is the only relief (paper: both take Baseline's direct path).
//! - **θ = 11.5–12.5° (seeded per variant).** The calibrated input: the straight
//!   Baseline crossing uses F = (θ/15°)² = 0.59–0.69, mean ≈ 0.64 (paper: 0.637, i.e.
//!   a 12° side slope). It stays inside the 15° roll limit, so the direct line is
//!   admissible.
//! - **Uphill towards +y or −y (seeded)**, so routes bend to either side.
//! - **Grass** (policy B prices attitude only, w_s = 0, so the surface is inert).
//! - Cell-to-cell height steps are 0.2 m · tan θ ≤ 0.045 m, far below the
//!   obstruction step, and the plane fit has zero residual.
//!
//! Fully observed, sent as four row bands.

use super::canvas::{ground_cell, surface_ids as sid, Canvas, Sequencer};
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
    let mut seq = Sequencer::new(g, map_id);
    seq.push_row_bands(&canvas, 4);
    Layout {
        start: START,
        goal: GOAL,
        increments: seq.finish(),
    }
}
