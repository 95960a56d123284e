//! The paper's simulation scenario families: determinism, variety, clean application
//! and the geometric properties each family must exhibit (docs/design.md §2, Sec. III-E).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::codec::encode_increment;
use ipc_types::{cell_flags, increment_flags, PROTOCOL_VERSION};
use terrain::scenario::{self, generate, surface_ids as sid, Family, Scenario, ScenarioError};
use terrain::{MapParams, Sample, TerrainMap};

/// Body half length / half width plus d_safe (config/vehicle.toml), m.
const HALF_ENVELOPE_M: (f64, f64) = (1.2 + 1.0, 0.7 + 1.0);
/// Contact offsets (x forward, y left), m.
const CONTACT_M: (f64, f64) = (0.96, 0.60);

fn bytes(s: &Scenario) -> Vec<Vec<u8>> {
    s.increments
        .iter()
        .map(|inc| encode_increment(&inc.header, &inc.cells))
        .collect()
}

fn all() -> Vec<(Family, u32, Scenario)> {
    let mut v = Vec::new();
    for f in Family::ALL {
        for variant in 0..scenario::VARIANTS {
            v.push((f, variant, generate(f, variant).unwrap()));
        }
    }
    v
}

/// Applies every increment, asserting each applies cleanly.
fn build(s: &Scenario) -> TerrainMap {
    let mut map = TerrainMap::new(scenario::geometry(), 0, MapParams::default()).unwrap();
    for inc in &s.increments {
        map.apply(&inc.header, &inc.cells).unwrap_or_else(|e| {
            panic!(
                "{} v{} seq {}: {e}",
                s.info.family, s.info.variant, inc.header.seq
            )
        });
    }
    map
}

fn observed_height(map: &TerrainMap, x: f64, y: f64) -> f64 {
    match map.sample_support(x, y) {
        Sample::Observed(z) => f64::from(z),
        other => panic!("support at ({x}, {y}) is {other:?}"),
    }
}

/// (pitch, roll) in degrees of the four-contact support at a pose.
fn attitude_deg(map: &TerrainMap, x: f64, y: f64, psi_rad: f64) -> (f64, f64) {
    let (c, s) = (psi_rad.cos(), psi_rad.sin());
    let z = |bx: f64, by: f64| observed_height(map, x + c * bx - s * by, y + s * bx + c * by);
    let (a, b) = CONTACT_M;
    let (fl, fr, rl, rr) = (z(a, b), z(a, -b), z(-a, b), z(-a, -b));
    let pitch = ((fl + fr - rl - rr) / 2.0 / (2.0 * a)).atan().to_degrees();
    let roll = ((fl + rl - fr - rr) / 2.0 / (2.0 * b)).atan().to_degrees();
    (pitch, roll)
}

/// Cells whose centres lie in the body + d_safe rectangle of a pose.
fn envelope_cells(map: &TerrainMap, x: f64, y: f64, psi_rad: f64) -> Vec<usize> {
    let g = map.geometry();
    let (c, s) = (psi_rad.cos(), psi_rad.sin());
    let mut out = Vec::new();
    for j in 0..g.height {
        for i in 0..g.width {
            let (cx, cy) = g.cell_center(i, j);
            let (dx, dy) = (cx - x, cy - y);
            let (bx, by) = (c * dx + s * dy, -s * dx + c * dy);
            if bx.abs() <= HALF_ENVELOPE_M.0 && by.abs() <= HALF_ENVELOPE_M.1 {
                out.push(g.index(i, j));
            }
        }
    }
    out
}

fn assert_clear(map: &TerrainMap, cells: &[usize], what: &str) {
    assert!(!cells.is_empty(), "{what}: no cells");
    for &k in cells {
        assert!(
            map.geometry_observed(k) && map.surface_observed(k),
            "{what}: cell {k} unobserved"
        );
        assert!(!map.obstruction()[k], "{what}: cell {k} is an obstruction");
    }
}

