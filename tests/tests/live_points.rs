//! `vctp mapper --points` across processes: the test publishes point samples on
//! `vctp/sensor/points` (a plane with two labels and a box, seen from two sensor
//! poses, in the sensor frame) plus a malformed sample (NaN pose); the mapper's
//! snapshot after both increments equals fusing the same world points directly,
//! the malformed sample is dropped without stopping the mapper.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::{Duration, Instant};

use ipc_types::transport::settings::{MAP_SNAPSHOT, SENSOR_POINTS};
use ipc_types::transport::{create_node, MapSnapshotClient, PointsPublisher};
use ipc_types::{PointsHeader, PROTOCOL_VERSION};
use mapper::fusion::{Fusion, FusionParams, Point, PointLabel};
use terrain::{GridGeometry, MapParams, TerrainMap};
use vctp_tests::{bin, unique_prefix, IpcCleanup, ProcBuilder, Watchdog};

const RES: f64 = 0.2;

/// World points: 4 returns per cell at cell centres ± 0.03 m; ground z = 0.5,
/// surface 1 for x < 4, surface 2 otherwise; a box (obstruction label, top at
/// 1.5 m) over 3 ≤ x < 4, 2 ≤ y < 3; a few points outside the 8 × 6 m grid.
fn world() -> Vec<(f64, f64, f64, u16)> {
    let mut pts = Vec::new();
    for j in 0..30 {
        for i in 0..40 {
            let (cx, cy) = ((i as f64 + 0.5) * RES, (j as f64 + 0.5) * RES);
            let in_box = (3.0..4.0).contains(&cx) && (2.0..3.0).contains(&cy);
            for (dx, dy) in [(-0.03, -0.03), (0.03, -0.03), (-0.03, 0.03), (0.03, 0.03)] {
                let label = if cx < 4.0 { 1 } else { 2 };
                pts.push((cx + dx, cy + dy, 0.5 + 0.01 * dx, label));
            }
            if in_box {
                pts.push((cx, cy, 1.5, 0xFFFF));
                pts.push((cx + 0.02, cy, 1.0, 0xFFFF));
            }
        }
    }
    pts.push((-1.0, 2.0, 0.5, 1));
    pts.push((9.5, 2.0, 0.5, 2));
    pts
}

/// A sensor pose: origin and yaw, rad (as a quaternion about z).
#[derive(Clone, Copy)]
struct Pose {
    t: [f64; 3],
    yaw: f64,
}

impl Pose {
    fn header(&self, stamp_ns: u64, n: usize) -> PointsHeader {
        PointsHeader {
            schema_version: PROTOCOL_VERSION,
            stamp_ns,
            point_count: n as u32,
            pose_x_m: self.t[0],
            pose_y_m: self.t[1],
            pose_z_m: self.t[2],
            qz: (self.yaw / 2.0).sin(),
            qw: (self.yaw / 2.0).cos(),
            ..PointsHeader::default()
        }
    }

    /// World → sensor frame (the inverse of the header's pose).
    fn in_sensor_frame(&self, p: &(f64, f64, f64, u16)) -> ipc_types::Point {
        let (dx, dy, dz) = (p.0 - self.t[0], p.1 - self.t[1], p.2 - self.t[2]);
        let (s, c) = self.yaw.sin_cos();
        ipc_types::Point {
            x_m: (c * dx + s * dy) as f32,
            y_m: (-s * dx + c * dy) as f32,
            z_m: dz as f32,
            label: p.3,
            reserved: 0,
        }
    }
}

fn label(l: u16) -> PointLabel {
    match l {
        0xFFFF => PointLabel::Obstruction,
        s => PointLabel::Surface(s as u8),
    }
}

