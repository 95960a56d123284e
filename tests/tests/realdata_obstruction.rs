//! The obstruction rule on real ground at several cell sizes (issue 20 item 2,
//! docs/design.md §2): the survey tiles' ground returns only (ASPRS class 2, so
//! nothing on them is an object) imported at 0.5, 1 and 2 m; wherever the ground
//! slopes less than 15° over a 5 × 5-cell neighbourhood, almost no cell may be an
//! obstruction at any of the three sizes. Cells at a slope break (a bank's foot or
//! a ravine's floor, where the slope within two cells exceeds 15°) are counted and
//! printed, not judged: there a neighbour difference cannot tell a step from the
//! break at coarse cells, and the pose fit rejects such ground anyway.
//!
//! The files are not in the repository: the test reads the folder named by
//! `VCTP_REALDATA` and skips, saying so, when it is unset.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use terrain::{GridGeometry, MapParams, TerrainMap};
use vctp_tests::{realdata, unique_prefix, ScratchDir};

/// The largest share of gently sloping real ground that may be obstruction.
const MAX_GENTLE_SHARE: f64 = 0.015;
/// "Gently sloping": every cell within two slopes less than this, degrees.
const GENTLE_DEG: f64 = 15.0;
/// Only the ground class, as geometry.
const GROUND_ONLY: &str =
    "default = \"drop\"\n\n[[class]]\ncode = 2\nname = \"ground\"\nuse = \"geometry\"\n";

/// The map a recording describes.
fn map_of(path: &std::path::Path) -> TerrainMap {
    let rec = terrain::recording::read_recording(path).unwrap();
    let first = &rec.increments[0];
    let g = GridGeometry::of_increment(&first.header);
    let mut map = TerrainMap::new(g, first.header.map_id, MapParams::default()).unwrap();
    for inc in &rec.increments {
        map.apply(&inc.header, &inc.cells).unwrap();
    }
    map
}

/// Central-difference slope of each cell whose four axis neighbours are
/// observed, degrees (NaN elsewhere).
fn slopes_deg(map: &TerrainMap) -> Vec<f64> {
    let g = *map.geometry();
    let z = map.z_support();
    let r = f64::from(g.resolution_m);
    let mut out = vec![f64::NAN; g.len()];
    for j in 1..g.height.saturating_sub(1) {
        for i in 1..g.width.saturating_sub(1) {
            let k = g.index(i, j);
            let n = [
                g.index(i + 1, j),
                g.index(i - 1, j),
                g.index(i, j + 1),
                g.index(i, j - 1),
            ];
            if !map.geometry_observed(k) || !n.iter().all(|&c| map.geometry_observed(c)) {
                continue;
            }
            let gx = f64::from(z[n[0]] - z[n[1]]) / (2.0 * r);
            let gy = f64::from(z[n[2]] - z[n[3]]) / (2.0 * r);
            out[k] = gx.hypot(gy).atan().to_degrees();
        }
    }
    out
}

#[test]
fn gently_sloping_real_ground_is_not_an_obstruction_at_any_cell_size() {
    let Some(root) = realdata() else { return };
    let dir = ScratchDir::new(&unique_prefix("realdata_obstruction"));
    std::fs::write(dir.path().join("ground.toml"), GROUND_ONLY).unwrap();
    for tile in ["las/pdal_hexbin-crop.las", "las/pdal_ign_lidarhd_tile.laz"] {
        let path = root.join(tile);
        for res in ["0.5", "1", "2"] {
            let out = format!("g{res}.mcap");
            let o = dir.vctp(&[
                "map",
                "from-las",
                path.to_str().unwrap(),
                "--classes",
                "ground.toml",
                "--resolution",
                res,
                "--out",
                &out,
            ]);
            assert!(
                o.status.success(),
                "{tile} @ {res} m: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let map = map_of(&dir.path().join(&out));
            let g = *map.geometry();
            let slope = slopes_deg(&map);
            let (mut gentle, mut gentle_obs) = (0usize, 0usize);
            let (mut mid, mut mid_obs) = (0usize, 0usize);
            for j in 2..g.height.saturating_sub(2) {
                for i in 2..g.width.saturating_sub(2) {
                    let k = g.index(i, j);
                    if (10.0..15.0).contains(&slope[k]) {
                        mid += 1;
                        mid_obs += usize::from(map.obstruction()[k]);
                    }
                    let all_gentle = (j - 2..=j + 2)
                        .all(|y| (i - 2..=i + 2).all(|x| slope[g.index(x, y)] < GENTLE_DEG));
                    if all_gentle {
                        gentle += 1;
                        gentle_obs += usize::from(map.obstruction()[k]);
                    }
                }
            }
            let share = gentle_obs as f64 / gentle.max(1) as f64;
            println!(
                "{tile} @ {res} m: gently sloping cells {gentle}, obstruction {gentle_obs} \
                 ({:.2} %); all cells at 10–15°: {mid}, obstruction {mid_obs} ({:.1} %)",
                share * 100.0,
                100.0 * mid_obs as f64 / mid.max(1) as f64
            );
            assert!(
                share <= MAX_GENTLE_SHARE,
                "{tile} @ {res} m: {gentle_obs} of {gentle} gently sloping ground cells are \
                 obstructions"
            );
        }
    }
}