/// Envelope of the start pose and of the goal at every grid heading, fully inside the
/// grid with 0.5 m to spare.
fn assert_endpoints_clear(map: &TerrainMap, s: &Scenario) {
    let what = format!("{} v{}", s.info.family, s.info.variant);
    let (w, h) = map.geometry().extent_m();
    let reach = HALF_ENVELOPE_M.0.hypot(HALF_ENVELOPE_M.1) + 0.5;
    for (x, y) in [
        (s.info.start_x_m, s.info.start_y_m),
        (s.info.goal_x_m, s.info.goal_y_m),
    ] {
        assert!(
            x - reach >= 0.0 && x + reach <= w && y - reach >= 0.0 && y + reach <= h,
            "{what}: ({x}, {y}) near the edge"
        );
    }
    let psi = s.info.start_psi_deg.to_radians();
    assert_clear(
        map,
        &envelope_cells(map, s.info.start_x_m, s.info.start_y_m, psi),
        &format!("{what} start"),
    );
    for k in 0..8 {
        let psi = f64::from(k) * std::f64::consts::FRAC_PI_4;
        assert_clear(
            map,
            &envelope_cells(map, s.info.goal_x_m, s.info.goal_y_m, psi),
            &format!("{what} goal"),
        );
    }
}

/// Cells of the straight start–goal segment, sampled every 5 cm.
fn line_cells(map: &TerrainMap, s: &Scenario) -> Vec<usize> {
    let (x0, y0, x1, y1) = (
        s.info.start_x_m,
        s.info.start_y_m,
        s.info.goal_x_m,
        s.info.goal_y_m,
    );
    let n = ((x1 - x0).hypot(y1 - y0) / 0.05).ceil() as usize;
    let g = map.geometry();
    let mut v: Vec<usize> = (0..=n)
        .filter_map(|k| {
            let t = k as f64 / n as f64;
            g.cell_at(x0 + t * (x1 - x0), y0 + t * (y1 - y0))
                .map(|(i, j)| g.index(i, j))
        })
        .collect();
    v.dedup();
    v
}

fn cell_y(map: &TerrainMap, k: usize) -> f64 {
    let (i, j) = map.geometry().cell_of(k);
    map.geometry().cell_center(i, j).1
}

#[test]
fn names_round_trip_and_errors_are_typed() {
    for f in Family::ALL {
        assert_eq!(f.to_string().parse::<Family>().unwrap(), f);
    }
    assert_eq!(
        "hidden-object".parse::<Family>().unwrap(),
        Family::HiddenObject
    );
    assert!(
        matches!("hillside".parse::<Family>(), Err(ScenarioError::UnknownFamily(n)) if n == "hillside")
    );
    assert_eq!(
        generate(Family::CrossSlope, 8).unwrap_err(),
        ScenarioError::VariantOutOfRange { variant: 8 }
    );
    assert!(generate(Family::CrossSlope, 7).is_ok());
}

#[test]
fn generation_is_deterministic() {
    for f in Family::ALL {
        for variant in 0..scenario::VARIANTS {
            let (a, b) = (generate(f, variant).unwrap(), generate(f, variant).unwrap());
            assert_eq!(a.info, b.info);
            assert_eq!(bytes(&a), bytes(&b), "{f} v{variant}");
        }
    }
}

#[test]
fn variants_differ() {
    for f in Family::ALL {
        let maps: Vec<Vec<Vec<u8>>> = (0..scenario::VARIANTS)
            .map(|v| {
                // Compare the map content only (map IDs differ by construction).
                let mut s = generate(f, v).unwrap();
                for inc in &mut s.increments {
                    inc.header.map_id = 0;
                }
                bytes(&s)
            })
            .collect();
        for a in 0..maps.len() {
            for b in a + 1..maps.len() {
                assert_ne!(maps[a], maps[b], "{f}: variants {a} and {b} are identical");
            }
        }
    }
}

#[test]
fn headers_follow_the_contract() {
    let g = scenario::geometry();
    assert_eq!((g.width, g.height, g.resolution_m), (200, 120, 0.20));
    let mut ids = std::collections::HashSet::new();
    for (f, variant, s) in all() {
        assert_eq!(s.info.family, f.name());
        assert_eq!(s.info.variant, variant);
        let first = &s.increments[0].header;
        assert!(ids.insert(first.map_id), "{f} v{variant}: map_id reused");
        for (k, inc) in s.increments.iter().enumerate() {
            let h = &inc.header;
            assert_eq!(h.schema_version, PROTOCOL_VERSION);
            assert_eq!(h.seq, k as u64 + 1);
            assert_eq!(h.map_id, first.map_id);
            assert_eq!(h.flags & increment_flags::NEW_MAP != 0, k == 0);
            assert_eq!(
                (
                    h.origin_x_m,
                    h.origin_y_m,
                    h.resolution_m,
                    h.width,
                    h.height
                ),
                (0.0, 0.0, 0.20, 200, 120)
            );
            assert_eq!(h.sent_ns, 0);
            assert_eq!(inc.cells.len(), h.patch_w as usize * h.patch_h as usize);
            if k > 0 {
                assert!(h.stamp_ns > s.increments[k - 1].header.stamp_ns);
            }
        }
    }
}

