//! Property tests of the map model (docs/design.md §2): split application, exact change sets,
//! bilinear sampling of planes and the 0.30 m obstruction stamping rule, each
//! checked against a brute-force oracle written independently of `map.rs`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader, PROTOCOL_VERSION};
use proptest::prelude::*;
use terrain::{GridGeometry, MapParams, Sample, TerrainMap};

const STEP_M: f32 = 0.30;
const TOL: f32 = 1e-4;

// ---------------------------------------------------------------- generators

fn geometry() -> impl Strategy<Value = GridGeometry> {
    (
        -20.0f64..20.0,
        -20.0f64..20.0,
        prop::sample::select(vec![0.1f32, 0.2, 0.5, 1.0]),
        1u32..=9,
        1u32..=9,
    )
        .prop_map(|(x, y, r, w, h)| GridGeometry::new(x, y, r, w, h).unwrap())
}

/// Values near the 0.30 m threshold and near the 1e-4 change tolerance.
fn height() -> impl Strategy<Value = f32> {
    (
        prop::sample::select(vec![-0.2f32, 0.0, 0.1, 0.29, 0.3, 0.31, 0.6]),
        prop::sample::select(vec![0.0f32, 5e-5, -5e-5, 2e-4]),
    )
        .prop_map(|(b, j)| b + j)
}

/// A valid increment cell: any flag subset, with values (and garbage in the
/// unobserved fields) that exercise normalisation and both thresholds.
fn cell() -> impl Strategy<Value = MapCell> {
    (
        0u8..16,
        height(),
        prop_oneof![
            Just(None),
            prop::sample::select(vec![0.0f32, 0.2, 0.3, 0.31, 0.5, 5e-5]).prop_map(Some)
        ],
        prop::sample::select(vec![0.0f32, 0.5, 0.50005, 0.6, 1.0]),
        1u8..=7,
        prop::sample::select(vec![f32::NAN, 0.0, 7.5]),
    )
        .prop_map(|(flags, z, span, confidence, surface, garbage)| {
            let geometry = flags & cell_flags::GEOMETRY_OBSERVED != 0;
            let surf = flags & cell_flags::SURFACE_OBSERVED != 0;
            MapCell {
                z_support_m: if geometry { z } else { garbage },
                z_upper_m: match span {
                    Some(s) if geometry => z + s,
                    _ => f32::NAN,
                },
                confidence: if surf { confidence } else { garbage.max(0.0) },
                surface: if surf { surface } else { surface % 2 },
                flags,
                reserved: 0,
            }
        })
}

fn cells(n: usize) -> impl Strategy<Value = Vec<MapCell>> {
    prop::collection::vec(cell(), n)
}

/// A geometry with a full-grid base layer and a full-grid target layer.
fn two_layers() -> impl Strategy<Value = (GridGeometry, Vec<MapCell>, Vec<MapCell>)> {
    geometry().prop_flat_map(|g| (Just(g), cells(g.len()), cells(g.len())))
}

// ---------------------------------------------------------------- helpers

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    i0: u32,
    j0: u32,
    w: u32,
    h: u32,
}

fn header(g: &GridGeometry, r: Rect, new_map: bool) -> MapIncrementHeader {
    MapIncrementHeader {
        schema_version: PROTOCOL_VERSION,
        flags: if new_map { increment_flags::NEW_MAP } else { 0 },
        seq: 1,
        map_id: 42,
        origin_x_m: g.origin_x_m,
        origin_y_m: g.origin_y_m,
        resolution_m: g.resolution_m,
        width: g.width,
        height: g.height,
        patch_i0: r.i0,
        patch_j0: r.j0,
        patch_w: r.w,
        patch_h: r.h,
        ..MapIncrementHeader::default()
    }
}

fn full(g: &GridGeometry) -> Rect {
    Rect {
        i0: 0,
        j0: 0,
        w: g.width,
        h: g.height,
    }
}

/// The cells of `r` out of a full-grid layer.
fn cut(g: &GridGeometry, layer: &[MapCell], r: Rect) -> Vec<MapCell> {
    let mut out = Vec::new();
    for j in r.j0..r.j0 + r.h {
        for i in r.i0..r.i0 + r.w {
            out.push(layer[(j * g.width + i) as usize]);
        }
    }
    out
}

fn new_map(g: &GridGeometry, base: &[MapCell]) -> TerrainMap {
    let mut map = TerrainMap::new(*g, 42, MapParams::default()).unwrap();
    map.apply(&header(g, full(g), true), base).unwrap();
    map
}

