//! Fusion on point clouds with known ground truth (docs/design.md §12): a tilted
//! plane with a box on it and two surfaces, a hole without returns, label votes,
//! hostile points, the gated start-patch fill, and the increment contract (each
//! batch's increment changes exactly its cells; increments applied in order give
//! the map of one batch).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::{cell_flags, increment_flags, MapCell};
use mapper::fusion::{Fusion, FusionParams, Point, PointLabel, StartFill};
use proptest::prelude::*;
use terrain::scenario::SplitMix64;
use terrain::{GridGeometry, MapParams, TerrainMap};

const GRASS: u8 = 4;
const DIRT: u8 = 3;

/// Seeded noise.
struct Rng(SplitMix64);
impl Rng {
    fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        self.0.uniform(0.0, 1.0)
    }
    /// Roughly normal (sum of four uniforms), standard deviation `s`.
    fn noise(&mut self, s: f64) -> f64 {
        let u: f64 = (0..4).map(|_| self.unit()).sum::<f64>() - 2.0;
        u * s * (3.0f64).sqrt()
    }
}

/// The scene: 20 × 10 m at 0.2 m, origin (100, 50); ground z = 1 + 0.05·x' + 0.02·y'
/// (x', y' from the origin); grass for x' < 10, dirt beyond; a 1.2 × 1.2 × 0.8 m box
/// with its lower-left corner at (13, 4); no returns in the hole [4, 6) × [6, 8).
const OX: f64 = 100.0;
const OY: f64 = 50.0;
const BOX: (f64, f64, f64, f64) = (13.0, 14.2, 4.0, 5.2);
const BOX_H: f64 = 0.8;
const HOLE: (f64, f64, f64, f64) = (4.0, 6.0, 6.0, 8.0);
const NOISE_M: f64 = 0.01;

fn ground(xl: f64, yl: f64) -> f64 {
    1.0 + 0.05 * xl + 0.02 * yl
}

fn in_rect(r: (f64, f64, f64, f64), x: f64, y: f64) -> bool {
    x >= r.0 && x < r.1 && y >= r.2 && y < r.3
}

fn geometry() -> GridGeometry {
    GridGeometry::new(OX, OY, 0.2, 100, 50).unwrap()
}

/// Returns of the scene: `per_m2` ground returns per m² (one label in ten flipped
/// to the other surface), box tops and walls labelled `box_label`.
fn scene(per_m2: usize, box_label: PointLabel, seed: u64) -> Vec<Point> {
    let mut rng = Rng::new(seed);
    let mut pts = Vec::new();
    let n = 200 * per_m2;
    for _ in 0..n {
        let (xl, yl) = (rng.unit() * 20.0, rng.unit() * 10.0);
        if in_rect(HOLE, xl, yl) {
            continue;
        }
        let z = ground(xl, yl) + rng.noise(NOISE_M);
        if in_rect(BOX, xl, yl) {
            // The box top hides the ground beneath it.
            let top = ground(BOX.0, BOX.2) + BOX_H + rng.noise(NOISE_M);
            pts.push(Point::labelled(OX + xl, OY + yl, top, box_label));
            continue;
        }
        let mut label = if xl < 10.0 { GRASS } else { DIRT };
        if rng.unit() < 0.1 {
            label = if label == GRASS { DIRT } else { GRASS };
        }
        pts.push(Point::labelled(
            OX + xl,
            OY + yl,
            z,
            PointLabel::Surface(label),
        ));
    }
    // Walls: returns up the four sides.
    for k in 0..400 {
        let t = f64::from(k % 100) / 100.0;
        let h = rng.unit() * BOX_H;
        let (xl, yl) = match k / 100 {
            0 => (BOX.0 + t * (BOX.1 - BOX.0), BOX.2),
            1 => (BOX.0 + t * (BOX.1 - BOX.0), BOX.3 - 1e-6),
            2 => (BOX.0, BOX.2 + t * (BOX.3 - BOX.2)),
            _ => (BOX.1 - 1e-6, BOX.2 + t * (BOX.3 - BOX.2)),
        };
        let z = ground(BOX.0, BOX.2) + h;
        pts.push(Point::labelled(OX + xl, OY + yl, z, box_label));
    }
    pts
}

fn centre_local(g: &GridGeometry, i: u32, j: u32) -> (f64, f64) {
    let (x, y) = g.cell_center(i, j);
    (x - OX, y - OY)
}