#[test]
fn start_and_goal_lie_on_clear_observed_ground() {
    for (_, _, s) in all() {
        let map = build(&s);
        assert_endpoints_clear(&map, &s);
    }
}

#[test]
fn simulated_maps_are_fully_observed_and_unobstructed() {
    for (f, variant, s) in all()
        .into_iter()
        .filter(|(f, _, _)| *f != Family::HiddenObject)
    {
        let map = build(&s);
        for k in 0..map.geometry().len() {
            assert!(
                map.geometry_observed(k) && map.surface_observed(k),
                "{f} v{variant}: cell {k}"
            );
            assert_eq!(map.confidence()[k], 1.0);
            assert!(
                !map.obstruction()[k],
                "{f} v{variant}: obstruction at cell {k}"
            );
            assert_eq!(
                map.flags()[k] & (cell_flags::OBSTRUCTION | cell_flags::INFERRED),
                0
            );
        }
    }
}

/// The wheel contacts of a pose, (x, y) in map metres.
fn contacts(x: f64, y: f64, psi_rad: f64) -> [(f64, f64); 4] {
    let (c, s) = (psi_rad.cos(), psi_rad.sin());
    let (a, b) = CONTACT_M;
    [(a, b), (a, -b), (-a, b), (-a, -b)].map(|(bx, by)| (x + c * bx - s * by, y + s * bx + c * by))
}

fn surface_at(map: &TerrainMap, (x, y): (f64, f64)) -> u8 {
    let g = map.geometry();
    let (i, j) = g.cell_at(x, y).unwrap();
    map.surface()[g.index(i, j)]
}

#[test]
fn surface_avoidance_has_a_short_snow_strip_that_crosses_the_line_in_half_the_variants() {
    let mut crossing = 0;
    for variant in 0..scenario::VARIANTS {
        let s = generate(Family::SurfaceAvoidance, variant).unwrap();
        let map = build(&s);
        assert!(
            map.surface()
                .iter()
                .all(|&id| id == sid::SNOW || id == sid::DIRT),
            "v{variant}: only dirt and snow"
        );
        assert!(
            map.z_support().iter().all(|&z| z == 0.0),
            "v{variant}: not flat"
        );
        let strip: Vec<usize> = (0..map.geometry().len())
            .filter(|&k| map.surface()[k] == sid::SNOW)
            .collect();
        let (lo, hi) = strip.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &k| {
            let y = cell_y(&map, k);
            (lo.min(y), hi.max(y))
        });
        assert!(lo < 0.2 || hi > 23.8, "v{variant}: strip reaches no edge");
        let from_bottom = lo < 0.2;
        // Signed distance of the strip's end past the line (negative: short of it).
        let past = if from_bottom {
            hi + 0.1 - 12.0
        } else {
            12.0 - (lo - 0.1)
        };
        // The bypass beyond the end is open dirt at least 10 m wide.
        let bypass = if from_bottom {
            24.0 - (hi + 0.1)
        } else {
            lo - 0.1
        };
        assert!(bypass >= 10.0, "v{variant}: bypass only {bypass} m");
        let on_line = line_cells(&map, &s)
            .into_iter()
            .filter(|&k| map.surface()[k] == sid::SNOW)
            .count();
        // Straight along the line, where do the four contacts stand?
        let snow_contacts = |x: f64| {
            contacts(x, 12.0, 0.0)
                .into_iter()
                .filter(|&p| surface_at(&map, p) == sid::SNOW)
                .count()
        };
        let xs: Vec<f64> = (0..=600).map(|k| 5.0 + 0.05 * f64::from(k)).collect();
        if variant % 2 == 0 {
            crossing += 1;
            assert!(
                (0.7..=1.2).contains(&past),
                "v{variant}: strip ends {past} m past the line"
            );
            // 3.5–5 m of strip along the line: 17–25 cells.
            assert!(
                (17..=26).contains(&on_line),
                "v{variant}: {on_line} strip cells on the line"
            );
            // Both wheel pairs of the straight route cross the snow.
            assert!(xs.iter().any(|&x| snow_contacts(x) == 4), "v{variant}");
            // The smallest lattice detour (a 2.0 m shift) clears it with every contact.
            let shifted = 12.0 + if from_bottom { 2.0 } else { -2.0 };
            assert!(
                xs.iter().all(|&x| contacts(x, shifted, 0.0)
                    .into_iter()
                    .all(|p| surface_at(&map, p) == sid::DIRT)),
                "v{variant}: a 2 m shift does not clear the strip"
            );
        } else {
            assert!(
                (-3.1..=-1.4).contains(&past),
                "v{variant}: strip stops {} m short of the line",
                -past
            );
            assert_eq!(on_line, 0, "v{variant}: strip on the line");
            // The body (2.4 × 1.4 m) of the straight route, with 0.5 m to spare
            // laterally, stays on dirt.
            for &x in xs.iter().step_by(10) {
                for bx in [-1.2, 0.0, 1.2] {
                    for by in [-1.2, -0.7, 0.0, 0.7, 1.2] {
                        let p = (x + bx, 12.0 + by);
                        assert_eq!(surface_at(&map, p), sid::DIRT, "v{variant} at {p:?}");
                    }
                }
            }
        }
    }
    assert_eq!(crossing, 4);
}

