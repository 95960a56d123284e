//! Surface avoidance (paper Sec. III-E): a short unfavourable strip and a broad
//! preferred bypass around its end. Start (5, 12) m heading +x, goal (35, 12) m.
//!
//! ```text
//!  y=24 ┌──────────────────────────────────────────┐
//!       │ dirt field       bypass: open dirt,       │  even variants ("crossing"):
//!       │                  ≥ 10 m wide              │  the strip ends p = 0.8–1.1 m
//!       │ · · · · · · · ·┌────┐· · · · · · · · · · │  past the direct line
//!  y=12 │ S ─────────────│////│──────────────── G  │
//!       │                │snow│                    │  odd variants ("tie"): it stops
//!  y=0  └────────────────┴────┴────────────────────┘  g = 1.5–3 m short of the line
//! ```
//! Every parameter, why it has its value, and the calibration (strip length 3.5–5.0 m
//! against the Baseline mean T̄ 0.173): docs/scenarios.md "Surface avoidance". Flat,
//! fully observed dirt (c 0.119) and snow (c 0.897); sent as four row bands.

use super::canvas::{ground_cell, surface_ids as sid, Canvas};
use super::rng::SplitMix64;
use super::{Layout, GOAL, START};
use crate::grid::GridGeometry;

/// Strip start along x, m.
const STRIP_X0_M: (f64, f64) = (14.0, 20.0);
/// Strip length along the line, m.
const STRIP_LEN_M: (f64, f64) = (3.5, 5.0);
/// How far the strip's end lies past the line in crossing variants, m.
const PAST_M: (f64, f64) = (0.8, 1.1);
/// How far the strip's end stops short of the line in tie variants, m.
const SHORT_M: (f64, f64) = (1.5, 3.0);

/// Whether a variant's strip crosses the direct line (even variants) or not.
pub(crate) fn crosses_line(variant: u32) -> bool {
    variant % 2 == 0
}

pub(crate) fn build(g: &GridGeometry, map_id: u64, variant: u32, rng: &mut SplitMix64) -> Layout {
    let line_y = START.1;
    let x0 = rng.uniform(STRIP_X0_M.0, STRIP_X0_M.1);
    let x1 = x0 + rng.uniform(STRIP_LEN_M.0, STRIP_LEN_M.1);
    // `side` = +1: the strip comes up from the bottom edge; −1: down from the top.
    let side = rng.sign();
    let past = rng.uniform(PAST_M.0, PAST_M.1);
    let short = rng.uniform(SHORT_M.0, SHORT_M.1);
    let end = if crosses_line(variant) {
        line_y + side * past
    } else {
        line_y - side * short
    };
    let mut canvas = Canvas::new(*g);
    canvas.paint(|x, y| {
        let on_strip = (x0..x1).contains(&x) && side * (y - end) < 0.0;
        ground_cell(0.0, if on_strip { sid::SNOW } else { sid::DIRT })
    });
    Layout::fully_observed(START, GOAL, map_id, &canvas)
}