/// Guillotine partition of `r` driven by `choices`: split along x or y at a chosen
/// line, recursively, until the choices or the cells run out.
fn partition(r: Rect, choices: &mut impl Iterator<Item = u32>, out: &mut Vec<Rect>) {
    let Some(c) = choices.next() else {
        out.push(r);
        return;
    };
    let along_x = c % 2 == 0;
    let len = if along_x { r.w } else { r.h };
    if len < 2 || c % 7 == 6 {
        out.push(r);
        return;
    }
    let at = 1 + (c / 2) % (len - 1);
    let (a, b) = if along_x {
        (
            Rect { w: at, ..r },
            Rect {
                i0: r.i0 + at,
                w: r.w - at,
                ..r
            },
        )
    } else {
        (
            Rect { h: at, ..r },
            Rect {
                j0: r.j0 + at,
                h: r.h - at,
                ..r
            },
        )
    };
    partition(a, choices, out);
    partition(b, choices, out);
}

/// Layers as bit patterns, so NaNs compare equal to themselves.
fn state(map: &TerrainMap) -> Vec<(u32, u32, u32, u8, u8, bool)> {
    (0..map.geometry().len())
        .map(|k| {
            (
                map.z_support()[k].to_bits(),
                map.z_upper()[k].to_bits(),
                map.confidence()[k].to_bits(),
                map.surface()[k],
                map.flags()[k],
                map.obstruction()[k],
            )
        })
        .collect()
}

/// The docs/design.md §2 change rule between a stored cell and an incoming one, on the
/// values that matter: heights only when geometry is observed, surface and
/// confidence only when the surface is.
fn oracle_differs(old: &MapCell, new: &MapCell) -> bool {
    let value = |a: f32, b: f32| {
        if a.is_nan() || b.is_nan() {
            a.is_nan() != b.is_nan()
        } else {
            (a - b).abs() > TOL
        }
    };
    if old.flags != new.flags {
        return true;
    }
    let geometry = new.flags & cell_flags::GEOMETRY_OBSERVED != 0;
    let surface = new.flags & cell_flags::SURFACE_OBSERVED != 0;
    (geometry && (value(old.z_support_m, new.z_support_m) || value(old.z_upper_m, new.z_upper_m)))
        || (surface && (old.surface != new.surface || value(old.confidence, new.confidence)))
}

/// Brute-force obstruction rule (docs/design.md §2): source flag, or (observed
/// geometry and (span > 0.30 m or, for some observed 8-neighbour n, the support
/// step d = z_n − z_c exceeds 0.30 m and so does |d − p| for every known slope
/// prediction p: the step behind the cell, the step beyond n, their mean when both
/// are known, or — only when neither is observed — the parallel steps one cell to
/// either side)).
fn oracle_obstruction(map: &TerrainMap) -> Vec<bool> {
    let g = map.geometry();
    let (w, h) = (g.width as i64, g.height as i64);
    let z = |i: i64, j: i64| -> Option<f32> {
        if !(0..w).contains(&i) || !(0..h).contains(&j) {
            return None;
        }
        let c = map.cell((j * w + i) as usize);
        (c.flags & cell_flags::GEOMETRY_OBSERVED != 0).then_some(c.z_support_m)
    };
    let mut out = vec![false; g.len()];
    for j in 0..h {
        for i in 0..w {
            let c = map.cell((j * w + i) as usize);
            let mut obstruction = c.flags & cell_flags::OBSTRUCTION != 0;
            if !obstruction && z(i, j).is_some() {
                obstruction = !c.z_upper_m.is_nan() && c.z_upper_m - c.z_support_m > STEP_M;
                for dj in -1..=1i64 {
                    for di in -1..=1i64 {
                        let (Some(zc), Some(zn)) = (z(i, j), z(i + di, j + dj)) else {
                            continue;
                        };
                        if (di, dj) == (0, 0) {
                            continue;
                        }
                        let d = zn - zc;
                        let mut preds: Vec<f32> = Vec::new();
                        if let Some(zb) = z(i - di, j - dj) {
                            preds.push(zc - zb);
                        }
                        if let Some(zf) = z(i + 2 * di, j + 2 * dj) {
                            preds.push(zf - zn);
                        }
                        if let [b, f] = preds[..] {
                            preds.push(0.5 * (b + f));
                        }
                        if preds.is_empty() {
                            for (si, sj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                                if let (Some(a), Some(b)) =
                                    (z(i + si, j + sj), z(i + di + si, j + dj + sj))
                                {
                                    preds.push(b - a);
                                }
                            }
                        }
                        let step = d.abs() > STEP_M && preds.iter().all(|p| (d - p).abs() > STEP_M);
                        obstruction |= step;
                    }
                }
            }
            out[(j * w + i) as usize] = obstruction;
        }
    }
    out
}