/// The cell's footprint lies entirely in `r` (local metres).
fn cell_inside(g: &GridGeometry, i: u32, j: u32, r: (f64, f64, f64, f64)) -> bool {
    let (x, y) = centre_local(g, i, j);
    let h = 0.5 * f64::from(g.resolution_m);
    x - h >= r.0 - 1e-6 && x + h <= r.1 + 1e-6 && y - h >= r.2 - 1e-6 && y + h <= r.3 + 1e-6
}

/// The cell's footprint meets `r` (local metres).
fn cell_meets(g: &GridGeometry, i: u32, j: u32, r: (f64, f64, f64, f64)) -> bool {
    let (x, y) = centre_local(g, i, j);
    let h = 0.5 * f64::from(g.resolution_m);
    x + h > r.0 && x - h < r.1 && y + h > r.2 && y - h < r.3
}

/// Lower-support tolerance, m: the 10 % quantile of N(0, 1 cm) noise lies ~1.3 σ below
/// the plane, and the plane rises up to 0.054·0.1 m across half a cell.
const Z_TOL_M: f32 = 0.035;

#[test]
fn plane_with_a_box_and_two_surfaces() {
    let g = geometry();
    let mut f = Fusion::new(g, 1, FusionParams::default()).unwrap();
    let pts = scene(400, PointLabel::Unlabelled, 7);
    let out = f.add_batch(&pts, 5).unwrap();
    let inc = out.increment.as_ref().unwrap();
    assert_ne!(inc.header.flags & increment_flags::NEW_MAP, 0);
    let m = f.map();
    let (mut ground_cells, mut max_err, mut gammas, mut wrong) = (0, 0.0f32, Vec::new(), 0);
    for j in 0..g.height {
        for i in 0..g.width {
            let k = g.index(i, j);
            let (x, y) = centre_local(&g, i, j);
            if cell_inside(&g, i, j, HOLE) {
                // No returns: unobserved, never 0-filled.
                assert_eq!(m.flags()[k], 0, "hole cell ({i},{j})");
                assert!(m.z_support()[k].is_nan() && m.z_upper()[k].is_nan());
                assert_eq!((m.surface()[k], m.confidence()[k]), (0, 0.0));
                continue;
            }
            if cell_meets(&g, i, j, HOLE) {
                continue;
            }
            assert_ne!(m.flags()[k] & cell_flags::GEOMETRY_OBSERVED, 0, "({i},{j})");
            if cell_meets(&g, i, j, BOX) {
                continue;
            }
            let err = (m.z_support()[k] - ground(x, y) as f32).abs();
            max_err = max_err.max(err);
            assert!(err < Z_TOL_M, "z_support ({i},{j}) off by {err} m");
            assert!(m.z_upper()[k] - m.z_support()[k] < 0.1, "span at ({i},{j})");
            // Surfaces: 90 % of the votes for the true side's surface.
            if (x - 10.0).abs() > 0.2 {
                // One label in ten is flipped, so a sparse cell may rarely be won
                // by the wrong surface: counted, not forbidden.
                let want = if x < 10.0 { GRASS } else { DIRT };
                if m.surface()[k] != want {
                    wrong += 1;
                }
                assert_ne!(m.flags()[k] & cell_flags::SURFACE_OBSERVED, 0);
                gammas.push(f64::from(m.confidence()[k]));
            }
            ground_cells += 1;
        }
    }
    assert!(ground_cells > 4000, "{ground_cells}");
    // 16 returns per cell, 90 % for the true surface: mean γ ≈ 0.9 · 16/17 ≈ 0.85.
    let mean = gammas.iter().sum::<f64>() / gammas.len() as f64;
    assert!((0.80..0.88).contains(&mean), "mean γ {mean}");
    assert!(
        wrong * 200 < gammas.len(),
        "{wrong} of {} cells won by the wrong surface",
        gammas.len()
    );
    assert!(max_err > 0.0);
    // The box: every cell on its outline is stamped (span or support step above
    // 0.30 m), the interior carries the top height, and the ground away from it is free.
    for j in 0..g.height {
        for i in 0..g.width {
            let k = g.index(i, j);
            if cell_meets(&g, i, j, BOX) && !cell_inside(&g, i, j, (13.2, 14.0, 4.2, 5.0)) {
                assert!(m.obstruction()[k], "box outline cell ({i},{j}) not stamped");
            }
            if cell_inside(&g, i, j, (13.2, 14.0, 4.2, 5.0)) {
                let top = (ground(BOX.0, BOX.2) + BOX_H) as f32;
                assert!(
                    (m.z_support()[k] - top).abs() < Z_TOL_M,
                    "box top ({i},{j})"
                );
            }
            let (x, y) = centre_local(&g, i, j);
            let far = x < BOX.0 - 0.5 || x > BOX.1 + 0.5 || y < BOX.2 - 0.5 || y > BOX.3 + 0.5;
            let near_hole = cell_meets(&g, i, j, (3.6, 6.4, 5.6, 8.4));
            if far && !near_hole {
                assert!(!m.obstruction()[k], "free ground ({i},{j}) stamped");
            }
        }
    }
}

