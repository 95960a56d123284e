//! Plans on maps made from real survey tiles (issue 20, docs/design.md §12.2),
//! checked against the files' own evidence: along every route, least-squares
//! planes fitted to the tile's own ground returns (class 2, read here with the
//! `las` crate, not through the mapper) under the vehicle's footprint never exceed
//! the policy's attitude limits by more than [`ATTITUDE_TOLERANCE_DEG`]; no route
//! is `reached` over support that was not fitted. (The obstruction rule at 0.5, 1
//! and 2 m cells on the same tiles: `realdata_obstruction.rs`.)
//!
//! The files are not in the repository: the tests read the folder named by
//! `VCTP_REALDATA` and skip, saying so, when it is unset.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::collections::HashMap;
use std::path::Path;
use vctp_tests::{realdata, unique_prefix, ScratchDir};

/// How far a plane fitted to a file's ground returns under the footprint may exceed
/// the attitude limits (20° pitch, 15° roll), degrees: the sampling error of a plane
/// fitted to 6–40 airborne returns with ±0.05–0.15 m vertical noise over a 3.4 × 2.4 m
/// window, and the difference between that window and the planner's 29 support
/// samples.
const ATTITUDE_TOLERANCE_DEG: f64 = 3.0;
/// Margin around the 2.4 × 1.4 m body for the independent fit, m (sparse tiles
/// hold ≈ 2 returns in the body itself).
const FIT_MARGIN_M: f64 = 0.5;
/// Fewest ground returns for an independent fit.
const FIT_MIN_POINTS: usize = 6;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Ground returns (class 2) of a LAS/LAZ file, in metres (`scale` m per file unit).
struct Ground {
    pts: Vec<[f64; 3]>,
    cells: HashMap<(i64, i64), Vec<usize>>,
}

const BUCKET_M: f64 = 2.0;

impl Ground {
    fn read(path: &Path, scale: f64) -> Self {
        let mut r = las::Reader::from_path(path).unwrap();
        let mut data = las::PointDataBuilder::new().for_header(r.header()).build();
        let mut pts = Vec::new();
        while r.fill_points(1 << 16, &mut data).unwrap() > 0 {
            for p in data.points() {
                let p = p.unwrap();
                if u8::from(p.classification) == 2 {
                    pts.push([p.x * scale, p.y * scale, p.z * scale]);
                }
            }
        }
        Self::from_points(pts)
    }

    /// Points bucketed by `BUCKET_M` squares for [`Self::under`].
    fn from_points(pts: Vec<[f64; 3]>) -> Self {
        let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        for (k, p) in pts.iter().enumerate() {
            let key = (
                (p[0] / BUCKET_M).floor() as i64,
                (p[1] / BUCKET_M).floor() as i64,
            );
            cells.entry(key).or_default().push(k);
        }
        Self { pts, cells }
    }

    /// Ground returns inside the rectangle of half sizes (hl, hw) at (x, y, psi).
    fn under(&self, x: f64, y: f64, psi: f64, hl: f64, hw: f64) -> Vec<[f64; 3]> {
        let reach = hl.hypot(hw);
        let (c, s) = (psi.cos(), psi.sin());
        let mut out = Vec::new();
        let (i0, i1) = (
            ((x - reach) / BUCKET_M).floor() as i64,
            ((x + reach) / BUCKET_M).floor() as i64,
        );
        let (j0, j1) = (
            ((y - reach) / BUCKET_M).floor() as i64,
            ((y + reach) / BUCKET_M).floor() as i64,
        );
        for j in j0..=j1 {
            for i in i0..=i1 {
                for &k in self.cells.get(&(i, j)).map_or(&[][..], |v| v.as_slice()) {
                    let p = self.pts[k];
                    let (dx, dy) = (p[0] - x, p[1] - y);
                    let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
                    if u.abs() <= hl && v.abs() <= hw {
                        out.push([u, v, p[2]]);
                    }
                }
            }
        }
        out
    }
}

