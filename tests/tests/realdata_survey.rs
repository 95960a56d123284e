//! Real survey files through the `vctp` binary (docs/design.md §12): every LAS/LAZ
//! file of `$VCTP_REALDATA/las` with `vctp map from-las` and every DEM of
//! `$VCTP_REALDATA/dem` with `vctp map from-dem`, then `vctp map info` on each
//! output; units must come out metric and extents plausible. The files are not
//! in the repository: without `VCTP_REALDATA` the test prints why and passes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use vctp_tests::{realdata, unique_prefix, ScratchDir};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.extension().is_none_or(|e| e != "prj"))
        .collect();
    v.sort();
    v
}

/// Runs `vctp` with `args`; on success parses the JSON report.
fn run_json(dir: &ScratchDir, args: &[&str]) -> Result<Value, String> {
    let out = dir.vctp(args);
    let err = text(&out.stderr);
    assert!(!err.contains("panicked"), "vctp {args:?}: {err}");
    if out.status.success() {
        Ok(serde_json::from_slice(&out.stdout)
            .unwrap_or_else(|e| panic!("vctp {args:?}: {e}: {}", text(&out.stdout))))
    } else {
        assert!(
            out.status.code().is_some(),
            "vctp {args:?} was killed: {err}"
        );
        Err(err)
    }
}

/// `vctp map info --json` of a written recording agrees with the import's report.
fn check_info(dir: &ScratchDir, out: &str, report: &Value) {
    let info = run_json(dir, &["map", "info", out, "--json"])
        .unwrap_or_else(|e| panic!("map info {out}: {e}"));
    assert_eq!(info["geometry"], report["map"]["geometry"], "{out}");
    assert_eq!(
        info["geometry_observed_cells"], report["map"]["geometry_observed_cells"],
        "{out}"
    );
    assert_eq!(info["increments"], 1, "{out}");
}

fn extent_m(r: &Value) -> (f64, f64) {
    let g = &r["map"]["geometry"];
    let res = g["resolution_m"].as_f64().unwrap();
    (
        g["width"].as_f64().unwrap() * res,
        g["height"].as_f64().unwrap() * res,
    )
}

/// Plans across the middle of the map (from 30 % to 70 % of its extent) and checks
/// that a `reached` route had its attitude checked (support fitted on ≥ 90 % of
/// it): whatever the outcome, never a blind reach.
fn no_blind_reach(dir: &ScratchDir, name: &str, map: &str, report: &Value) {
    let g = &report["map"]["geometry"];
    let (x0, y0) = (
        g["origin_x_m"].as_f64().unwrap(),
        g["origin_y_m"].as_f64().unwrap(),
    );
    let (w, h) = extent_m(report);
    let (s, t) = ((x0 + 0.3 * w, y0 + 0.3 * h), (x0 + 0.7 * w, y0 + 0.7 * h));
    let psi = (t.1 - s.1).atan2(t.0 - s.0).to_degrees();
    let json = format!("{map}.plan.json");
    let o = dir.vctp(&[
        "plan",
        "--map",
        map,
        "--start",
        &format!("{:.2},{:.2},{psi:.1}", s.0, s.1),
        "--goal",
        &format!("{:.2},{:.2}", t.0, t.1),
        "--time-budget-s",
        "30",
        "--json",
        &json,
    ]);
    let code = o.status.code();
    assert!(
        matches!(code, Some(0..=4)),
        "{name}: plan exit {code:?}: {}",
        text(&o.stderr)
    );
    let j: Value = serde_json::from_slice(&std::fs::read(dir.path().join(&json)).unwrap()).unwrap();
    let checked = j["metrics"]["support_checked"].as_f64().unwrap_or(0.0);
    println!(
        "{name}: plan across the middle: {}, support checked {checked:.3}",
        j["outcome"]
    );
    if j["outcome"] == "reached" {
        assert!(
            checked >= 0.9,
            "{name}: reached with support fitted on {checked}"
        );
    }
}

