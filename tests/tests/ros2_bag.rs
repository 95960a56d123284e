//! ROS 2 bags written by the official Python tooling (`rosbags`, its own CDR
//! serializer and MCAP writer; tests/python/write_ros2_bag.py): a lidar on a
//! moving vehicle (interpolated `/tf`, `/tf_static`) observing a plane with a box.
//! (a) The bag's scans in the map frame are the script's world points; the NaN
//! points and the scan in an unknown frame are dropped and counted. (b) The bag
//! fused gives the same map as the same world points fed directly to fusion, and
//! its increments applied in order give that map. (c) `vctp run --bag` plans on it
//! through the mapper, costd and plannerd processes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use mapper::fusion::{Fusion, Point, PointLabel};
use mapper::sensors::ros2::{
    fuse::fusion_point, fuse_bag, read_bag, BagConfig, BagFuseParams, BagOptions, CloudPoint,
    ScanOutcome, DEFAULT_BAG_TOML,
};
use serde_json::Value;
use std::path::Path;
use std::time::Duration;
use terrain::{MapParams, SurfaceCatalogue, TerrainMap};
use vctp_tests::ros2_bag::{write_bag, World};
use vctp_tests::{bin, json_lines, unique_prefix, ProcBuilder, ScratchDir, Watchdog};

fn config() -> BagConfig {
    BagConfig::from_toml(DEFAULT_BAG_TOML, &SurfaceCatalogue::builtin()).unwrap()
}

fn options() -> BagOptions {
    BagOptions {
        label_field: config().label_field,
        ..BagOptions::default()
    }
}

fn world(dir: &ScratchDir) -> World {
    let w = write_bag(dir.path());
    assert!(w.scans.len() >= 10 && w.nan_points > 0 && w.dropped_scans == 1);
    w
}

#[test]
fn python_bag_scans_are_the_world_points_in_the_map_frame() {
    let dir = ScratchDir::new(&unique_prefix("bag-scans"));
    let w = world(&dir);
    let mut bag = read_bag(&w.mcap, &options()).unwrap();
    assert_eq!(bag.frame(), "map");
    assert_eq!(bag.len(), w.scans_written);
    let mut kept = Vec::new();
    let (mut dropped, mut non_finite) = (0, 0);
    for k in 0..bag.len() {
        match bag.scan(k).unwrap() {
            ScanOutcome::Scan(s) => {
                non_finite += s.drops.non_finite as usize;
                kept.push(s);
            }
            ScanOutcome::Dropped { cause, .. } => {
                dropped += 1;
                assert_eq!(cause.to_string(), "frame camera_unknown is absent from tf");
            }
        }
    }
    assert_eq!((dropped, non_finite), (w.dropped_scans, w.nan_points));
    assert_eq!(kept.len(), w.scans.len());
    let mut worst = 0.0f64;
    for (s, (stamp, pts)) in kept.iter().zip(&w.scans) {
        assert_eq!(s.stamp_ns, *stamp);
        assert_eq!(s.points.len(), pts.len(), "scan {}", s.index);
        for (p, q) in s.points.iter().zip(pts) {
            let d = (p.x_m - q[0])
                .abs()
                .max((p.y_m - q[1]).abs())
                .max((p.z_m - q[2]).abs());
            worst = worst.max(d);
            assert_eq!(p.label, Some(q[3] as u32));
        }
    }
    // float32 sensor-frame coordinates at ≤ 10 m: ~1e-6 m.
    assert!(
        worst < 1e-4,
        "largest deviation from the world points {worst} m"
    );
}

fn labelled(q: &[f64; 4]) -> Point {
    let p = CloudPoint {
        x_m: q[0],
        y_m: q[1],
        z_m: q[2],
        label: Some(q[3] as u32),
    };
    fusion_point(&p, config().classes.as_ref())
        .unwrap()
        .unwrap()
}