/// Requests map snapshots until one reflects the sample stamped `min_stamp_ns`
/// (the mapper fuses the samples queued at a wake-up as one batch, so the count of
/// increments is not known; panics at `end` or if the mapper exits).
fn snapshot_with_stamp(
    node: &iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
    mapper: &mut vctp_tests::Proc,
    min_stamp_ns: u64,
    end: Instant,
) -> (ipc_types::MapIncrementHeader, Vec<ipc_types::MapCell>) {
    let mut client = MapSnapshotClient::create(node, &MAP_SNAPSHOT).unwrap();
    loop {
        assert!(
            Instant::now() < end,
            "the mapper never served a map stamped {min_stamp_ns}"
        );
        assert!(
            mapper.is_running(),
            "mapper exited: {}",
            mapper.stderr_text()
        );
        if let Ok((h, cells)) = client.request(Duration::from_secs(2)) {
            if h.seq >= 1 && h.stamp_ns >= min_stamp_ns {
                return (h, cells);
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `vctp mapper --points` on a grid of `--grid` at 0.2 m under `prefix`.
fn spawn_mapper(prefix: &str, grid: &str) -> vctp_tests::Proc {
    ProcBuilder::new("vctp mapper --points", bin("vctp"))
        .args(["mapper", "--points", "--grid", grid, "--resolution", "0.2"])
        .args(["--prefix", prefix])
        .spawn()
}

#[test]
fn live_points_give_the_map_of_the_world_points_fused_directly() {
    let _wd = Watchdog::new("live points", Duration::from_secs(120));
    let prefix = unique_prefix("live-points");
    let _cleanup = IpcCleanup::new(&prefix);
    let mut mapper = spawn_mapper(&prefix, "0,0,8,6");
    let node = create_node("live-points-test", Some(&prefix)).unwrap();
    let mut publisher = PointsPublisher::create(&node, &SENSOR_POINTS).unwrap();
    let end = Instant::now() + Duration::from_secs(60);
    while publisher.subscriber_count() < 1 {
        assert!(Instant::now() < end, "the mapper never subscribed");
        assert!(
            mapper.is_running(),
            "mapper exited: {}",
            mapper.stderr_text()
        );
        std::thread::sleep(Duration::from_millis(20));
    }

    let w = world();
    let poses = [
        Pose {
            t: [2.0, 3.0, 1.8],
            yaw: 0.3,
        },
        Pose {
            t: [6.0, 2.5, 1.6],
            yaw: -1.0,
        },
    ];
    // Sample 1: x < 5 from pose A; sample 2: x ≥ 3 from pose B (overlapping).
    let parts: [Vec<_>; 2] = [
        w.iter().filter(|p| p.0 < 5.0).copied().collect(),
        w.iter().filter(|p| p.0 >= 3.0).copied().collect(),
    ];
    let geometry = GridGeometry::new(0.0, 0.0, RES as f32, 40, 30).unwrap();
    let mut direct = Fusion::new(geometry, 1, FusionParams::default()).unwrap();
    for (k, (pose, part)) in poses.iter().zip(&parts).enumerate() {
        let stamp = 1_000_000_000 * (k as u64 + 1);
        let sensor: Vec<_> = part.iter().map(|p| pose.in_sensor_frame(p)).collect();
        publisher
            .publish_slice(pose.header(stamp, sensor.len()), &sensor)
            .unwrap();
        let points: Vec<Point> = part
            .iter()
            .map(|p| Point::labelled(p.0, p.1, p.2, label(p.3)))
            .collect();
        direct.add_batch(&points, stamp).unwrap();
        if k == 0 {
            // A malformed sample between the two: dropped, counted, no increment.
            let mut bad = poses[1].header(stamp + 1, sensor.len());
            bad.pose_x_m = f64::NAN;
            publisher.publish_slice(bad, &sensor).unwrap();
        }
    }

    let (header, cells) = snapshot_with_stamp(&node, &mut mapper, 2_000_000_000, end);
    assert!(
        (1..=2).contains(&header.seq),
        "two good samples give one or two increments: seq {}",
        header.seq
    );
    let mut live = TerrainMap::new(
        GridGeometry::of_increment(&header),
        header.map_id,
        MapParams::default(),
    )
    .unwrap();
    live.apply(&header, &cells).unwrap();

    let a = direct.map();
    assert_eq!(a.geometry(), live.geometry());
    let mut observed = 0;
    for k in 0..a.geometry().len() {
        let (x, y) = (a.cell(k), live.cell(k));
        assert_eq!(x.flags, y.flags, "cell {k}");
        assert_eq!(x.surface, y.surface, "cell {k}");
        assert_eq!(a.obstruction()[k], live.obstruction()[k], "cell {k}");
        for (u, v) in [(x.z_support_m, y.z_support_m), (x.z_upper_m, y.z_upper_m)] {
            assert!(
                (u.is_nan() && v.is_nan()) || (u - v).abs() < 1e-3,
                "cell {k}: {u} vs {v}"
            );
        }
        assert!((x.confidence - y.confidence).abs() < 1e-5, "cell {k}");
        observed += usize::from(!y.z_support_m.is_nan());
    }
    // Every cell was seen; the box is obstruction, both surfaces are present.
    assert_eq!(observed, 1200);
    let box_cell = geometry.index(17, 12);
    assert!(live.obstruction()[box_cell], "box cell not obstructed");
    assert_eq!(live.cell(geometry.index(2, 2)).surface, 1);
    assert_eq!(live.cell(geometry.index(35, 2)).surface, 2);

    let stderr = mapper.stderr_text();
    mapper.terminate(Duration::from_secs(10));
    assert!(stderr.contains("sample dropped") || mapper.stderr_text().contains("sample dropped"));
}

#[test]
fn python_driver_points_become_the_plane() {
    let _wd = Watchdog::new("python live points", Duration::from_secs(180));
    let python = vctp_tests::python_env::python();
    let prefix = unique_prefix("live-points-py");
    let _cleanup = IpcCleanup::new(&prefix);
    let mut mapper = spawn_mapper(&prefix, "0,0,4,4");
    let script =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python/publish_points.py");
    let mut driver = ProcBuilder::new("publish_points.py", python)
        .arg(script.as_os_str())
        .args(["--prefix", prefix.as_str()])
        .spawn();
    driver.expect_success(Duration::from_secs(120));
    let node = create_node("live-points-py-test", Some(&prefix)).unwrap();
    let end = Instant::now() + Duration::from_secs(30);
    let (header, cells) = snapshot_with_stamp(&node, &mut mapper, 1_000_000_000, end);
    assert_eq!(
        header.seq, 1,
        "the NaN-pose sample must not give an increment"
    );
    assert_eq!((header.width, header.height), (20, 20));
    for j in 0..20u32 {
        for i in 0..20u32 {
            let c = cells[(j * 20 + i) as usize];
            assert!((c.z_support_m - 0.5).abs() < 1e-3, "cell ({i},{j}): {c:?}");
            assert_eq!(c.surface, if i < 10 { 1 } else { 2 }, "cell ({i},{j})");
        }
    }
    mapper.terminate(Duration::from_secs(10));
    assert!(mapper.stderr_text().contains("sample dropped"));
}

/// `vctp bench fusion --live` runs the real live mapper and reports every scan
/// answered (counts only; its speed belongs in BENCHMARKS.md).
#[test]
fn the_live_fusion_bench_answers_every_scan() {
    let _wd = Watchdog::new("bench fusion --live", Duration::from_secs(180));
    let mut p = ProcBuilder::new("vctp bench fusion --live", bin("vctp"))
        .args(["bench", "fusion", "--live", "--scans", "3", "--json"])
        .spawn();
    p.expect_success(Duration::from_secs(150));
    let lines = p.all_lines(Duration::from_secs(5));
    let v: serde_json::Value = lines
        .iter()
        .find_map(|l| serde_json::from_str(l).ok())
        .unwrap_or_else(|| panic!("no JSON: {lines:?}"));
    assert_eq!(v["bench"], "fusion-live");
    assert_eq!(v["scans"], 3);
    assert_eq!(v["points_per_scan"], 131_072);
    assert!(v["points_per_s"].as_f64().unwrap() > 0.0);
}
