//! Rough terrain at scale (issue 12; docs/scenarios.md "Rough terrain at scale"): a
//! square, fully observed map of `size_m` × `size_m` on cells of `resolution_m`,
//! rolling dirt with scattered rocks and boxes. Seeded and deterministic: the same
//! (size, resolution, seed) always gives the same bytes.
//!
//! Ground: z(x, y) = Σₖ aₖ · n((x, y) / λₖ) over four octaves (λ 24 / 10 / 4 / 1.6 m,
//! a 0.50 / 0.20 / 0.06 / 0.015 m; steepest slope 3·a/λ ≤ 0.063, 3.6°, per octave), n
//! a seeded lattice noise in [−1, 1] blended with the C¹ smoothstep 3u² − 2u³: relief
//! ≤ ±0.775 m, slopes typically 2–5° (≤ 11°), a residual of a few centimetres.
//! Obstacles: one per [`OBSTACLE_AREA_M2`] m² on average, rocks (Ø 0.4–1.6 m) or boxes
//! (sides 0.4–2.0 m), z_upper 0.4–1.2 m above the ground and the OBSTRUCTION flag, none
//! centred within [`CLEAR_RADIUS_M`] of the start (5, 5) m (ψ = 45°) or the goal
//! (size − 5, size − 5) m. Sent as row bands of ≤ 64k cells (new map first).

use super::canvas::{ground_cell, surface_ids as sid, Canvas, Rect, Sequencer};
use super::rng::SplitMix64;
use crate::grid::GridGeometry;
use crate::increment::{Increment, ScenarioInfo};
use ipc_types::cell_flags;

/// Noise octaves: (wavelength λ, m; amplitude a, m).
pub const OCTAVES: [(f64, f64); 4] = [(24.0, 0.50), (10.0, 0.20), (4.0, 0.06), (1.6, 0.015)];
/// Map area per obstacle on average, m².
pub const OBSTACLE_AREA_M2: f64 = 80.0;
/// No obstacle centre within this distance of the start or goal, m.
pub const CLEAR_RADIUS_M: f64 = 4.0;
/// Distance of the start and goal from their corners along x and y, m.
pub const CORNER_INSET_M: f64 = 5.0;
/// Height of an obstacle's top above the support, range, m.
const OBSTACLE_HEIGHT_M: (f64, f64) = (0.4, 1.2);
/// Rock diameter range, m.
const ROCK_DIAMETER_M: (f64, f64) = (0.4, 1.6);
/// Box side range, m.
const BOX_SIDE_M: (f64, f64) = (0.4, 2.0);
/// Most cells per increment (row bands).
const BAND_CELLS: u32 = 65_536;
/// Family code in map IDs (the paper families use 1–5).
const FAMILY_CODE: u64 = 6;

/// The accepted map edge, m.
pub const SIZE_RANGE_M: (f64, f64) = (4.0, 400.0);
/// The accepted cell size, m.
pub const RESOLUTION_RANGE_M: (f64, f64) = (0.05, 1.0);

/// Parameters of a rough-terrain map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoughParams {
    /// Map edge (square map), m.
    pub size_m: f64,
    /// Cell edge, m.
    pub resolution_m: f32,
    /// Seed of the terrain and the obstacles.
    pub seed: u32,
    /// Map area per obstacle on average, m² ([`OBSTACLE_AREA_M2`] by default; ∞ for
    /// none).
    pub obstacle_area_m2: f64,
}

impl Default for RoughParams {
    fn default() -> Self {
        Self {
            size_m: 100.0,
            resolution_m: 0.2,
            seed: 1,
            obstacle_area_m2: OBSTACLE_AREA_M2,
        }
    }
}

/// Why a rough map could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoughError {
    /// Size or resolution out of range, or too many cells.
    #[error(
        "rough map of {size_m} m at {resolution_m} m is not supported (size {s0}–{s1} m, \
         resolution {r0}–{r1} m, at most {max} cells)",
        s0 = SIZE_RANGE_M.0, s1 = SIZE_RANGE_M.1, r0 = RESOLUTION_RANGE_M.0,
        r1 = RESOLUTION_RANGE_M.1, max = crate::grid::MAX_CELLS
    )]
    OutOfRange {
        /// Requested size, m.
        size_m: f64,
        /// Requested resolution, m.
        resolution_m: f32,
    },
}