#[test]
fn labelled_box_sets_the_source_obstruction_flag() {
    let g = geometry();
    let mut f = Fusion::new(g, 1, FusionParams::default()).unwrap();
    f.add_batch(&scene(200, PointLabel::Obstruction, 9), 1)
        .unwrap();
    let m = f.map();
    for j in 0..g.height {
        for i in 0..g.width {
            let k = g.index(i, j);
            if cell_inside(&g, i, j, BOX) {
                assert_ne!(m.flags()[k] & cell_flags::OBSTRUCTION, 0, "({i},{j})");
                assert!(m.obstruction()[k]);
                // Obstruction votes count against surfaces: no surface here.
                assert_eq!(m.flags()[k] & cell_flags::SURFACE_OBSERVED, 0);
            } else if !cell_meets(&g, i, j, BOX) {
                assert_eq!(m.flags()[k] & cell_flags::OBSTRUCTION, 0, "({i},{j})");
            }
        }
    }
}

#[test]
fn votes_confidence_and_too_few_returns() {
    let g = GridGeometry::new(0.0, 0.0, 1.0, 4, 1).unwrap();
    let mut f = Fusion::new(g, 1, FusionParams::default()).unwrap();
    let mut pts = Vec::new();
    // Cell 0: 7 grass, 3 dirt, 2 unlabelled → grass, γ = 7 / (10 + 1).
    for k in 0..12 {
        let label = match k {
            0..=6 => PointLabel::Surface(GRASS),
            7..=9 => PointLabel::Surface(DIRT),
            _ => PointLabel::Unlabelled,
        };
        pts.push(Point::labelled(0.5, 0.5, 2.0 + 0.01 * f64::from(k), label));
    }
    // Cell 1: two returns only (min_points 3) → unobserved.
    pts.push(Point::new(1.5, 0.5, 1.0));
    pts.push(Point::new(1.5, 0.5, 1.0));
    // Cell 2: three unlabelled returns → geometry without surface.
    for z in [3.0, 3.2, 3.1] {
        pts.push(Point::new(2.5, 0.5, z));
    }
    let out = f.add_batch(&pts, 1).unwrap();
    assert_eq!(out.changes.cells, vec![0, 2]);
    assert_eq!(out.stats.cells_touched, 3);
    let m = f.map();
    assert_eq!(m.surface()[0], GRASS);
    assert!((m.confidence()[0] - 7.0 / 11.0).abs() < 1e-6);
    // ⌈0.1 · 12⌉ = 2nd lowest of 2.00, 2.01, … ; highest 2.11.
    assert!((m.z_support()[0] - 2.01).abs() < 1e-6);
    assert!((m.z_upper()[0] - 2.11).abs() < 1e-6);
    assert_eq!(m.flags()[1], 0);
    assert_eq!(
        m.flags()[2],
        cell_flags::GEOMETRY_OBSERVED,
        "geometry only, no surface"
    );
    assert_eq!(m.z_support()[2], 3.0);
    // A third return in cell 1 makes it observed: the next increment covers just it.
    let out = f.add_batch(&[Point::new(1.5, 0.5, 1.2)], 2).unwrap();
    let inc = out.increment.unwrap();
    assert_eq!(inc.header.flags, 0);
    assert_eq!(inc.header.seq, 2);
    assert_eq!(
        (inc.header.patch_i0, inc.header.patch_w, inc.cells.len()),
        (1, 1, 1)
    );
    assert_eq!(out.changes.cells, vec![1]);
    // Nothing new: no increment.
    let out = f.add_batch(&[Point::new(2.5, 0.5, 3.05)], 3).unwrap();
    assert!(out.increment.is_none() && out.changes.is_empty());
}

