//! Joint-policy bank (paper Sec. III-E): a straight corridor along x. Start (8, 12) m
//! heading +x, goal (32, 12) m.
//!
//! ```text
//!  y=24 ┌──────────────────────────────────────────┐  dirt, flat at the shoulder top
//!       │▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓│  paved shoulder, 3–4 m, banked β₁
//!  y=12 │        S ░░░░░░░░ grass ░░░░░░░░ G       │  flat grass band, 2.0–3.2 m
//!       │▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓▓│  paved shoulder, 3–4 m, banked β₂
//!  y=0  └──────────────────────────────────────────┘  dirt, flat at the shoulder top
//! ```
//! Every parameter and why: docs/scenarios.md "Joint-policy bank". Each shoulder is
//! banked at its own angle β (4–9°, seeded per side): rigid pavement but roll ≈ β;
//! the grass is level but yields. Fully observed, four row bands.

use super::canvas::{ground_cell, soft_ramp, surface_ids as sid, Canvas};
use super::rng::SplitMix64;
use super::Layout;
use crate::grid::GridGeometry;

/// Width of the C¹ blends at the shoulder edges, m.
const BLEND_M: f64 = 0.6;

pub(crate) fn build(g: &GridGeometry, map_id: u64, _variant: u32, rng: &mut SplitMix64) -> Layout {
    let (start, goal) = ((8.0, 12.0, 0.0), (32.0, 12.0));
    let axis_y = start.1;
    let half_grass_m = 0.5 * rng.uniform(2.0, 3.2);
    let shoulder_m = [rng.uniform(3.0, 4.0), rng.uniform(3.0, 4.0)];
    let tan = [
        rng.uniform(4.0, 9.0).to_radians().tan(),
        rng.uniform(4.0, 9.0).to_radians().tan(),
    ];
    let mut canvas = Canvas::new(*g);
    canvas.paint(|_x, y| {
        let side = usize::from(y < axis_y);
        let d = (y - axis_y).abs();
        let outer = half_grass_m + shoulder_m[side];
        let z = tan[side]
            * (soft_ramp(d, half_grass_m, BLEND_M) - soft_ramp(d, outer - BLEND_M, BLEND_M));
        let surface = if d < half_grass_m {
            sid::GRASS
        } else if d < outer {
            sid::PAVEMENT
        } else {
            sid::DIRT
        };
        ground_cell(z, surface)
    });
    Layout::fully_observed(start, goal, map_id, &canvas)
}