#[test]
fn cross_slope_is_a_uniform_side_slope_with_no_flat_way_around() {
    for variant in 0..scenario::VARIANTS {
        let s = generate(Family::CrossSlope, variant).unwrap();
        let map = build(&s);
        let (_, theta) = attitude_deg(&map, 20.0, 12.0, 0.0);
        let theta = theta.abs();
        assert!((11.4..=12.6).contains(&theta), "v{variant}: θ {theta}");
        // Along the direct line: pure roll θ, no pitch.
        let mut x = s.info.start_x_m;
        while x <= s.info.goal_x_m {
            let (pitch, roll) = attitude_deg(&map, x, s.info.start_y_m, 0.0);
            assert!(pitch.abs() < 0.01, "v{variant}: pitch {pitch} at x {x}");
            assert!((roll.abs() - theta).abs() < 0.01, "v{variant}: roll {roll}");
            x += 0.5;
        }
        // Up or down the slope: pitch θ, no roll; obliquely (45°) both ≈ 8.5°, so the
        // binding roll/15° term falls below the line's.
        for psi in [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
            let (pitch, roll) = attitude_deg(&map, 20.0, 12.0, psi);
            assert!((pitch.abs() - theta).abs() < 0.01 && roll.abs() < 0.01);
        }
        let (p45, r45) = attitude_deg(&map, 20.0, 12.0, std::f64::consts::FRAC_PI_4);
        assert!(
            (p45.abs() / 20.0).max(r45.abs() / 15.0) < 0.75 * theta / 15.0,
            "v{variant}: 45° gives pitch {p45}, roll {r45}"
        );
        // No flat way around: every row the vehicle can use has the same side slope.
        for j in (15..105).step_by(5) {
            let y = map.geometry().cell_center(0, j).1;
            for x in [3.0, 12.0, 20.0, 28.0, 37.0] {
                let roll = attitude_deg(&map, x, y, 0.0).1.abs();
                assert!(
                    (roll - theta).abs() < 0.01,
                    "v{variant}: roll {roll} at ({x}, {y})"
                );
            }
        }
    }
}

/// The y of the two-track's top run (its centreline), from the strip cells of the
/// column at x = 20.1 m.
fn top_run_y(map: &TerrainMap) -> f64 {
    let g = map.geometry();
    let i = g.cell_at(20.1, 12.0).unwrap().0;
    let ys: Vec<f64> = (0..g.height)
        .filter(|&j| map.surface()[g.index(i, j)] == sid::COMPACTED)
        .map(|j| g.cell_center(i, j).1)
        .collect();
    assert_eq!(ys.len(), 6, "two strips of three cells at x = 20.1: {ys:?}");
    ys.iter().sum::<f64>() / ys.len() as f64
}