#[test]
fn hostile_points_are_dropped_and_counted() {
    let g = GridGeometry::new(0.0, 0.0, 0.5, 4, 4).unwrap();
    let mut f = Fusion::new(g, 1, FusionParams::default()).unwrap();
    let pts = [
        Point::new(f64::NAN, 0.5, 0.0),
        Point::new(0.5, f64::INFINITY, 0.0),
        Point::new(0.5, 0.5, f64::NAN),
        Point::new(0.5, 0.5, 2.0e5),
        Point::new(-1.0, 0.5, 0.0),
        Point::new(2.0, 0.5, 0.0),
        Point::new(1e300, -1e300, 0.0),
        Point::new(0.5, 0.5, 1.0),
    ];
    let out = f.add_batch(&pts, 1).unwrap();
    assert_eq!(
        (out.stats.invalid, out.stats.outside, out.stats.used),
        (4, 3, 1)
    );
    assert!(out.increment.is_none(), "one return is below min_points");
    assert!(FusionParams {
        support_quantile: f32::NAN,
        ..FusionParams::default()
    }
    .validate()
    .unwrap_err()
    .to_string()
    .contains("support_quantile"));
    assert!(Fusion::new(
        g,
        1,
        FusionParams {
            min_points: 0,
            ..FusionParams::default()
        }
    )
    .is_err());
}

#[test]
fn parallel_and_sequential_binning_agree() {
    let g = geometry();
    let pts = scene(100, PointLabel::Obstruction, 3);
    let mut seq = Fusion::new(
        g,
        1,
        FusionParams {
            parallel_min_points: usize::MAX,
            ..FusionParams::default()
        },
    )
    .unwrap();
    let mut par = Fusion::new(
        g,
        1,
        FusionParams {
            parallel_min_points: 1,
            ..FusionParams::default()
        },
    )
    .unwrap();
    let a = seq.add_batch(&pts, 1).unwrap();
    let b = par.add_batch(&pts, 1).unwrap();
    assert_eq!(a.changes, b.changes);
    assert!(same_maps(seq.map(), par.map()));
}

#[test]
fn start_patch_fill_is_gated_and_inferred() {
    let g = geometry();
    // A start patch around the hole's centre (local (5, 7)): the hole is 2 × 2 m, the
    // patch 3 m, so its observed rim feeds the plane fit.
    let fill = StartFill::at(OX + 5.0, OY + 7.0);
    let params = FusionParams {
        start_fill: Some(fill),
        ..FusionParams::default()
    };
    let mut f = Fusion::new(g, 1, params).unwrap();
    let out = f
        .add_batch(&scene(200, PointLabel::Unlabelled, 11), 1)
        .unwrap();
    // Off by default: the same scene leaves the hole unobserved.
    let mut plain = Fusion::new(g, 1, FusionParams::default()).unwrap();
    plain
        .add_batch(&scene(200, PointLabel::Unlabelled, 11), 1)
        .unwrap();
    assert!(plain
        .map()
        .flags()
        .iter()
        .all(|f| f & cell_flags::INFERRED == 0));
    let m = f.map();
    let patch = (3.5, 6.5, 5.5, 8.5);
    let mut filled = 0;
    for j in 0..g.height {
        for i in 0..g.width {
            let k = g.index(i, j);
            let (x, y) = centre_local(&g, i, j);
            let in_patch = in_rect(patch, x, y);
            if in_patch && plain.map().flags()[k] == 0 {
                // Every unobserved patch cell (the hole, and the odd sparse cell
                // around it) is filled and flagged inferred.
                assert_eq!(
                    m.flags()[k],
                    cell_flags::GEOMETRY_OBSERVED | cell_flags::INFERRED,
                    "patch cell ({i},{j}) filled"
                );
                // The fitted plane runs through the lower supports (≈1.3 σ low).
                let err = (m.z_support()[k] - ground(x, y) as f32).abs();
                assert!(err < Z_TOL_M, "fill ({i},{j}) off by {err}");
                filled += 1;
            } else {
                assert_eq!(
                    m.flags()[k],
                    plain.map().flags()[k],
                    "({i},{j}) changed by the fill"
                );
            }
        }
    }
    assert!(filled >= 100, "{filled}");
    assert_eq!(out.stats.cells_inferred, filled);
    // The gate: a rough rim (the box) fails the RMS test and fills nothing.
    let rough = FusionParams {
        start_fill: Some(StartFill::at(OX + 13.6, OY + 4.6)),
        ..FusionParams::default()
    };
    let mut r = Fusion::new(g, 1, rough).unwrap();
    let out = r
        .add_batch(&scene(200, PointLabel::Unlabelled, 11), 1)
        .unwrap();
    assert_eq!(out.stats.cells_inferred, 0);
    // Observing the filled cells later replaces the fill by observed cells.
    let mut rng = Rng::new(5);
    let late: Vec<Point> = (0..4000)
        .map(|_| {
            let (xl, yl) = (HOLE.0 + rng.unit() * 2.0, HOLE.2 + rng.unit() * 2.0);
            Point::new(OX + xl, OY + yl, ground(xl, yl))
        })
        .collect();
    let out = f.add_batch(&late, 2).unwrap();
    assert_eq!(
        out.stats.cells_inferred,
        filled - 100,
        "only the sparse rim cells stay inferred"
    );
    for j in 0..g.height {
        for i in 0..g.width {
            if cell_inside(&g, i, j, HOLE) {
                assert_eq!(
                    f.map().flags()[g.index(i, j)],
                    cell_flags::GEOMETRY_OBSERVED
                );
            }
        }
    }
}