/// A generated rough map: start/goal metadata (family `rough`, variant = seed) and the
/// increments.
#[derive(Debug, Clone, PartialEq)]
pub struct RoughMap {
    /// The grid.
    pub geometry: GridGeometry,
    /// Family, variant (the seed), start pose and goal.
    pub info: ScenarioInfo,
    /// The map, as increments in publication order.
    pub increments: Vec<Increment>,
    /// Number of obstacles placed.
    pub obstacles: usize,
}

/// The grid of a rough map: origin (0, 0), ⌈size / resolution⌉ cells a side.
pub fn geometry(p: &RoughParams) -> Result<GridGeometry, RoughError> {
    let bad = RoughError::OutOfRange {
        size_m: p.size_m,
        resolution_m: p.resolution_m,
    };
    let r = f64::from(p.resolution_m);
    if !(SIZE_RANGE_M.0..=SIZE_RANGE_M.1).contains(&p.size_m)
        || !(RESOLUTION_RANGE_M.0..=RESOLUTION_RANGE_M.1).contains(&r)
    {
        return Err(bad);
    }
    let n = (p.size_m / r - 1e-6).ceil() as u32;
    GridGeometry::new(0.0, 0.0, p.resolution_m, n, n).map_err(|_| bad)
}

/// One octave of value noise: seeded lattice values in [−1, 1], smoothstep-blended.
fn lattice_value(seed: u64, ix: i64, iy: i64) -> f64 {
    let key = seed
        ^ (ix as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (iy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    let bits = SplitMix64::new(key).next_u64() >> 11;
    bits as f64 / (1u64 << 52) as f64 - 1.0
}

fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i64, fy as i64);
    let s = |u: f64| u * u * (3.0 - 2.0 * u);
    let (tx, ty) = (s(x - fx), s(y - fy));
    let v00 = lattice_value(seed, ix, iy);
    let v10 = lattice_value(seed, ix + 1, iy);
    let v01 = lattice_value(seed, ix, iy + 1);
    let v11 = lattice_value(seed, ix + 1, iy + 1);
    let a = v00 + tx * (v10 - v00);
    let b = v01 + tx * (v11 - v01);
    a + ty * (b - a)
}

/// Ground height at (x, y), m: the sum of the [`OCTAVES`].
fn ground_z(seeds: &[u64; 4], x: f64, y: f64) -> f64 {
    OCTAVES
        .iter()
        .zip(seeds)
        .map(|(&(lambda, amp), &s)| amp * value_noise(s, x / lambda, y / lambda))
        .sum()
}