fn same_map(a: &TerrainMap, b: &TerrainMap) {
    assert_eq!(a.geometry(), b.geometry());
    let n = a.geometry().len();
    for k in 0..n {
        let (x, y) = (a.cell(k), b.cell(k));
        assert_eq!(x.flags, y.flags, "cell {k}");
        assert_eq!(x.surface, y.surface, "cell {k}");
        assert_eq!(a.obstruction()[k], b.obstruction()[k], "cell {k}");
        for (u, v) in [(x.z_support_m, y.z_support_m), (x.z_upper_m, y.z_upper_m)] {
            assert!(
                (u.is_nan() && v.is_nan()) || (u - v).abs() < 1e-3,
                "cell {k}: {u} vs {v}"
            );
        }
        assert!((x.confidence - y.confidence).abs() < 1e-5, "cell {k}");
    }
}

#[test]
fn python_bag_gives_the_map_of_the_world_points_fed_directly() {
    let dir = ScratchDir::new(&unique_prefix("bag-map"));
    let w = world(&dir);
    let mut bag = read_bag(&w.mcap, &options()).unwrap();
    let params = BagFuseParams::default();
    let cfg = config();
    let (increments, summary, fused) =
        fuse_bag(&mut bag, cfg.classes.as_ref(), &params, &mut |_, _| {}).unwrap();
    assert_eq!(summary.scans_dropped, 1);
    assert_eq!(summary.point_drops.non_finite as usize, w.nan_points);
    assert!(summary.cells_observed > 1000, "{summary:?}");
    // The same world points, scan by scan, straight into fusion on the same grid.
    let mut direct = Fusion::new(*fused.geometry(), params.map_id, params.fusion).unwrap();
    let mut direct_increments = 0;
    for (stamp, pts) in &w.scans {
        let batch: Vec<Point> = pts.iter().map(labelled).collect();
        if direct
            .add_batch(&batch, *stamp)
            .unwrap()
            .increment
            .is_some()
        {
            direct_increments += 1;
        }
    }
    assert_eq!(increments.len(), direct_increments);
    same_map(fused.map(), direct.map());
    // The increments applied in order give the same map.
    let mut replayed =
        TerrainMap::new(*fused.geometry(), params.map_id, MapParams::default()).unwrap();
    for inc in &increments {
        replayed.apply(&inc.header, &inc.cells).unwrap();
    }
    same_map(&replayed, fused.map());
    // Ground truth: the plane's height, the box stamped, the two surfaces.
    let map = fused.map();
    let g = *map.geometry();
    let (mut ground, mut top, mut box_obstructed) = (0, 0, 0);
    for k in 0..g.len() {
        if !map.geometry_observed(k) {
            continue;
        }
        let (i, j) = g.cell_of(k);
        let x = g.origin_x_m + (f64::from(i) + 0.5) * f64::from(g.resolution_m);
        let y = g.origin_y_m + (f64::from(j) + 0.5) * f64::from(g.resolution_m);
        let plane = 1.0 + 0.05 * x;
        let z = f64::from(map.z_support()[k]);
        let in_box = (8.0..10.0).contains(&x) && (4.0..6.0).contains(&y);
        let edge = |v: f64, lo: f64, hi: f64| (v - lo).abs() < 0.45 || (v - hi).abs() < 0.45;
        if in_box {
            box_obstructed += usize::from(map.obstruction()[k]);
            if !edge(x, 8.0, 10.0) && !edge(y, 4.0, 6.0) {
                assert!(
                    (z - (plane + 0.8)).abs() < 0.02,
                    "box top at ({x}, {y}): {z}"
                );
                top += 1;
            }
        } else if !(7.5..10.5).contains(&x) || !(3.5..6.5).contains(&y) {
            assert!((z - plane).abs() < 0.02, "ground at ({x}, {y}): {z}");
            assert!(
                !map.obstruction()[k],
                "ground at ({x}, {y}) is an obstruction"
            );
            let want = if x < 5.0 { "dirt" } else { "grass" };
            let surface = SurfaceCatalogue::builtin()
                .iter()
                .find(|s| s.id == map.surface()[k])
                .map(|s| s.name.clone());
            if (x - 5.0).abs() > 0.3 {
                assert_eq!(surface.as_deref(), Some(want), "surface at ({x}, {y})");
            }
            ground += 1;
        }
    }
    assert!(
        ground > 1000 && top > 10 && box_obstructed > 20,
        "{ground} {top} {box_obstructed}"
    );
    // Unobserved cells stay unobserved (never 0-filled): the grid corners far from the path.
    assert!(map.z_support().iter().any(|z| z.is_nan()));
    let _ = PointLabel::Unlabelled;
}