// ------------------------------------------------------------ the increment contract

/// Bitwise cell equality (NaN equals NaN).
fn same_cell(a: &MapCell, b: &MapCell) -> bool {
    a.z_support_m.to_bits() == b.z_support_m.to_bits()
        && a.z_upper_m.to_bits() == b.z_upper_m.to_bits()
        && a.confidence.to_bits() == b.confidence.to_bits()
        && a.surface == b.surface
        && a.flags == b.flags
}

fn same_maps(a: &TerrainMap, b: &TerrainMap) -> bool {
    a.geometry() == b.geometry()
        && (0..a.geometry().len()).all(|k| same_cell(&a.cell(k), &b.cell(k)))
        && a.obstruction() == b.obstruction()
}

fn label() -> impl Strategy<Value = PointLabel> {
    prop_oneof![
        Just(PointLabel::Unlabelled),
        (1u8..=6).prop_map(PointLabel::Surface),
        Just(PointLabel::Obstruction),
    ]
}

/// Points on a 3 × 2 m grid at 0.5 m, z on a 1/64 m lattice (exact in f32, so every
/// change is either 0 or above the 1e-4 change tolerance), a few outside.
fn point() -> impl Strategy<Value = Point> {
    (-0.4f64..3.4, -0.4f64..2.4, -40i32..40, label())
        .prop_map(|(x, y, z, l)| Point::labelled(x, y, f64::from(z) / 64.0, l))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Batches fed one after the other, their increments applied in order to a
    /// receiver map, give the same map as all points in one batch; each increment
    /// changes on the receiver exactly the cells fusion reported.
    #[test]
    fn increments_in_order_equal_one_batch(
        batches in prop::collection::vec(prop::collection::vec(point(), 0..40), 1..8),
        min_points in 1u32..4,
        fill in any::<bool>(),
    ) {
        let g = GridGeometry::new(0.0, 0.0, 0.5, 6, 4).unwrap();
        let params = FusionParams {
            min_points,
            start_fill: fill.then(|| StartFill {
                min_fit_cells: 3,
                max_rms_m: 1.0,
                max_slope_deg: 80.0,
                ..StartFill::at(1.5, 1.0)
            }),
            ..FusionParams::default()
        };
        let mut inc_f = Fusion::new(g, 9, params).unwrap();
        let mut receiver = TerrainMap::new(g, 0, MapParams::default()).unwrap();
        let mut first = true;
        for (b, batch) in batches.iter().enumerate() {
            let out = inc_f.add_batch(batch, b as u64).unwrap();
            match &out.increment {
                Some(inc) => {
                    prop_assert_eq!(inc.header.flags & increment_flags::NEW_MAP != 0, first);
                    first = false;
                    let ch = receiver.apply(&inc.header, &inc.cells).unwrap();
                    prop_assert_eq!(&ch.cells, &out.changes.cells);
                    // The patch is the bounding rectangle of the changed cells.
                    let (i0, j0) = g.cell_of(out.changes.cells[0] as usize);
                    prop_assert!(inc.header.patch_j0 == j0 && inc.header.patch_i0 <= i0);
                }
                None => prop_assert!(out.changes.cells.is_empty()),
            }
            prop_assert!(same_maps(&receiver, inc_f.map()) || first);
        }
        let all: Vec<Point> = batches.concat();
        let mut one = Fusion::new(g, 9, params).unwrap();
        let out = one.add_batch(&all, 0).unwrap();
        let mut single = TerrainMap::new(g, 0, MapParams::default()).unwrap();
        if let Some(inc) = &out.increment {
            single.apply(&inc.header, &inc.cells).unwrap();
        }
        prop_assert!(same_maps(&receiver, &single), "in-order increments differ from one batch");
        prop_assert!(same_maps(one.map(), inc_f.map()));
    }
}

