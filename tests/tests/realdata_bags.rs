//! Real recorded bags (`$VCTP_REALDATA/bags`, see its README; never copied into the
//! repository): each is imported the way a user would, and what makes it hard is
//! checked — the zero returns of an organized Ouster cloud, a scan stamped before
//! the first pose with a robot body around the sensor, a long-range urban frame, a
//! sqlite3 bag of raw driver packets. Without `VCTP_REALDATA` every test prints
//! "skipped: VCTP_REALDATA is unset" and passes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use mapper::daemon::{fuse_bag_file, MapperConfig};
use mapper::sensors::hygiene::Hygiene;
use mapper::sensors::ros2::{read_bag, BagFuseParams, BagOptions, BagSummary, ScanOutcome};
use std::path::{Path, PathBuf};
use std::time::Duration;
use vctp_tests::{bin, unique_prefix, ProcBuilder, ScratchDir};

/// `$VCTP_REALDATA/bags/<name>`, or `None` (after saying so) when unset.
fn bag(name: &str) -> Option<PathBuf> {
    match std::env::var_os("VCTP_REALDATA") {
        Some(dir) => {
            let p = PathBuf::from(dir).join("bags").join(name);
            assert!(
                p.is_dir(),
                "VCTP_REALDATA is set but {} is missing",
                p.display()
            );
            Some(p)
        }
        None => {
            println!("skipped: VCTP_REALDATA is unset");
            None
        }
    }
}

fn self_box_husky() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/self_box_husky.toml")
}

fn config(bag: &Path, topic: &str) -> MapperConfig {
    MapperConfig {
        bag: bag.to_path_buf(),
        topic: topic.to_string(),
        ..MapperConfig::default()
    }
}

fn report(name: &str, s: &BagSummary) {
    println!(
        "{name}: frame {}, scans {} (dropped {} {:?}), points read {}, used {}, dropped {} \
         [{}; label {}; fusion {}; in dropped scans {}], grid {:?}, cells observed {}, \
         obstructed {}",
        s.frame,
        s.scans_read,
        s.scans_dropped,
        s.scan_drop_causes,
        s.points_read,
        s.points_used,
        s.points_dropped,
        s.point_drops.describe(),
        s.points_dropped_label,
        s.points_dropped_fusion,
        s.points_in_dropped_scans,
        s.grid,
        s.cells_observed,
        s.cells_obstructed
    );
}

#[test]
fn pointcloudset_os1_64_zero_returns_are_dropped_and_counted() {
    let Some(dir) = bag("pointcloudset_os1_64") else {
        return;
    };
    // The default topic is not there: the error names the PointCloud2 topic.
    let e = fuse_bag_file(&config(&dir, "/points"), &mut |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("give --topic /os1_cloud_node/points"), "{e}");
    let (_, s) = fuse_bag_file(&config(&dir, "/os1_cloud_node/points"), &mut |_, _| {}).unwrap();
    report("pointcloudset_os1_64", &s);
    assert_eq!((s.scans_read, s.scans_dropped), (2, 0));
    assert_eq!(s.frame, "os1_sensor");
    assert_eq!(s.points_read, 2 * 131_072);
    // ≈ 85 k of the 131 k points of each scan are (0, 0, 0): dropped as zero.
    let per_scan = s.point_drops.zero as f64 / 2.0;
    assert!((80_000.0..90_000.0).contains(&per_scan), "{s:?}");
    assert_eq!(s.point_drops.non_finite, 0);
    // The rest is an indoor scene within 15 m.
    assert!(s.cells_observed > 400, "{s:?}");
    let (_, _, w, h, r) = s.grid;
    assert!(f64::from(w) * f64::from(r) < 30.0 && f64::from(h) * f64::from(r) < 30.0);
}