// ---------------------------------------------------------------- properties

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Applying a patch split into disjoint rectangles, in any order, leaves the same
    /// layers (bitwise) and obstruction layer as applying it at once, and the union
    /// of the pieces' changed cells is the whole application's change set.
    #[test]
    fn split_application_equals_whole(
        (g, base, target) in two_layers(),
        corner in (0u32..9, 0u32..9, 1u32..10, 1u32..10),
        choices in prop::collection::vec(any::<u32>(), 0..12),
        order in any::<u64>(),
    ) {
        let i0 = corner.0 % g.width;
        let j0 = corner.1 % g.height;
        let region = Rect { i0, j0, w: 1 + (corner.2 - 1) % (g.width - i0), h: 1 + (corner.3 - 1) % (g.height - j0) };
        let mut whole = new_map(&g, &base);
        let whole_changes = whole.apply(&header(&g, region, false), &cut(&g, &target, region)).unwrap();

        let mut pieces = Vec::new();
        partition(region, &mut choices.into_iter(), &mut pieces);
        // Fisher–Yates driven by `order`.
        let mut s = order | 1;
        for k in (1..pieces.len()).rev() {
            s ^= s << 13; s ^= s >> 7; s ^= s << 17;
            pieces.swap(k, (s % (k as u64 + 1)) as usize);
        }
        let mut split = new_map(&g, &base);
        let mut union: Vec<u32> = Vec::new();
        for p in &pieces {
            let c = split.apply(&header(&g, *p, false), &cut(&g, &target, *p)).unwrap();
            prop_assert!(!c.reset);
            union.extend(c.cells);
        }
        union.sort_unstable();
        prop_assert_eq!(state(&split), state(&whole));
        prop_assert_eq!(union, whole_changes.cells);
        prop_assert_eq!(split.obstruction(), whole.obstruction());
    }

    /// The change set is exact: it lists exactly the cells whose stored state differs
    /// from the incoming cell by the flag / 1e-4 rule; those cells take the new
    /// values, every other cell keeps its old ones; the obstruction list is exactly
    /// the cells whose stamped state flipped.
    #[test]
    fn change_set_is_exact(
        (g, base, target) in two_layers(),
        corner in (0u32..9, 0u32..9, 1u32..10, 1u32..10),
    ) {
        let i0 = corner.0 % g.width;
        let j0 = corner.1 % g.height;
        let r = Rect { i0, j0, w: 1 + (corner.2 - 1) % (g.width - i0), h: 1 + (corner.3 - 1) % (g.height - j0) };
        let mut map = new_map(&g, &base);
        let before: Vec<MapCell> = (0..g.len()).map(|k| map.cell(k)).collect();
        let obstruction_before = map.obstruction().to_vec();
        let changes = map.apply(&header(&g, r, false), &cut(&g, &target, r)).unwrap();

        let mut expected = Vec::new();
        for k in 0..g.len() {
            let (i, j) = g.cell_of(k);
            let inside = (r.i0..r.i0 + r.w).contains(&i) && (r.j0..r.j0 + r.h).contains(&j);
            let after = map.cell(k);
            if inside && oracle_differs(&before[k], &target[k]) {
                expected.push(k as u32);
                // The stored state is the incoming cell with unobserved parts blanked.
                let t = &target[k];
                let geometry = t.flags & cell_flags::GEOMETRY_OBSERVED != 0;
                let surface = t.flags & cell_flags::SURFACE_OBSERVED != 0;
                prop_assert_eq!(after.flags, t.flags);
                prop_assert_eq!(after.z_support_m.to_bits(), if geometry { t.z_support_m } else { f32::NAN }.to_bits());
                prop_assert_eq!(after.z_upper_m.to_bits(), if geometry { t.z_upper_m } else { f32::NAN }.to_bits());
                prop_assert_eq!(after.surface, if surface { t.surface } else { 0 });
                prop_assert_eq!(after.confidence.to_bits(), if surface { t.confidence } else { 0.0 }.to_bits());
            } else {
                let b = &before[k];
                prop_assert_eq!(
                    (after.z_support_m.to_bits(), after.z_upper_m.to_bits(), after.confidence.to_bits(), after.surface, after.flags),
                    (b.z_support_m.to_bits(), b.z_upper_m.to_bits(), b.confidence.to_bits(), b.surface, b.flags)
                );
            }
        }
        prop_assert_eq!(&changes.cells, &expected);
        let flipped: Vec<u32> = (0..g.len())
            .filter(|&k| obstruction_before[k] != map.obstruction()[k])
            .map(|k| k as u32)
            .collect();
        prop_assert_eq!(&changes.obstruction, &flipped);
        prop_assert_eq!(changes.dirty().len(), {
            let mut u = expected.clone();
            u.extend(&flipped);
            u.sort_unstable();
            u.dedup();
            u.len()
        });
    }

    /// Stamping equals the brute-force 0.30 m rule after a new map and after every
    /// further (partial) increment.
    #[test]
    fn stamping_follows_the_step_rule(
        (g, base, _) in two_layers(),
        updates in prop::collection::vec((0u32..9, 0u32..9, 1u32..4, 1u32..4, cells(9)), 0..5),
    ) {
        let mut map = new_map(&g, &base);
        prop_assert_eq!(map.obstruction(), &oracle_obstruction(&map)[..]);
        for (i, j, w, h, pool) in updates {
            let i0 = i % g.width;
            let j0 = j % g.height;
            let r = Rect { i0, j0, w: w.min(g.width - i0), h: h.min(g.height - j0) };
            let patch: Vec<MapCell> = pool.into_iter().cycle().take((r.w * r.h) as usize).collect();
            let before = map.obstruction().to_vec();
            let changes = map.apply(&header(&g, r, false), &patch).unwrap();
            let oracle = oracle_obstruction(&map);
            prop_assert_eq!(map.obstruction(), &oracle[..]);
            let flipped: Vec<u32> = (0..g.len()).filter(|&k| before[k] != oracle[k]).map(|k| k as u32).collect();
            prop_assert_eq!(changes.obstruction, flipped);
        }
    }

    /// A plane z = a·x + b·y + c stored at the cell centres is reproduced anywhere in
    /// the bilinear domain (between the first and the last centres) up to f32 rounding.
    #[test]
    fn bilinear_sampling_reproduces_planes(
        origin in (-50.0f64..50.0, -50.0f64..50.0),
        res in prop::sample::select(vec![0.05f32, 0.2, 0.37, 1.0]),
        size in (2u32..=12, 2u32..=12),
        plane in (-2.0f64..2.0, -2.0f64..2.0, -100.0f64..100.0),
        points in prop::collection::vec((0.0f64..0.999, 0.0f64..0.999), 1..20),
    ) {
        let g = GridGeometry::new(origin.0, origin.1, res, size.0, size.1).unwrap();
        let (a, b, c) = plane;
        let z = |x: f64, y: f64| a * x + b * y + c;
        let mut layer = Vec::new();
        let mut scale = 1.0f64;
        for j in 0..g.height {
            for i in 0..g.width {
                let (x, y) = g.cell_center(i, j);
                scale = scale.max(z(x, y).abs());
                layer.push(MapCell {
                    z_support_m: z(x, y) as f32,
                    z_upper_m: f32::NAN,
                    confidence: 1.0,
                    surface: 1,
                    flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
                    reserved: 0,
                });
            }
        }
        let map = new_map(&g, &layer);
        let (x0, y0) = g.cell_center(0, 0);
        let (x1, y1) = g.cell_center(g.width - 1, g.height - 1);
        for (u, v) in points {
            let (x, y) = (x0 + u * (x1 - x0), y0 + v * (y1 - y0));
            match map.sample_support(x, y) {
                Sample::Observed(s) => {
                    let err = (f64::from(s) - z(x, y)).abs();
                    prop_assert!(err <= 1e-4 * scale, "({}, {}): {} vs {} (err {})", x, y, s, z(x, y), err);
                }
                other => prop_assert!(false, "({}, {}) in the domain sampled as {:?}", x, y, other),
            }
        }
        // The first centre itself is inside.
        prop_assert!(matches!(map.sample_support(x0, y0), Sample::Observed(_)));
    }

    /// Points outside the centres' rectangle are `Outside`; inside, a sample is
    /// `Unobserved` exactly when one of its four surrounding centres is.
    #[test]
    fn sampling_reports_outside_and_unobserved(
        g in geometry(),
        observed in prop::collection::vec(prop::bool::weighted(0.8), 81),
        inside in prop::collection::vec((0u32..8, 0u32..8, 0.001f64..0.999, 0.001f64..0.999), 1..20),
        outside in prop::collection::vec((0.01f64..30.0, -1.0f64..2.0, 0u8..4), 1..10),
    ) {
        let layer: Vec<MapCell> = (0..g.len())
            .map(|k| if observed[k] {
                MapCell { z_support_m: k as f32 * 0.01, z_upper_m: f32::NAN, confidence: 0.0, surface: 0, flags: cell_flags::GEOMETRY_OBSERVED, reserved: 0 }
            } else {
                MapCell::UNOBSERVED
            })
            .collect();
        let map = new_map(&g, &layer);
        let r = f64::from(g.resolution_m);
        let (x0, y0) = g.cell_center(0, 0);
        let (x1, y1) = g.cell_center(g.width - 1, g.height - 1);
        if g.width >= 2 && g.height >= 2 {
            for (i, j, tx, ty) in inside {
                let (i, j) = (i % (g.width - 1), j % (g.height - 1));
                let (x, y) = (x0 + (f64::from(i) + tx) * r, y0 + (f64::from(j) + ty) * r);
                let corners = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)];
                let all_seen = corners.iter().all(|&(ci, cj)| observed[g.index(ci, cj)]);
                let s = map.sample_support(x, y);
                if all_seen {
                    prop_assert!(matches!(s, Sample::Observed(_)), "({}, {}) {:?}", x, y, s);
                } else {
                    prop_assert_eq!(s, Sample::Unobserved);
                }
            }
        }
        for (d, t, side) in outside {
            // A point beyond one edge of the centres' rectangle, anywhere along it.
            let (x, y) = match side {
                0 => (x0 - d * r, y0 + t * (y1 - y0)),
                1 => (x1 + d * r, y0 + t * (y1 - y0)),
                2 => (x0 + t * (x1 - x0), y0 - d * r),
                _ => (x0 + t * (x1 - x0), y1 + d * r),
            };
            prop_assert_eq!(map.sample_support(x, y), Sample::Outside, "({}, {})", x, y);
        }
        prop_assert_eq!(map.sample_support(f64::NAN, y0), Sample::Outside);
    }
}

