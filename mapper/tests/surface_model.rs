//! The support-surface model of fusion (docs/design.md §12.2), as properties over
//! cell sizes: the same sampled terrain fused at 0.2, 0.5, 1 and 2 m — a 10–15°
//! plane is never an obstruction, a 0.6 m box larger than a cell always is; the
//! support surface interpolates a sparse survey and leaves wide gaps unobserved;
//! returns above the body band do not raise `z_upper`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::cell_flags;
use mapper::fusion::{Fusion, FusionParams, Point, SurfaceParams};
use proptest::prelude::*;
use terrain::{GridGeometry, TerrainMap};

/// A small deterministic generator (xorshift64*), so a failing case replays.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Side of the sampled square, m.
const SIDE_M: f64 = 24.0;

/// A plane of slope `slope_deg` rising towards azimuth `azimuth_rad`, sampled at
/// `density` points per m², with an optional box of `box_side_m` × `box_side_m` and
/// height `box_height_m` whose lower-left corner is `box_at`.
fn sample(
    seed: u64,
    slope_deg: f64,
    azimuth_rad: f64,
    density: f64,
    boxed: Option<((f64, f64), f64, f64)>,
) -> Vec<Point> {
    let mut rng = Rng(seed | 1);
    let n = (SIDE_M * SIDE_M * density) as usize;
    let (gx, gy) = (
        slope_deg.to_radians().tan() * azimuth_rad.cos(),
        slope_deg.to_radians().tan() * azimuth_rad.sin(),
    );
    (0..n)
        .map(|_| {
            let (x, y) = (rng.unit() * SIDE_M, rng.unit() * SIDE_M);
            let mut z = 50.0 + gx * x + gy * y;
            if let Some(((bx, by), side, h)) = boxed {
                if (bx..bx + side).contains(&x) && (by..by + side).contains(&y) {
                    z += h;
                }
            }
            Point::new(x, y, z)
        })
        .collect()
}

fn surface_params(resolution_m: f64) -> FusionParams {
    FusionParams {
        min_points: 1,
        surface: Some(SurfaceParams {
            max_edge_m: (3.0 * resolution_m).max(1.0),
            body_band_m: 2.3,
        }),
        ..FusionParams::default()
    }
}

/// Fuses `points` at `resolution_m`, offline (two passes) or live (one batch).
fn fuse(points: &[Point], resolution_m: f64, offline: bool) -> TerrainMap {
    let cells = (SIDE_M / resolution_m).round() as u32;
    let g = GridGeometry::new(0.0, 0.0, resolution_m as f32, cells, cells).unwrap();
    let mut f = Fusion::new(g, 1, surface_params(resolution_m)).unwrap();
    if offline {
        f.bin_pass(points);
        f.build_surface();
        f.classify_pass(points);
        f.publish_all().unwrap();
    } else {
        f.add_batch(points, 1).unwrap();
    }
    f.map().clone()
}

/// Cells (index) overlapping the square [x0, x0 + side) × [y0, y0 + side).
fn cells_over(map: &TerrainMap, x0: f64, y0: f64, side: f64) -> Vec<usize> {
    let g = map.geometry();
    let r = f64::from(g.resolution_m);
    let mut out = Vec::new();
    for j in 0..g.height {
        for i in 0..g.width {
            let (cx, cy) = g.cell_center(i, j);
            let overlaps = cx + 0.5 * r > x0
                && cx - 0.5 * r < x0 + side
                && cy + 0.5 * r > y0
                && cy - 0.5 * r < y0 + side;
            if overlaps {
                out.push(g.index(i, j));
            }
        }
    }
    out
}

const RESOLUTIONS_M: [f64; 4] = [0.2, 0.5, 1.0, 2.0];