#[test]
fn contact_placement_two_track_runs_along_heading_bins_with_a_road_beyond() {
    for variant in 0..scenario::VARIANTS {
        let s = generate(Family::ContactPlacement, variant).unwrap();
        let map = build(&s);
        let g = *map.geometry();
        assert!(map
            .surface()
            .iter()
            .all(|&id| [sid::GRAVEL, sid::PAVEMENT, sid::COMPACTED].contains(&id)));
        assert!(map.z_support().iter().all(|&z| z == 0.0));
        let top = top_run_y(&map);
        let side = (top - 12.0).signum();
        let row = 12.0 + 0.1 * side;
        let bulge = (top - row).abs();
        let steps = (bulge - 2.0) / 0.2;
        assert!(
            (steps - steps.round()).abs() < 1e-3 && (3.0..=10.0).contains(&steps.round()),
            "v{variant}: bulge {bulge}"
        );
        // On every run, the contacts placed at the run's heading bin stand on the strips,
        // and the body centre between them on gravel.
        let on_strips = |x: f64, y: f64, psi: f64| {
            contacts(x, y, psi)
                .into_iter()
                .all(|p| surface_at(&map, p) == sid::COMPACTED)
        };
        let (x1, x4) = (6.5, 33.5);
        // At the start the front wheels stand on the strips (the track begins at x = 5 m).
        for p in &contacts(5.1, row, 0.0)[..2] {
            assert_eq!(surface_at(&map, *p), sid::COMPACTED, "v{variant}: start");
        }
        let t = 3.0 * (std::f64::consts::FRAC_PI_8).tan();
        let mut x = x1 + bulge + t + 0.96;
        while x <= x4 - bulge - t - 0.96 {
            assert!(on_strips(x, top, 0.0), "v{variant}: top run at {x}");
            assert_eq!(surface_at(&map, (x, top)), sid::GRAVEL);
            x += 0.1;
        }
        // The diagonal runs at ±45°: up from V1, down to V4.
        let diag = bulge * std::f64::consts::SQRT_2 - 2.0 * t;
        if diag > 2.0 * 0.96 {
            let mid = bulge * 0.5;
            let up = std::f64::consts::FRAC_PI_4 * side;
            assert!(on_strips(x1 + mid, row + side * mid, up), "v{variant}");
            assert!(on_strips(x4 - mid, row + side * mid, -up), "v{variant}");
        }
        // The straight Baseline line: mostly gravel (strips only near the ends).
        let line = line_cells(&map, &s);
        let strip_share = line
            .iter()
            .filter(|&&k| map.surface()[k] != sid::GRAVEL)
            .count() as f64
            / line.len() as f64;
        assert!(strip_share < 0.08, "v{variant}: {strip_share}");
        // The road: 4 m of pavement on the other side, 4–5 m from the line, full length.
        for x in [1.0, 20.0, 39.0] {
            let i = g.cell_at(x, 12.0).unwrap().0;
            let paved: Vec<f64> = (0..g.height)
                .filter(|&j| map.surface()[g.index(i, j)] == sid::PAVEMENT)
                .map(|j| (g.cell_center(i, j).1 - 12.0) * -side)
                .collect();
            assert_eq!(paved.len(), 20, "v{variant}: road at x {x}");
            let near = paved.iter().copied().fold(f64::MAX, f64::min);
            assert!((3.9..=5.1).contains(&near), "v{variant}: road edge {near}");
        }
    }
}

#[test]
fn joint_bank_has_flat_grass_between_banked_shoulders() {
    for variant in 0..scenario::VARIANTS {
        let s = generate(Family::JointBank, variant).unwrap();
        let map = build(&s);
        let g = *map.geometry();
        let (x, y) = (s.info.start_x_m, s.info.start_y_m);
        let centre = g.cell_at(x, y).map(|(i, j)| g.index(i, j)).unwrap();
        assert_eq!(map.surface()[centre], sid::GRASS);
        let (pitch, roll) = attitude_deg(&map, x, y, 0.0);
        assert!(
            pitch.abs() < 0.1 && roll.abs() < 0.1,
            "v{variant}: start not level"
        );
        // On each shoulder's middle the roll is the bank angle, 4–9°, on pavement.
        for dir in [1.0, -1.0] {
            let mid = (1..60)
                .map(|k| y + dir * 0.2 * f64::from(k))
                .filter(|&yy| {
                    let k = g.cell_at(20.0, yy).map(|(i, j)| g.index(i, j)).unwrap();
                    map.surface()[k] == sid::PAVEMENT
                })
                .collect::<Vec<_>>();
            assert!(
                mid.len() >= 14,
                "v{variant}: shoulder only {} cells",
                mid.len()
            );
            let yy = mid[mid.len() / 2];
            let (_, roll) = attitude_deg(&map, 20.0, yy, 0.0);
            assert!(
                (3.9..=9.1).contains(&roll.abs()),
                "v{variant}: bank roll {roll}"
            );
        }
    }
}