#[test]
fn monoforce_husky_needs_base_link_and_the_self_box_removes_the_body() {
    let Some(dir) = bag("monoforce_husky") else {
        return;
    };
    // The map frame (the tf root) fails: the scan is 7 s before the first pose.
    let e = fuse_bag_file(&config(&dir, "/points"), &mut |_, _| {})
        .unwrap_err()
        .to_string();
    println!("monoforce_husky, default frame: {e}");
    assert!(
        e.contains("every scan on /points was dropped (1 of 1)")
            && e.contains("s before the first transform map -> base_link")
            && e.contains("--frame base_link places every scan")
            // The robot stands still before its first pose: holding it is right.
            && e.contains("--tf-tolerance 7.1 places them by holding transform map -> base_link")
            && e.contains("it moves 0.01 m"),
        "{e}"
    );
    let gap: f64 = e
        .split("range: ")
        .nth(1)
        .and_then(|t| t.split(" s before").next())
        .and_then(|t| t.parse().ok())
        .expect("the gap in seconds");
    assert!((6.5..7.5).contains(&gap), "{e}");
    // --frame base_link works.
    let base = MapperConfig {
        frame: Some("base_link".into()),
        ..config(&dir, "/points")
    };
    let (_, plain) = fuse_bag_file(&base, &mut |_, _| {}).unwrap();
    report("monoforce_husky --frame base_link", &plain);
    assert_eq!((plain.scans_dropped, plain.increments), (0, 1));
    assert!(plain.point_drops.zero > 50_000, "{plain:?}");
    assert!(plain.cells_observed > 2_000, "{plain:?}");
    // With the Husky's self box the returns within 1 m of the sensor are gone.
    let boxed = MapperConfig {
        self_box: Some(self_box_husky()),
        ..base.clone()
    };
    let (_, s) = fuse_bag_file(&boxed, &mut |_, _| {}).unwrap();
    report("monoforce_husky --frame base_link --self-box", &s);
    assert!(s.point_drops.self_box > 100, "{s:?}");
    assert!(s.point_drops.min_range > 100, "{s:?}");
    assert_eq!(s.point_drops.zero, plain.point_drops.zero);
    let mut read = read_bag(
        &dir,
        &BagOptions {
            frame: Some("base_link".into()),
            ..BagOptions::default()
        },
    )
    .unwrap();
    let sensor = read
        .tf()
        .clone()
        .lookup("base_link", "os_sensor", 0)
        .unwrap()
        .translation;
    let sensor = [sensor.x, sensor.y, sensor.z];
    let count_near = |h: &Hygiene, read: &mut mapper::sensors::ros2::Bag| -> usize {
        let ScanOutcome::Scan(scan) = read.scan_with(0, &h.resolve().unwrap()).unwrap() else {
            panic!("the scan is dropped in base_link")
        };
        scan.points
            .iter()
            .filter(|p| {
                let d2 = (p.x_m - sensor[0]).powi(2)
                    + (p.y_m - sensor[1]).powi(2)
                    + (p.z_m - sensor[2]).powi(2);
                d2 < 1.0
            })
            .count()
    };
    let without = count_near(&Hygiene::default(), &mut read);
    let self_box = mapper::daemon::load_self_box(&self_box_husky()).unwrap();
    let with = count_near(
        &Hygiene {
            self_box: Some(self_box),
            ..Hygiene::default()
        },
        &mut read,
    );
    println!("monoforce_husky: returns within 1 m of the sensor: {without} without the self box, {with} with it");
    assert!(without > 500, "{without}");
    assert_eq!(with, 0);
}

#[test]
fn nebula_vls128_1frame_imports_in_frame_velodyne() {
    let Some(dir) = bag("nebula_vls128_1frame") else {
        return;
    };
    // Ranges to 239 m: at 0.2 m the whole frame is over the grid limit, and the
    // error says what to do.
    let e = fuse_bag_file(&config(&dir, "/points"), &mut |_, _| {})
        .unwrap_err()
        .to_string();
    println!("nebula_vls128_1frame, whole frame: {e}");
    assert!(
        e.contains("--max-range") && e.contains("--resolution"),
        "{e}"
    );
    let cut = MapperConfig {
        fuse: BagFuseParams {
            hygiene: Hygiene {
                max_range_m: Some(100.0),
                ..Hygiene::default()
            },
            ..BagFuseParams::default()
        },
        ..config(&dir, "/points")
    };
    let (increments, s) = fuse_bag_file(&cut, &mut |_, _| {}).unwrap();
    report("nebula_vls128_1frame --max-range 100", &s);
    assert_eq!(s.frame, "velodyne");
    assert_eq!((s.scans_read, s.increments, increments.len()), (1, 1, 1));
    assert_eq!(s.points_read, 208_680);
    assert!(
        s.point_drops.max_range > 0 && s.cells_observed > 10_000,
        "{s:?}"
    );
    // At a coarser resolution the whole frame fits.
    let coarse = MapperConfig {
        fuse: BagFuseParams {
            resolution_m: 0.5,
            ..BagFuseParams::default()
        },
        ..config(&dir, "/points")
    };
    let (_, s) = fuse_bag_file(&coarse, &mut |_, _| {}).unwrap();
    report("nebula_vls128_1frame --resolution 0.5", &s);
    assert_eq!(s.point_drops.total(), 0);
}