/// Builds the rough map of `p`.
pub fn generate(p: &RoughParams) -> Result<RoughMap, RoughError> {
    let g = geometry(p)?;
    // The extent in metres without the f32 resolution's rounding (40.000001 m).
    let (w_m, h_m) = g.extent_m();
    let (w_m, h_m) = ((w_m * 1e4).round() / 1e4, (h_m * 1e4).round() / 1e4);
    let mut rng = SplitMix64::new(0x5643_5450_524f_5547 ^ u64::from(p.seed));
    let seeds = [
        rng.next_u64(),
        rng.next_u64(),
        rng.next_u64(),
        rng.next_u64(),
    ];
    let mut canvas = Canvas::new(g);
    canvas.paint(|x, y| ground_cell(ground_z(&seeds, x, y), sid::DIRT));
    let start = (CORNER_INSET_M.min(0.5 * w_m), CORNER_INSET_M.min(0.5 * h_m));
    let goal = (w_m - start.0, h_m - start.1);
    let count = (w_m * h_m / p.obstacle_area_m2.max(1.0)).round() as usize;
    let mut placed = 0;
    for _ in 0..count {
        let (cx, cy) = (rng.uniform(0.0, w_m), rng.uniform(0.0, h_m));
        let rock = rng.next_u64() >> 63 == 0;
        let (sx, sy) = if rock {
            let d = rng.uniform(ROCK_DIAMETER_M.0, ROCK_DIAMETER_M.1);
            (d, d)
        } else {
            (
                rng.uniform(BOX_SIDE_M.0, BOX_SIDE_M.1),
                rng.uniform(BOX_SIDE_M.0, BOX_SIDE_M.1),
            )
        };
        let height = rng.uniform(OBSTACLE_HEIGHT_M.0, OBSTACLE_HEIGHT_M.1) as f32;
        let near = |(px, py): (f64, f64)| (cx - px).hypot(cy - py) < CLEAR_RADIUS_M;
        if near(start) || near(goal) {
            continue;
        }
        let (hx, hy) = (0.5 * sx, 0.5 * sy);
        let rect = Rect::covering_m(&g, cx - hx, cx + hx, cy - hy, cy + hy);
        canvas.modify(rect, |c, x, y| {
            let inside = !rock || (x - cx).hypot(y - cy) <= hx;
            if inside {
                c.z_upper_m = c.z_support_m + height;
                c.flags |= cell_flags::OBSTRUCTION;
            }
        });
        placed += 1;
    }
    let mut seq = Sequencer::new(&g, map_id(p));
    seq.push_row_bands(&canvas, (g.len() as u32).div_ceil(BAND_CELLS));
    Ok(RoughMap {
        geometry: g,
        info: ScenarioInfo {
            family: "rough".to_owned(),
            variant: p.seed,
            start_x_m: start.0,
            start_y_m: start.1,
            start_psi_deg: 45.0,
            goal_x_m: goal.0,
            goal_y_m: goal.1,
        },
        increments: seq.finish(),
        obstacles: placed,
    })
}

/// The map ID of a rough map: 0x5643 ("VC"), the family code 6 (8 bits), the cells
/// per side (16 bits) and the seed (24 bits), e.g. 0x5643_0601_f400_0001.
fn map_id(p: &RoughParams) -> u64 {
    let side = (p.size_m / f64::from(p.resolution_m)).round() as u64 & 0xffff;
    0x5643_0000_0000_0000 | (FAMILY_CODE << 40) | (side << 24) | u64::from(p.seed & 0xff_ffff)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_determinism() {
        let p = RoughParams {
            size_m: 20.0,
            resolution_m: 0.2,
            seed: 3,
            ..RoughParams::default()
        };
        let a = generate(&p).unwrap();
        let b = generate(&p).unwrap();
        assert_eq!(a, b);
        assert_eq!((a.geometry.width, a.geometry.height), (100, 100));
        let cells: usize = a.increments.iter().map(|i| i.cells.len()).sum();
        assert_eq!(cells, 10_000);
        let c = generate(&RoughParams { seed: 4, ..p }).unwrap();
        assert_ne!(a.increments, c.increments);
        assert!(generate(&RoughParams {
            size_m: 1000.0,
            ..p
        })
        .is_err());
        assert!(generate(&RoughParams {
            resolution_m: 0.0,
            ..p
        })
        .is_err());
    }

    #[test]
    fn relief_and_obstacles_as_documented() {
        let p = RoughParams {
            size_m: 40.0,
            resolution_m: 0.2,
            seed: 1,
            ..RoughParams::default()
        };
        let m = generate(&p).unwrap();
        let cells: Vec<_> = m.increments.iter().flat_map(|i| i.cells.iter()).collect();
        let bound: f64 = OCTAVES.iter().map(|o| o.1).sum();
        assert!(cells
            .iter()
            .all(|c| f64::from(c.z_support_m).abs() <= bound + 1e-6));
        let obstructed = cells
            .iter()
            .filter(|c| c.flags & cell_flags::OBSTRUCTION != 0)
            .count();
        assert!(m.obstacles > 10 && m.obstacles <= 20, "{}", m.obstacles);
        // Mean obstacle footprint is ~1 m², i.e. ~25 cells: a few hundred cells.
        assert!(obstructed > 100 && obstructed < 2_000, "{obstructed}");
        let spread = cells
            .iter()
            .map(|c| c.z_support_m)
            .fold((f32::MAX, f32::MIN), |(lo, hi), z| (lo.min(z), hi.max(z)));
        assert!(spread.1 - spread.0 > 0.3, "{spread:?}");
    }
}
