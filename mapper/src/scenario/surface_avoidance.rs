//! Surface avoidance (paper Sec. IV-B): a flat dirt field, start (5, 12) m heading +x,
//! goal (35, 12) m.
//!
//! ```text
//!  y=24 ┌──────────────────────────────────────────┐
//!       │ dirt          ┌─pavement─┐               │  paved bypass 3.0–3.5 m wide,
//!       │               │ bypass   │               │  2–3 m before/after the strip
//!       │               ├──┬────┬──┘               │  strip end 2–3 m past the line
//!  y=12 │ S ────────────│──│////│────────────── G  │  direct line crosses the strip
//!       │               │  │////│                  │  (3–5 m long, x₀ 14–19 m)
//!  y=0  └──────────────────┴────┴──────────────────┘
//! ```
//!
//! The unfavourable strip is dry sand, mud or snow (variant mod 3) and reaches from one
//! map edge (bottom or top, seeded) to 2–3 m past the direct line; around its open end
//! a paved patch offers the preferred bypass. Everything is flat (z = 0) and fully
//! observed, sent as four row bands.

use super::canvas::{ground_cell, surface_ids as sid, Canvas, Sequencer};
use super::rng::SplitMix64;
use super::Layout;
use crate::grid::GridGeometry;

/// The strip surfaces, cycled by variant.
const STRIPS: [u8; 3] = [sid::DRY_SAND, sid::MUD, sid::SNOW];

pub(crate) fn build(g: &GridGeometry, map_id: u64, variant: u32, rng: &mut SplitMix64) -> Layout {
    let (start, goal) = ((5.0, 12.0, 0.0), (35.0, 12.0));
    let line_y = start.1;
    let strip = STRIPS[variant as usize % STRIPS.len()];
    let x0 = rng.uniform(14.0, 19.0);
    let x1 = x0 + rng.uniform(3.0, 5.0);
    let past_m = rng.uniform(2.0, 3.0);
    let bypass_w_m = rng.uniform(3.0, 3.5);
    let before_m = rng.uniform(2.0, 3.0);
    let after_m = rng.uniform(2.0, 3.0);
    // `side` = +1: the strip comes from the bottom edge and the bypass passes above.
    let side = rng.sign();
    let end = line_y + side * past_m;
    let mut canvas = Canvas::new(*g);
    canvas.paint(|x, y| {
        let beyond = side * (y - end); // > 0 on the bypass side of the strip's end
        let surface = if (x0..x1).contains(&x) && beyond < 0.0 {
            strip
        } else if (x0 - before_m..x1 + after_m).contains(&x) && (0.0..bypass_w_m).contains(&beyond)
        {
            sid::PAVEMENT
        } else {
            sid::DIRT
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