// ------------------------------------------------------------ the publish deadband

/// 50 returns per cell at one height on a 2 × 2 m patch, one surface.
fn dense_flat_patch() -> Vec<Point> {
    let mut pts = Vec::new();
    for j in 0..10 {
        for i in 0..10 {
            for k in 0..50 {
                let (dx, dy) = (0.01 + 0.0036 * f64::from(k % 50), 0.1);
                pts.push(Point::labelled(
                    0.2 * f64::from(i) + dx,
                    0.2 * f64::from(j) + dy,
                    0.75,
                    PointLabel::Surface(GRASS),
                ));
            }
        }
    }
    pts
}

/// Seeing the same cells again with nothing new (their γ moves by < 0.02) publishes
/// no cell under the live deadband; without it, every cell is published again.
#[test]
fn an_unchanged_re_observation_publishes_no_cells() {
    let g = GridGeometry::new(0.0, 0.0, 0.2, 10, 10).unwrap();
    let pts = dense_flat_patch();
    for (band, republished) in [
        (mapper::fusion::PublishDeadband::LIVE, 0),
        (mapper::fusion::PublishDeadband::default(), 100),
    ] {
        let params = FusionParams {
            publish_deadband: band,
            ..FusionParams::default()
        };
        let mut f = Fusion::new(g, 1, params).unwrap();
        let first = f.add_batch(&pts, 1).unwrap();
        assert_eq!(first.changes.cells.len(), 100);
        let again = f.add_batch(&pts, 2).unwrap();
        assert_eq!(again.changes.cells.len(), republished, "{band:?}");
        assert_eq!(again.increment.is_some(), republished > 0, "{band:?}");
    }
}

/// Whether `published` is `exact` up to the deadband (plus the map's tolerance):
/// flags and surface equal, heights and γ within the band.
fn within_band(
    published: &MapCell,
    exact: &MapCell,
    band: mapper::fusion::PublishDeadband,
) -> bool {
    let near = |a: f32, b: f32, d: f32| (a.is_nan() && b.is_nan()) || (a - b).abs() <= d + 1e-4;
    published.flags == exact.flags
        && published.surface == exact.surface
        && near(published.z_support_m, exact.z_support_m, band.z_m)
        && near(published.z_upper_m, exact.z_upper_m, band.z_m)
        && near(published.confidence, exact.confidence, band.confidence)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Under the live deadband the receiver of the increments still holds exactly
    /// fusion's published map (each increment changes there exactly the cells
    /// fusion reported), and that map is the one-batch map up to the band.
    #[test]
    fn under_the_deadband_the_receiver_holds_the_published_map(
        batches in prop::collection::vec(prop::collection::vec(point(), 0..40), 1..8),
        min_points in 1u32..4,
    ) {
        let g = GridGeometry::new(0.0, 0.0, 0.5, 6, 4).unwrap();
        let band = mapper::fusion::PublishDeadband { z_m: 0.05, confidence: 0.1 };
        let params = FusionParams { min_points, publish_deadband: band, ..FusionParams::default() };
        let mut live = Fusion::new(g, 9, params).unwrap();
        let mut receiver = TerrainMap::new(g, 0, MapParams::default()).unwrap();
        for (b, batch) in batches.iter().enumerate() {
            let out = live.add_batch(batch, b as u64).unwrap();
            if let Some(inc) = &out.increment {
                let ch = receiver.apply(&inc.header, &inc.cells).unwrap();
                prop_assert_eq!(&ch.cells, &out.changes.cells);
                prop_assert!(same_maps(&receiver, live.map()));
            } else {
                prop_assert!(out.changes.cells.is_empty());
            }
        }
        let mut one = Fusion::new(g, 9, FusionParams { min_points, ..FusionParams::default() }).unwrap();
        one.add_batch(&batches.concat(), 0).unwrap();
        for k in 0..g.len() {
            prop_assert!(within_band(&live.map().cell(k), &one.map().cell(k), band),
                "cell {}: {:?} vs {:?}", k, live.map().cell(k), one.map().cell(k));
        }
    }
}