#[test]
fn nebula_vlp16_packets_db3_is_refused_naming_its_type() {
    let Some(dir) = bag("nebula_vlp16_packets_db3") else {
        return;
    };
    for topic in ["/velodyne_packets", "/points"] {
        let e = fuse_bag_file(&config(&dir, topic), &mut |_, _| {})
            .unwrap_err()
            .to_string();
        println!("nebula_vlp16_packets_db3, --topic {topic}: {e}");
        assert!(
            e.contains("velodyne_msgs/msg/VelodyneScan")
                && e.contains("convert it with the driver first"),
            "{e}"
        );
    }
}

#[test]
fn vctp_map_from_bag_on_the_husky_bag() {
    let Some(dir) = bag("monoforce_husky") else {
        return;
    };
    let scratch = ScratchDir::new(&unique_prefix("realdata-from-bag"));
    let out = scratch.path().join("husky.mcap");
    let mut p = ProcBuilder::new("vctp map from-bag", bin("vctp"))
        .args(["map", "from-bag"])
        .arg(dir.as_os_str())
        .args(["--frame", "base_link", "--self-box"])
        .arg(self_box_husky().as_os_str())
        .arg("--out")
        .arg(out.as_os_str())
        .arg("--json")
        .spawn();
    p.expect_success(Duration::from_secs(120));
    let lines = p.all_lines(Duration::from_secs(5));
    let v: serde_json::Value = lines
        .iter()
        .find_map(|l| serde_json::from_str(l).ok())
        .expect("a JSON summary");
    println!("vctp map from-bag monoforce_husky: {v}");
    assert_eq!(v["frame"], "base_link");
    assert!(
        v["points_dropped_by_cause"]["zero"].as_u64().unwrap() > 50_000,
        "{v}"
    );
    assert!(
        v["points_dropped_by_cause"]["self_box"].as_u64().unwrap() > 100,
        "{v}"
    );
    assert!(out.is_file());
}

#[test]
fn overhead_wires_do_not_block_the_street_for_the_small_robot() {
    let Some(dir) = bag("nebula_vls128_1frame") else {
        return;
    };
    // The street runs along +y from the sensor; wires and canopy hang several
    // metres over it. With the small robot's 0.9 m body band they are overhead.
    let scratch = ScratchDir::new(&unique_prefix("realdata-street"));
    let robot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/small_robot.toml");
    let robot = robot.to_str().unwrap();
    // The frame within 40 m, mapped with `extra` flags.
    let map = |extra: &[&str], out: &str| -> std::process::Output {
        let mut args = vec![
            "map",
            "from-bag",
            dir.to_str().unwrap(),
            "--max-range",
            "40",
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        let o = scratch.vctp(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o
    };
    let o = map(&["--vehicle", robot, "--json"], "v.mcap");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let overhead = v["overhead_returns"].as_u64().unwrap();
    println!("nebula_vls128_1frame: {overhead} returns above the small robot's body band");
    assert!(overhead > 1_000, "{v}");
    // The query along the street on a map: its plan JSON.
    let along_street = |map: &str, json: &str| -> serde_json::Value {
        scratch.vctp(&[
            "plan",
            "--map",
            map,
            "--vehicle",
            robot,
            "--start",
            "0,0,90",
            "--goal",
            "0,25",
            "--json",
            json,
        ]);
        serde_json::from_slice(&std::fs::read(scratch.path().join(json)).unwrap()).unwrap()
    };
    let j = along_street("v.mcap", "p.json");
    let length = j["metrics"]["length_m"].as_f64().unwrap_or(f64::NAN);
    println!(
        "nebula_vls128_1frame, small robot along the street: {}, {length:.1} m for 25 m",
        j["outcome"]
    );
    // A route exists (it may be `unverified`: the scan's ground rings are sparse
    // at range) and goes straight down the street, no detour around the wires.
    assert!(
        matches!(j["outcome"].as_str(), Some("reached" | "unverified")),
        "{j}"
    );
    assert!(length <= 25.0 * 1.05, "{length}");
    // The contrast: each cell's own returns (z_upper = the highest return, wires
    // and all) send the same query on a detour, or nowhere.
    map(&["--support", "cell"], "c.mcap");
    let c = along_street("c.mcap", "c.json");
    let cell_length = c["metrics"]["length_m"].as_f64().unwrap_or(f64::INFINITY);
    println!("  the cell model: {} {cell_length:.1} m", c["outcome"]);
    assert!(cell_length > 1.5 * 25.0, "{c}");
}