/// Pitch and roll (degrees) of the least-squares plane z = a·u + b·v + c through body-
/// frame points (u forward, v left), as the field defines them (design §4):
/// α = atan(a), β = atan(b / √(1 + a²)). `None` when the points do not span a plane.
fn attitude_deg(pts: &[[f64; 3]]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    let m = |f: &dyn Fn(&[f64; 3]) -> f64| pts.iter().map(f).sum::<f64>() / n;
    let (mu, mv, mz) = (m(&|p| p[0]), m(&|p| p[1]), m(&|p| p[2]));
    let cuu = m(&|p| (p[0] - mu).powi(2));
    let cvv = m(&|p| (p[1] - mv).powi(2));
    let cuv = m(&|p| (p[0] - mu) * (p[1] - mv));
    let cuz = m(&|p| (p[0] - mu) * (p[2] - mz));
    let cvz = m(&|p| (p[1] - mv) * (p[2] - mz));
    let det = cuu * cvv - cuv * cuv;
    if det < 0.01 * 0.01 {
        return None;
    }
    let a = (cuz * cvv - cvz * cuv) / det;
    let b = (cvz * cuu - cuz * cuv) / det;
    Some((
        a.atan().to_degrees(),
        (b / (1.0 + a * a).sqrt()).atan().to_degrees(),
    ))
}

/// The independent check of a planned route: (samples fitted, samples over the limits
/// plus tolerance, worst |pitch|, worst |roll|).
fn check_route(route: &[Value], ground: &Ground) -> (usize, usize, f64, f64) {
    let (hl, hw) = (1.2 + FIT_MARGIN_M, 0.7 + FIT_MARGIN_M);
    let (mut fitted, mut bad, mut wp, mut wr) = (0, 0, 0f64, 0f64);
    let mut last_s = f64::NEG_INFINITY;
    for s in route {
        let s_m = s["s_m"].as_f64().unwrap();
        if s_m - last_s < 1.0 {
            continue;
        }
        last_s = s_m;
        let (x, y, psi) = (
            s["x"].as_f64().unwrap(),
            s["y"].as_f64().unwrap(),
            s["psi_rad"].as_f64().unwrap(),
        );
        let pts = ground.under(x, y, psi, hl, hw);
        if pts.len() < FIT_MIN_POINTS {
            continue;
        }
        let Some((pitch, roll)) = attitude_deg(&pts) else {
            continue;
        };
        fitted += 1;
        wp = wp.max(pitch.abs());
        wr = wr.max(roll.abs());
        if pitch.abs() > 20.0 + ATTITUDE_TOLERANCE_DEG || roll.abs() > 15.0 + ATTITUDE_TOLERANCE_DEG
        {
            bad += 1;
        }
    }
    (fitted, bad, wp, wr)
}