#[test]
fn vctp_run_bag_plans_through_mapper_costd_and_plannerd() {
    let _wd = Watchdog::new("run --bag", Duration::from_secs(240));
    let dir = ScratchDir::new(&unique_prefix("bag-run"));
    let w = world(&dir);
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/bag.toml");
    let mut p = ProcBuilder::new("vctp run --bag", bin("vctp"))
        .arg("run")
        .arg("--bag")
        .arg(w.mcap.as_os_str())
        .args(["--topic", "/points", "--bag-config"])
        .arg(config.as_os_str())
        .args([
            "--start", "2,3,0", "--goal", "6.5,7.5", "--rate", "0", "--json",
        ])
        .spawn();
    p.expect_success(Duration::from_secs(200));
    let v = json_lines(&p.all_lines(Duration::from_secs(5)));
    let summary = v.iter().find(|x| x["type"] == "summary").expect("summary");
    let n = summary["increments"].as_u64().expect("increments");
    assert!(n >= 10, "{summary}");
    assert_eq!(summary["stage_crashes"], 0);
    assert!(
        v.iter()
            .any(|x| x["type"] == "route" && x["map_seq"] == n && x["outcome"] == "reached"),
        "no reached route on the whole bag's map: {v:?}"
    );
}

#[test]
fn vctp_map_from_bag_takes_the_bag_directory_and_the_hygiene_flags() {
    let dir = ScratchDir::new(&unique_prefix("bag-flags"));
    let w = world(&dir);
    let bag_dir = w.mcap.parent().expect("the bag directory").to_path_buf();
    let bag_dir = bag_dir.to_str().expect("a UTF-8 path");
    let out = dir.join("flags.mcap");
    let out = out.to_str().expect("a UTF-8 path");
    let run = |extra: &[&str]| {
        let mut args = vec!["map", "from-bag", bag_dir, "--out", out, "--json"];
        args.extend_from_slice(extra);
        dir.vctp(&args)
    };
    let o = run(&[
        "--max-range",
        "4",
        "--crop",
        "0,0,4,10",
        "--start-fill",
        "2,3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("a JSON summary");
    let d = &v["points_dropped_by_cause"];
    assert!(d["max_range"].as_u64().unwrap() > 0, "{v}");
    assert!(d["crop"].as_u64().unwrap() > 0, "{v}");
    assert_eq!(
        d["non_finite"].as_u64().unwrap() as usize,
        w.nan_points,
        "{v}"
    );
    assert_eq!(
        v["scans_dropped_by_cause"]["frame absent from tf"], 1,
        "{v}"
    );
    // The grid is the kept points' extent, inside the crop.
    let g = &v["grid"];
    assert!(g["origin_x_m"].as_f64().unwrap() >= 0.0, "{v}");
    assert!(
        g["width"].as_u64().unwrap() <= 20 && g["height"].as_u64().unwrap() <= 50,
        "{v}"
    );
    // Bad flags and files are refused, naming them.
    let o = run(&["--crop", "1,2,3"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--crop"));
    let o = run(&["--self-box", "missing_box.toml"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing_box.toml"));
    let o = run(&["--min-range", "5", "--max-range", "2"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--min-range"));
}