#[test]
fn every_real_las_file_maps_in_metres() {
    let Some(root) = realdata() else { return };
    let dir = ScratchDir::new(&unique_prefix("realdata_las"));
    let las = files(&root.join("las"));
    assert!(
        !las.is_empty(),
        "no files in {}",
        root.join("las").display()
    );
    for (k, file) in las.iter().enumerate() {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let out = format!("las{k}.mcap");
        let path = file.to_str().unwrap();
        // A coarse grid for the large tiles keeps every file under the cell limit.
        let base = [
            "map",
            "from-las",
            path,
            "--out",
            &out,
            "--json",
            "--resolution",
            "0.5",
        ];
        let result = run_json(&dir, &base);
        let report = match result {
            Ok(r) => r,
            Err(e) if e.contains("height above ground") => {
                // A height-normalised tile (lidR's MixedConifer): refused with the
                // reason, mapped with --allow-normalised.
                assert!(e.contains("--allow-normalised") && e.contains(&name), "{e}");
                let mut args = base.to_vec();
                args.push("--allow-normalised");
                let r = run_json(&dir, &args).unwrap_or_else(|e| panic!("{name}: {e}"));
                let z_max = r["z_max_m"].as_f64().unwrap();
                assert!(z_max < 100.0, "{name}: normalised heights up to {z_max} m");
                assert!(!r["notes"].as_array().unwrap().is_empty(), "{name}");
                r
            }
            Err(e) => panic!("{name}: {e}"),
        };
        let units = report["units_horizontal"].as_str().unwrap().to_string();
        let (w, h) = extent_m(&report);
        let ext = &report["points_extent_m"];
        let (pw, ph) = (
            ext[2].as_f64().unwrap() - ext[0].as_f64().unwrap(),
            ext[3].as_f64().unwrap() - ext[1].as_f64().unwrap(),
        );
        println!(
            "{name}: units {units} ({}), grid {w:.1} × {h:.1} m, points {pw:.1} × {ph:.1} m, \
             {} of {} cells observed",
            report["units_source"],
            report["map"]["geometry_observed_cells"],
            report["map"]["total_cells"]
        );
        // A survey tile is tens to thousands of metres across: not degrees (< 1),
        // not a feet-as-metres blow-up of a metre tile.
        assert!(
            (10.0..5_000.0).contains(&w) && (10.0..5_000.0).contains(&h),
            "{name}: {w} × {h} m"
        );
        assert!(w >= pw && h >= ph && w - pw < 1.0 && h - ph < 1.0, "{name}");
        assert!(report["points_used"].as_u64().unwrap() > 1000, "{name}");
        if name.contains("autzen") {
            // International feet in the WKT: 1177 × 563 ft = 359 × 172 m.
            assert!(units.contains("0.3048 m"), "{name}: {units}");
            assert!(
                (355.0..365.0).contains(&w) && (168.0..176.0).contains(&h),
                "{name}"
            );
        } else {
            assert!(units.contains("(1 m)"), "{name}: {units}");
        }
        if name.contains("hexbin") {
            assert!(
                (290.0..300.0).contains(&w) && (198.0..206.0).contains(&h),
                "{name}"
            );
        }
        check_info(&dir, &out, &report);
        no_blind_reach(&dir, &name, &out, &report);
    }
    // The laspy subsample: --crop to its dense north-western corner.
    if let Some(sub) = las
        .iter()
        .find(|p| p.to_string_lossy().contains("subsample"))
    {
        let r = run_json(
            &dir,
            &[
                "map",
                "from-las",
                sub.to_str().unwrap(),
                "--out",
                "crop.mcap",
                "--json",
                "--crop",
                "698000,6259850,60,120",
            ],
        )
        .unwrap();
        let g = &r["map"]["geometry"];
        assert_eq!(
            (g["width"].as_u64(), g["height"].as_u64()),
            (Some(300), Some(600))
        );
        assert!(r["dropped_crop"].as_u64().unwrap() > 0);
        assert!(r["points_used"].as_u64().unwrap() > 30_000, "{r}");
        check_info(&dir, "crop.mcap", &r);
    }
}