#[test]
fn hidden_object_reveals_in_prefixes_then_blocks_the_line() {
    for variant in 0..scenario::VARIANTS {
        let s = generate(Family::HiddenObject, variant).unwrap();
        let n = s.increments.len();
        assert!((10..=22).contains(&n), "v{variant}: {n} increments");
        let mut map = TerrainMap::new(scenario::geometry(), 0, MapParams::default()).unwrap();
        let observed = |m: &TerrainMap| {
            (0..m.geometry().len())
                .filter(|&k| m.geometry_observed(k))
                .count()
        };
        let mut last = 0;
        for (k, inc) in s.increments[..n - 1].iter().enumerate() {
            let changes = map.apply(&inc.header, &inc.cells).unwrap();
            assert!(changes.obstruction.is_empty());
            let now = observed(&map);
            assert!(
                now > last,
                "v{variant}: increment {} reveals nothing",
                k + 1
            );
            if k == 0 {
                assert!(
                    now < map.geometry().len() / 2,
                    "v{variant}: first increment reveals too much"
                );
                let psi = s.info.start_psi_deg.to_radians();
                assert_clear(
                    &map,
                    &envelope_cells(&map, s.info.start_x_m, s.info.start_y_m, psi),
                    "start after increment 1",
                );
                // Unrevealed cells are stored unobserved.
                let unseen = (0..map.geometry().len())
                    .find(|&c| !map.geometry_observed(c))
                    .unwrap();
                assert_eq!(map.flags()[unseen], 0);
                assert!(map.z_support()[unseen].is_nan());
            }
            last = now;
        }
        assert_eq!(
            last,
            map.geometry().len(),
            "v{variant}: map not fully observed before the reveal"
        );
        assert!(map.obstruction().iter().all(|&o| !o));
        let line = line_cells(&map, &s);
        assert!(line.iter().all(|&k| !map.obstruction()[k]));
        let reveal = &s.increments[n - 1];
        let changes = map.apply(&reveal.header, &reveal.cells).unwrap();
        let flipped: Vec<usize> = line
            .iter()
            .copied()
            .filter(|&k| map.obstruction()[k])
            .collect();
        assert!(
            flipped.len() >= 9,
            "v{variant}: only {} line cells blocked",
            flipped.len()
        );
        for k in &flipped {
            assert!(changes.obstruction.contains(&(*k as u32)));
        }
        // The block is vehicle-sized (2 × 4 m ≈ 200 cells) and leaves detours on both sides.
        let blocked: Vec<usize> = (0..map.geometry().len())
            .filter(|&k| map.obstruction()[k])
            .collect();
        assert!(
            (180..=230).contains(&blocked.len()),
            "v{variant}: {} blocked cells",
            blocked.len()
        );
        assert!(blocked
            .iter()
            .all(|&k| (cell_y(&map, k) - 12.0).abs() < 2.7));
        assert_endpoints_clear(&map, &s);
    }
}

#[test]
fn scenarios_round_trip_through_mcap() {
    use terrain::recording::{decode_recording, encode_recording, Recording};
    for f in Family::ALL {
        let s = generate(f, 5).unwrap();
        let rec = Recording {
            increments: s.increments.clone(),
            scenario: Some(s.info.clone()),
        };
        let back = decode_recording(&encode_recording(&rec).unwrap()).unwrap();
        assert_eq!(back.scenario.as_ref(), Some(&s.info), "{f}");
        let back = Scenario {
            info: s.info.clone(),
            increments: back.increments,
        };
        assert_eq!(bytes(&back), bytes(&s), "{f}");
    }
}