/// Random batches on one grid: each a disc of returns (radius 0.5–4 m) at a
/// random place over a bumpy slope with a 0.5 m box, noisy.
fn disc_batches(seed: u64, batches: usize) -> Vec<Vec<Point>> {
    let mut rng = Rng(seed | 1);
    let ground = |x: f64, y: f64| {
        let bump = 0.15 * (0.9 * x).sin() * (0.7 * y).cos();
        let in_box = (5.0..6.5).contains(&x) && (4.0..5.0).contains(&y);
        0.08 * x + 0.03 * y + bump + if in_box { 0.5 } else { 0.0 }
    };
    (0..batches)
        .map(|_| {
            let (cx, cy) = (1.0 + 10.0 * rng.unit(), 1.0 + 10.0 * rng.unit());
            let r = 0.5 + 3.5 * rng.unit();
            let n = 200 + (rng.unit() * 600.0) as usize;
            (0..n)
                .map(|_| {
                    let (a, d) = (std::f64::consts::TAU * rng.unit(), r * rng.unit().sqrt());
                    let (x, y) = (cx + d * a.cos(), cy + d * a.sin());
                    Point::new(x, y, ground(x, y) + 0.01 * (rng.unit() - 0.5))
                })
                .collect()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Live fusion re-finalizes only the cells whose returns or support changed;
    /// after every batch the published map still holds, within the map's change
    /// tolerance, what finalizing every cell afresh gives (exact publishing).
    #[test]
    fn the_published_map_is_every_cell_finalized_afresh(seed in any::<u64>()) {
        let g = GridGeometry::new(0.0, 0.0, 0.25, 48, 48).unwrap();
        let mut f = Fusion::new(g, 1, surface_params(0.25)).unwrap();
        for (k, batch) in disc_batches(seed, 6).iter().enumerate() {
            f.add_batch(batch, k as u64 + 1).unwrap();
            let mut header = f.snapshot(0).header;
            header.flags = 0;
            let fresh: Vec<_> = (0..g.len()).map(|c| f.finalized(c)).collect();
            let mut map = f.map().clone();
            let changes = map.apply(&header, &fresh).unwrap();
            prop_assert!(changes.cells.is_empty(), "batch {}: {} cells stale, e.g. {:?}",
                k, changes.cells.len(), changes.cells.first());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn a_10_to_15_degree_plane_is_never_an_obstruction(
        seed in any::<u64>(),
        slope_deg in 10.0f64..15.0,
        azimuth_rad in 0.0f64..std::f64::consts::TAU,
        offline in any::<bool>(),
    ) {
        let pts = sample(seed, slope_deg, azimuth_rad, 60.0, None);
        for r in RESOLUTIONS_M {
            let map = fuse(&pts, r, offline);
            let obstructed = map.obstruction().iter().filter(|&&o| o).count();
            prop_assert_eq!(obstructed, 0, "{} m cells: {} obstructions on a {:.1}° plane", r, obstructed, slope_deg);
            let observed = (0..map.geometry().len()).filter(|&k| map.geometry_observed(k)).count();
            prop_assert!(observed as f64 >= 0.95 * map.geometry().len() as f64, "{} m: {} observed", r, observed);
        }
    }

    #[test]
    fn a_box_of_0_6_m_larger_than_the_cell_is_always_an_obstruction(
        seed in any::<u64>(),
        slope_deg in 0.0f64..15.0,
        azimuth_rad in 0.0f64..std::f64::consts::TAU,
        bx in 6.0f64..10.0,
        by in 6.0f64..10.0,
        offline in any::<bool>(),
    ) {
        for r in RESOLUTIONS_M {
            let side = 2.5 * r + 1.0;
            let pts = sample(seed, slope_deg, azimuth_rad, 60.0, Some(((bx, by), side, 0.6)));
            let map = fuse(&pts, r, offline);
            let over = cells_over(&map, bx, by, side);
            let hit = over.iter().filter(|&&k| map.obstruction()[k]).count();
            prop_assert!(hit > 0, "{} m cells: the {:.1} m box on a {:.1}° slope is not an obstruction", r, side, slope_deg);
            // Away from the box (more than two cells and a TIN edge), no obstruction.
            let far = 2.0 * r + (3.0 * r).max(1.0) + 0.5;
            let g = map.geometry();
            for k in 0..g.len() {
                let (i, j) = g.cell_of(k);
                let (cx, cy) = g.cell_center(i, j);
                let outside = cx < bx - far || cx > bx + side + far || cy < by - far || cy > by + side + far;
                prop_assert!(!(outside && map.obstruction()[k]), "{} m: obstruction at ({:.1}, {:.1}) far from the box", r, cx, cy);
            }
        }
    }
}

#[test]
fn a_sparse_survey_is_interpolated_and_wide_gaps_stay_unobserved() {
    // 0.5 returns per m² on a 12° plane, none in a 10 m wide strip x ∈ [8, 18).
    let pts: Vec<Point> = sample(7, 12.0, 0.3, 0.5, None)
        .into_iter()
        .filter(|p| !(8.0..18.0).contains(&p.x_m))
        .collect();
    let g = GridGeometry::new(0.0, 0.0, 0.2, 120, 120).unwrap();
    let params = FusionParams {
        min_points: 1,
        surface: Some(SurfaceParams {
            max_edge_m: 4.0,
            body_band_m: 2.3,
        }),
        ..FusionParams::default()
    };
    let mut f = Fusion::new(g, 1, params).unwrap();
    f.bin_pass(&pts);
    f.build_surface();
    f.classify_pass(&pts);
    f.publish_all().unwrap();
    let map = f.map();
    let (gx, gy) = (
        12f64.to_radians().tan() * 0.3f64.cos(),
        12f64.to_radians().tan() * 0.3f64.sin(),
    );
    let (mut inferred, mut in_gap_filled, mut worst) = (0usize, 0usize, 0f64);
    for k in 0..g.len() {
        let (i, j) = g.cell_of(k);
        let (x, y) = g.cell_center(i, j);
        if !map.geometry_observed(k) {
            continue;
        }
        if map.flags()[k] & cell_flags::INFERRED != 0 {
            inferred += 1;
            let c = map.confidence()[k];
            assert!((0.0..=1.0).contains(&c), "confidence {c}");
        }
        if (12.0..14.0).contains(&x) {
            in_gap_filled += 1;
        }
        let truth = 50.0 + gx * x + gy * y;
        if (3.0..21.0).contains(&y) && !(6.0..20.0).contains(&x) && (3.0..21.0).contains(&x) {
            worst = worst.max((f64::from(map.z_support()[k]) - truth).abs());
        }
    }
    assert!(inferred > g.len() / 3, "{inferred} inferred cells");
    assert_eq!(in_gap_filled, 0, "cells 5 m into a 10 m gap were filled");
    assert!(
        worst < 0.02,
        "interpolated support off the plane by {worst} m"
    );
    assert!(
        map.obstruction().iter().all(|&o| !o),
        "a sparse plane gave obstructions"
    );
}

#[test]
fn returns_above_the_body_band_do_not_raise_z_upper_nor_obstruct() {
    // Flat ground at 10 m with a wire at 16 m (6 m up) across the square.
    let mut pts = sample(11, 0.0, 0.0, 40.0, None);
    for p in &mut pts {
        p.z_m -= 40.0;
    }
    let wire: Vec<Point> = (0..2400)
        .map(|k| Point::new(12.0 + 0.01 * (k % 3) as f64, 0.01 * k as f64, 16.0))
        .collect();
    pts.extend(wire);
    let g = GridGeometry::new(0.0, 0.0, 0.2, 120, 120).unwrap();
    let mut f = Fusion::new(g, 1, surface_params(0.2)).unwrap();
    let out = f.add_batch(&pts, 1).unwrap();
    assert_eq!(out.stats.overhead, 2400);
    let map = f.map();
    assert!(map.obstruction().iter().all(|&o| !o), "the wire obstructs");
    let span = (0..g.len())
        .filter(|&k| map.geometry_observed(k))
        .map(|k| map.z_upper()[k] - map.z_support()[k])
        .fold(0f32, f32::max);
    assert!(span < 0.01, "z_upper rose {span} m");
    // A low wall within the band does obstruct.
    let wall: Vec<Point> = (0..600)
        .map(|k| Point::new(6.05, 0.04 * k as f64, 10.9))
        .collect();
    f.add_batch(&wall, 2).unwrap();
    assert!(
        f.map().obstruction().iter().any(|&o| o),
        "a 0.9 m wall does not obstruct"
    );
}