#[test]
fn every_real_dem_maps_in_metres() {
    let Some(root) = realdata() else { return };
    let dir = ScratchDir::new(&unique_prefix("realdata_dem"));
    let dems = files(&root.join("dem"));
    assert!(
        !dems.is_empty(),
        "no files in {}",
        root.join("dem").display()
    );
    for (k, file) in dems.iter().enumerate() {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let out = format!("dem{k}.mcap");
        let path = file.to_str().unwrap();
        let base = ["map", "from-dem", path, "--out", &out, "--json"];
        let report = match run_json(&dir, &base) {
            Ok(r) => r,
            Err(e) if e.contains("states no CRS") => {
                // ESRI ASCII grids without a .prj: refused, then read as metres.
                assert!(e.contains("--units") && e.contains(&name), "{e}");
                let mut args = base.to_vec();
                args.extend(["--units", "m"]);
                run_json(&dir, &args).unwrap_or_else(|e| panic!("{name}: {e}"))
            }
            Err(e) if e.contains("cell limit") => {
                // Too large for one map at 10 m: the message gives the DEM's area
                // and asks for a crop; crop 10 × 10 km around its centre.
                assert!(e.contains("--crop"), "{e}");
                let area = e.split("area x ").nth(1).unwrap_or_else(|| panic!("{e}"));
                let nums: Vec<f64> = area
                    .split([' ', ',', 'y'])
                    .filter(|s| !s.is_empty())
                    .flat_map(|s| s.split(".."))
                    .map_while(|s| s.parse().ok())
                    .collect();
                let [x0, x1, y0, y1] = nums[..] else {
                    panic!("{name}: {e}")
                };
                let crop = format!(
                    "{},{},10000,10000",
                    (0.5 * (x0 + x1) - 5000.0).round(),
                    (0.5 * (y0 + y1) - 5000.0).round()
                );
                let mut args = base.to_vec();
                args.extend(["--crop", &crop]);
                run_json(&dir, &args).unwrap_or_else(|e| panic!("{name}: {e}"))
            }
            Err(e) => panic!("{name}: {e}"),
        };
        let sp = &report["spacing_m"];
        let (sx, sy) = (sp[0].as_f64().unwrap(), sp[1].as_f64().unwrap());
        let (w, h) = extent_m(&report);
        println!(
            "{name}: {} → {}, posts {sx:.2} × {sy:.2} m, grid {w:.0} × {h:.0} m @ {} m, {} \
             observed, {} NODATA",
            report["crs"],
            report["frame"],
            report["resolution_m"],
            report["cells_observed"],
            report["cells_nodata"]
        );
        assert!(w > 100.0 && h > 100.0, "{name}: {w} × {h} m");
        assert!(report["cells_observed"].as_u64().unwrap() > 500, "{name}");
        if name.contains("pysheds") {
            // 3 arc-seconds at 32.7° N: ≈ 78 m east-west, ≈ 92 m north-south.
            assert!(
                (75.0..81.0).contains(&sx) && (90.0..95.0).contains(&sy),
                "{name}"
            );
            assert!(report["frame"].as_str().unwrap().contains("UTM zone 14N"));
        } else {
            assert!(
                (sx - sy).abs() < 1e-9 && (2.0..=10.0).contains(&sx),
                "{name}"
            );
        }
        if name.contains("gully") {
            assert_eq!(report["nodata_posts"], 2739);
            assert!(report["cells_nodata"].as_u64().unwrap() > 2000);
        }
        let (lo, hi) = (
            report["z_min_m"].as_f64().unwrap(),
            report["z_max_m"].as_f64().unwrap(),
        );
        assert!(lo > 0.0 && hi < 5000.0 && lo < hi, "{name}: {lo}..{hi}");
        check_info(&dir, &out, &report);
    }
}