/// Imports `tile` at `resolution` (a number or `auto`) and returns the report.
fn import(dir: &ScratchDir, tile: &Path, out: &str, extra: &[&str]) -> Value {
    let mut args = vec![
        "map",
        "from-las",
        tile.to_str().unwrap(),
        "--out",
        out,
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = dir.vctp(&args);
    assert!(
        o.status.success(),
        "{}: {}",
        tile.display(),
        text(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Plans from `start` to `goal` on `map`; retries once from the suggested start
/// when the start is inadmissible. Returns the plan JSON.
fn plan(dir: &ScratchDir, map: &str, start: [f64; 3], goal: [f64; 2], json: &str) -> Value {
    let mut start = start;
    for _ in 0..2 {
        let s = format!("{:.2},{:.2},{:.1}", start[0], start[1], start[2]);
        let g = format!("{:.2},{:.2}", goal[0], goal[1]);
        let o = dir.vctp(&[
            "plan",
            "--map",
            map,
            "--start",
            &s,
            "--goal",
            &g,
            "--time-budget-s",
            "60",
            "--json",
            json,
        ]);
        let code = o.status.code().unwrap_or(-1);
        assert!(
            (0..=4).contains(&code),
            "plan failed ({code}): {}",
            text(&o.stderr)
        );
        let j: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(json)).unwrap()).unwrap();
        if j["outcome"] == "start_inadmissible" {
            if let Some(p) = j["start_diagnosis"]["nearest_any_heading"].as_array() {
                start = [
                    p[0].as_f64().unwrap(),
                    p[1].as_f64().unwrap(),
                    p[2].as_f64().unwrap().to_degrees(),
                ];
                continue;
            }
        }
        return j;
    }
    panic!("no admissible start near the requested one on {map}");
}

/// A route planned between `start` and `goal` (heading towards the goal) on
/// `map`, and its independent check against `ground`.
struct Checked {
    outcome: String,
    length_m: f64,
    support_checked: f64,
    c_z: f64,
    fitted: usize,
    bad: usize,
    worst_pitch_deg: f64,
    worst_roll_deg: f64,
}

fn plan_and_check(
    dir: &ScratchDir,
    map: &str,
    start: [f64; 2],
    goal: [f64; 2],
    ground: &Ground,
) -> Checked {
    let psi = (goal[1] - start[1]).atan2(goal[0] - start[0]).to_degrees();
    let j = plan(dir, map, [start[0], start[1], psi], goal, "p.json");
    let samples = j["samples"].as_array().cloned().unwrap_or_default();
    let m = &j["metrics"];
    let (fitted, bad, worst_pitch_deg, worst_roll_deg) = check_route(&samples, ground);
    Checked {
        outcome: j["outcome"].as_str().unwrap().to_string(),
        length_m: m["length_m"].as_f64().unwrap_or(0.0),
        support_checked: m["support_checked"].as_f64().unwrap_or(0.0),
        c_z: m["c_z"].as_f64().unwrap_or(0.0),
        fitted,
        bad,
        worst_pitch_deg,
        worst_roll_deg,
    }
}

/// The grid of an import report: (x0, y0, width m, height m).
fn extent(r: &Value) -> (f64, f64, f64, f64) {
    let g = &r["map"]["geometry"];
    let res = g["resolution_m"].as_f64().unwrap();
    (
        g["origin_x_m"].as_f64().unwrap(),
        g["origin_y_m"].as_f64().unwrap(),
        g["width"].as_f64().unwrap() * res,
        g["height"].as_f64().unwrap() * res,
    )
}

/// The survey tiles with ground returns in metres: (file, query across the tile as
/// fractions of the grid (start x, y; goal x, y)).
const TILES: [(&str, [f64; 4], [&str; 2]); 2] = [
    // The mountain valley: from the low south-west lobe up across the valley.
    (
        "las/pdal_hexbin-crop.las",
        [0.08, 0.14, 0.76, 0.44],
        ["0.2", "1"],
    ),
    // The dense tile is a disc cut: from inside it on the south side to the north-east.
    (
        "las/pdal_ign_lidarhd_tile.laz",
        [0.6, 0.3, 0.9, 0.9],
        ["0.5", "1"],
    ),
];

#[test]
fn routes_on_real_tiles_respect_the_attitude_limits_of_the_files_own_ground() {
    let Some(root) = realdata() else { return };
    for (name, q, resolutions) in TILES {
        let tile = root.join(name);
        let ground = Ground::read(&tile, 1.0);
        for res in resolutions {
            let dir = ScratchDir::new(&unique_prefix("realdata_plan"));
            let r = import(&dir, &tile, "t.mcap", &["--resolution", res]);
            let (x0, y0, w, h) = extent(&r);
            let start = [x0 + q[0] * w, y0 + q[1] * h];
            let goal = [x0 + q[2] * w, y0 + q[3] * h];
            let Checked {
                outcome,
                length_m,
                support_checked: checked,
                c_z,
                fitted,
                bad,
                worst_pitch_deg: wp,
                worst_roll_deg: wr,
            } = plan_and_check(&dir, "t.mcap", start, goal, &ground);
            eprintln!(
                "{name} @ {res} m: {outcome}, L {length_m:.1} m, support checked {checked:.3}, C_Z {c_z:.3}; independent fits {fitted}, over the limits {bad}, worst pitch {wp:.1}°, roll {wr:.1}°",
            );
            if outcome == "reached" {
                assert!(
                    checked >= 0.9,
                    "{name} @ {res} m: reached with support fitted on {checked}"
                );
            }
            assert_eq!(bad, 0, "{name} @ {res} m: {bad} of {fitted} poses exceed the limits by more than {ATTITUDE_TOLERANCE_DEG}° on the file's own ground (worst pitch {wp:.1}°, roll {wr:.1}°)");
        }
    }
}

/// An ESRI ASCII grid, read here independently of the mapper: posts at the cell
/// centres of its raster (x = xllcorner + (c + ½)·cellsize, row 0 northmost).
struct AsciiDem {
    cols: usize,
    rows: usize,
    x0: f64,
    y0: f64,
    cell: f64,
    z: Vec<Option<f64>>,
}

impl AsciiDem {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).unwrap();
        let mut words = text.split_whitespace();
        let mut header = HashMap::new();
        for _ in 0..6 {
            let k = words.next().unwrap().to_ascii_lowercase();
            let v: f64 = words.next().unwrap().parse().unwrap();
            header.insert(k, v);
        }
        let nodata = header["nodata_value"];
        let z: Vec<Option<f64>> = words
            .map(|w| w.parse::<f64>().unwrap())
            .map(|v| (v != nodata).then_some(v))
            .collect();
        let (cols, rows) = (header["ncols"] as usize, header["nrows"] as usize);
        assert_eq!(z.len(), cols * rows, "{}", path.display());
        Self {
            cols,
            rows,
            x0: header["xllcorner"],
            y0: header["yllcorner"],
            cell: header["cellsize"],
            z,
        }
    }

    /// The post of column c, row r counted from the south.
    fn post(&self, c: usize, r: usize) -> Option<f64> {
        self.z[(self.rows - 1 - r) * self.cols + c]
    }

    /// The bilinear surface between the posts sampled every `step` m (where all
    /// four posts around a point exist), as ground points.
    fn surface(&self, step: f64) -> Ground {
        let mut pts = Vec::new();
        let (w, h) = (
            (self.cols - 1) as f64 * self.cell,
            (self.rows - 1) as f64 * self.cell,
        );
        let (nx, ny) = ((w / step) as usize, (h / step) as usize);
        for b in 0..=ny {
            for a in 0..=nx {
                let (u, v) = (a as f64 * step / self.cell, b as f64 * step / self.cell);
                let (c, r) = (
                    (u as usize).min(self.cols - 2),
                    (v as usize).min(self.rows - 2),
                );
                let (fu, fv) = (u - c as f64, v - r as f64);
                let (Some(z00), Some(z10), Some(z01), Some(z11)) = (
                    self.post(c, r),
                    self.post(c + 1, r),
                    self.post(c, r + 1),
                    self.post(c + 1, r + 1),
                ) else {
                    continue;
                };
                let z = z00 * (1.0 - fu) * (1.0 - fv)
                    + z10 * fu * (1.0 - fv)
                    + z01 * (1.0 - fu) * fv
                    + z11 * fu * fv;
                let x = self.x0 + 0.5 * self.cell + a as f64 * step;
                let y = self.y0 + 0.5 * self.cell + b as f64 * step;
                pts.push([x, y, z]);
            }
        }
        Ground::from_points(pts)
    }

    /// The existing post nearest the point at fractions (fx, fy) of the raster.
    fn post_near(&self, fx: f64, fy: f64) -> [f64; 2] {
        let (tc, tr) = (fx * self.cols as f64, fy * self.rows as f64);
        let mut best = (f64::INFINITY, [0.0, 0.0]);
        for r in 0..self.rows {
            for c in 0..self.cols {
                if self.post(c, r).is_none() {
                    continue;
                }
                let d = (c as f64 - tc).hypot(r as f64 - tr);
                if d < best.0 {
                    let x = self.x0 + (c as f64 + 0.5) * self.cell;
                    let y = self.y0 + (r as f64 + 0.5) * self.cell;
                    best = (d, [x, y]);
                }
            }
        }
        best.1
    }
}

