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
//!
//! Parameters and why (docs/scenarios.md has the calibration):
//! - **Field: dirt** (Wong's sandy loam, c = 0.119 for the Table II vehicle), flat
//!   (z = 0) and fully observed, so only the surface term differs between routes.
//! - **Strip: snow** (c = 0.897), the only catalogued surface clearly costlier than
//!   dirt for this vehicle: dry sand (0.172) is within the cost of a detour and mud
//!   (0.069) is *cheaper* than dirt, so neither is unfavourable here.
//! - **Strip length along the line 3.5–5.0 m** (x₀ = 14–20 m): a short strip. It is
//!   the one geometric input calibrated against a Baseline row: a straight Baseline
//!   crossing costs T̄ = 0.119 + (ℓ/30 m)·(0.897 − 0.119), so with half the variants
//!   tying at 0.119 the family's Baseline mean is ≈ 0.174 (paper: 0.173).
//! - **The strip reaches from one map edge** (bottom or top, seeded) to its end, so the
//!   only way round is past its end, over open dirt that stays ≥ 10 m wide up to the
//!   other edge: a bypass far wider than the vehicle (1.4 m, track 1.2 m).
//! - **Crossing variants (even): the end lies p = 0.8–1.1 m past the line.** p > 0.7 m
//!   puts both wheel pairs of the straight Baseline route on snow. The smallest lateral
//!   shift the lattice can make (two 45° turns of the 3 m radius) is 2.0 m, which
//!   leaves the inner wheels ≥ 0.3 m clear of the strip: centre-sampled and
//!   contact-sampled surface costs see the same detour, so contact placement does not
//!   decide it (paper: Center-cell and VCTP give identical paths here).
//! - **Tie variants (odd): the end stops g = 1.5–3.0 m short of the line**, so the
//!   direct line, the contacts and the body stay on dirt and every method drives
//!   straight (paper: four maps improve, four tie).
//!
//! Sent as four row bands.

use super::canvas::{ground_cell, surface_ids as sid, Canvas, Sequencer};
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
    let mut seq = Sequencer::new(g, map_id);
    seq.push_row_bands(&canvas, 4);
    Layout {
        start: START,
        goal: GOAL,
        increments: seq.finish(),
    }
}