/// A valley of constant curvature (z = 0.04 x², 2 m cells: the step between cells
/// grows by 0.32 m per cell, more than the threshold) is never a step away from the
/// grid's edge (where only one side predicts): the mean of the steps behind and
/// beyond predicts it exactly. The same valley with a 0.8 m step at one cell
/// boundary still is, on both sides of it and at most one cell farther (a step counts by what no
/// smooth explanation takes away: the steeper side's slope explains 0.32 m of it,
/// so a 0.6 m step would not be one here — nor under the rule without the mean).
#[test]
fn a_curved_valley_is_not_a_step_but_a_step_in_it_is() {
    let g = GridGeometry::new(-17.0, 0.0, 2.0, 17, 5).unwrap();
    let valley = |step_m: f32| -> Vec<MapCell> {
        (0..g.len())
            .map(|k| {
                let (i, _) = g.cell_of(k);
                let (x, _) = g.cell_center(i, 0);
                let z = 0.04 * (x * x) as f32 + if i >= 9 { step_m } else { 0.0 };
                MapCell {
                    z_support_m: z,
                    z_upper_m: z,
                    confidence: 0.0,
                    surface: 0,
                    flags: cell_flags::GEOMETRY_OBSERVED,
                    reserved: 0,
                }
            })
            .collect()
    };
    // Columns stamped in the middle row, two cells from either end.
    let stamped = |map: &TerrainMap| -> Vec<u32> {
        (2..g.width - 2)
            .filter(|&i| map.obstruction()[g.index(i, 2)])
            .collect()
    };
    let smooth = new_map(&g, &valley(0.0));
    assert_eq!(stamped(&smooth), Vec::<u32>::new());
    assert_eq!(smooth.obstruction(), &oracle_obstruction(&smooth)[..]);
    let stepped = new_map(&g, &valley(0.8));
    let at = stamped(&stepped);
    assert!(
        at.contains(&8) && at.contains(&9) && at.iter().all(|i| (7..=10).contains(i)),
        "{at:?}"
    );
    assert_eq!(stepped.obstruction(), &oracle_obstruction(&stepped)[..]);
}