#[test]
fn routes_on_real_dems_respect_the_attitude_limits_of_the_dem_s_own_posts() {
    let Some(root) = realdata() else { return };
    let mut reached = 0;
    for name in [
        "dem/landlab_sevilleta_DEM_10m.asc",
        "dem/landlab_west_bijou_gully_3m.asc",
    ] {
        let file = root.join(name);
        let dem = AsciiDem::read(&file);
        let ground = dem.surface(0.5);
        let dir = ScratchDir::new(&unique_prefix("realdata_dem_plan"));
        // No .prj beside these grids: metres, as their sources state.
        let o = dir.vctp(&[
            "map",
            "from-dem",
            file.to_str().unwrap(),
            "--units",
            "m",
            "--out",
            "d.mcap",
            "--json",
        ]);
        assert!(o.status.success(), "{name}: {}", text(&o.stderr));
        let r: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(r["resolution_m"], 1.0, "{name}: {r}");
        let (start, goal) = (dem.post_near(0.25, 0.3), dem.post_near(0.75, 0.7));
        let Checked {
            outcome,
            length_m,
            support_checked: checked,
            fitted,
            bad,
            worst_pitch_deg: wp,
            worst_roll_deg: wr,
            ..
        } = plan_and_check(&dir, "d.mcap", start, goal, &ground);
        eprintln!(
            "{name}: {outcome}, L {length_m:.1} m for {:.1} m straight, support checked {checked:.3}; \
             independent fits {fitted}, over the limits {bad}, worst pitch {wp:.1}°, roll {wr:.1}°",
            (goal[0] - start[0]).hypot(goal[1] - start[1]),
        );
        if outcome == "reached" {
            reached += 1;
            assert!(
                checked >= 0.9,
                "{name}: reached with support fitted on {checked}"
            );
            assert!(fitted >= 10, "{name}: only {fitted} independent fits");
        }
        assert_eq!(bad, 0, "{name}: {bad} of {fitted} poses exceed the limits by more than {ATTITUDE_TOLERANCE_DEG}° on the DEM's own posts (worst pitch {wp:.1}°, roll {wr:.1}°)");
    }
    // The geographic GeoTIFF (3 arc-seconds, projected to UTM 14N by the mapper):
    // a 1 km crop at the default 1 m, planned corner to corner.
    let dir = ScratchDir::new(&unique_prefix("realdata_dem_plan"));
    let tif = root.join("dem/pysheds_dem.tif");
    let o = dir.vctp(&[
        "map",
        "from-dem",
        tif.to_str().unwrap(),
        "--crop",
        "656000,3616000,1000,1000",
        "--out",
        "t.mcap",
    ]);
    assert!(o.status.success(), "pysheds_dem.tif: {}", text(&o.stderr));
    let j = plan(
        &dir,
        "t.mcap",
        [656_150.0, 3_616_150.0, 45.0],
        [656_850.0, 3_616_850.0],
        "p.json",
    );
    let m = &j["metrics"];
    eprintln!(
        "dem/pysheds_dem.tif (1 km crop): {}, L {:.1} m for 989.9 m straight, support checked {:.3}",
        j["outcome"],
        m["length_m"].as_f64().unwrap_or(0.0),
        m["support_checked"].as_f64().unwrap_or(0.0)
    );
    if j["outcome"] == "reached" {
        reached += 1;
        assert!(m["support_checked"].as_f64().unwrap() >= 0.9, "{j}");
    }
    assert!(
        reached >= 2,
        "routes across only {reached} of the 3 real DEMs"
    );
}
