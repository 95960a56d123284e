//! Hidden object (paper Sec. III-E): a map that grows as a vehicle driving +x would
//! observe it, then reveals a parked vehicle on the route. Start (5, 12) m heading +x,
//! goal (35, 12) m.
//!
//! ```text
//!  y=24 ┌────────┬──┬──┬──┬──┬──┬──┬──┬──┬──┬──┬──┐
//!       │ inc. 1 │2 │3 │  │  ┌──┐ │  │  │  │  │17│  increments 2–17: 2 m bands
//!  y=12 │ S ─────│──│──│──│──│██│─│──│──│──│──│─G│  final increment: 2 × 4 m block
//!       │ x < 9 m│  │  │  │  └──┘ │  │  │  │  │  │  (z_upper +1.5 m, OBSTRUCTION)
//!  y=0  └────────┴──┴──┴──┴──┴──┴──┴──┴──┴──┴──┴──┘
//! ```
//! Every parameter and why: docs/scenarios.md "Hidden object". Gently undulating dirt;
//! increment 1 (new map) observes x < 9 m, increments 2–17 the next 2 m bands, the
//! final one turns a 2 × 4 m block on the line at x = 18–23 m into obstructions.

use super::canvas::{ground_cell, surface_ids as sid, Canvas, Rect, Sequencer};
use super::rng::SplitMix64;
use super::Layout;
use crate::grid::GridGeometry;
use ipc_types::cell_flags;
use std::f64::consts::TAU;

/// x up to which the first increment observes the map, m.
const FIRST_REVEAL_M: f64 = 9.0;
/// Depth of each later reveal band, m.
const BAND_M: f64 = 2.0;
/// Height of the block above the support, m.
const BLOCK_HEIGHT_M: f32 = 1.5;
/// Block footprint (long, short), m.
const BLOCK_M: (f64, f64) = (4.0, 2.0);

pub(crate) fn build(g: &GridGeometry, map_id: u64, variant: u32, rng: &mut SplitMix64) -> Layout {
    let (start, goal) = ((5.0, 12.0, 0.0), (35.0, 12.0));
    let amp_m = rng.uniform(0.03, 0.06);
    let (kx, ky) = (TAU / rng.uniform(8.0, 14.0), TAU / rng.uniform(8.0, 14.0));
    let (px, py) = (rng.uniform(0.0, TAU), rng.uniform(0.0, TAU));
    let block_x = rng.uniform(18.0, 23.0);
    let block_y = start.1 + rng.uniform(-0.6, 0.6);
    let (half_x, half_y) = if variant % 2 == 0 {
        (0.5 * BLOCK_M.1, 0.5 * BLOCK_M.0)
    } else {
        (0.5 * BLOCK_M.0, 0.5 * BLOCK_M.1)
    };
    let mut canvas = Canvas::new(*g);
    canvas.paint(|x, y| ground_cell(amp_m * (kx * x + px).sin() * (ky * y + py).sin(), sid::DIRT));
    let (width_m, height_m) = g.extent_m();
    let mut seq = Sequencer::new(g, map_id);
    seq.push(
        &canvas,
        Rect::covering_m(g, g.origin_x_m, FIRST_REVEAL_M, g.origin_y_m, height_m),
    );
    let mut x0 = FIRST_REVEAL_M;
    while x0 < g.origin_x_m + width_m {
        let x1 = (x0 + BAND_M).min(g.origin_x_m + width_m + 1.0);
        seq.push(&canvas, Rect::covering_m(g, x0, x1, g.origin_y_m, height_m));
        x0 += BAND_M;
    }
    let block = Rect::covering_m(
        g,
        block_x - half_x,
        block_x + half_x,
        block_y - half_y,
        block_y + half_y,
    );
    canvas.modify(block, |c, _, _| {
        c.z_upper_m = c.z_support_m + BLOCK_HEIGHT_M;
        c.flags |= cell_flags::OBSTRUCTION;
    });
    seq.push(&canvas, block);
    Layout {
        start,
        goal,
        increments: seq.finish(),
    }
}
