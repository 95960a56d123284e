//! `vctp run --points` across processes: the launcher runs the live mapper
//! (`vctp/sensor/points`), costd and plannerd; the test is the sensor driver (flat,
//! labelled ground scanned from one sensor pose) and then the vehicle (poses at the
//! goal). The run plans on the live map, publishes `Arrived` when the vehicle is at
//! the goal and exits 0 on its own.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::{Duration, Instant};

use ipc_types::transport::settings::SENSOR_POINTS;
use ipc_types::transport::{create_node, PointsPublisher, PosePublisher};
use ipc_types::{Direction, PointsHeader, VehiclePose, PROTOCOL_VERSION};
use serde_json::Value;
use vctp_tests::{bin, unique_prefix, IpcCleanup, ProcBuilder, Watchdog};

const RES: f64 = 0.2;
const GOAL: (f64, f64) = (16.0, 4.0);

/// Flat ground at z = 0 over the 20 × 8 m grid, 4 returns per cell, surface 1, in
/// the frame of a sensor at (10, 4, 1.5) m with yaw 0.
fn scan() -> (PointsHeader, Vec<ipc_types::Point>) {
    let sensor = (10.0, 4.0, 1.5);
    let mut pts = Vec::new();
    for j in 0..40 {
        for i in 0..100 {
            let (cx, cy) = ((f64::from(i) + 0.5) * RES, (f64::from(j) + 0.5) * RES);
            for (dx, dy) in [(-0.04, -0.04), (0.04, -0.04), (-0.04, 0.04), (0.04, 0.04)] {
                pts.push(ipc_types::Point {
                    x_m: (cx + dx - sensor.0) as f32,
                    y_m: (cy + dy - sensor.1) as f32,
                    z_m: (0.0 - sensor.2) as f32,
                    label: 1,
                    reserved: 0,
                });
            }
        }
    }
    let header = PointsHeader {
        schema_version: PROTOCOL_VERSION,
        stamp_ns: 1_000_000_000,
        point_count: pts.len() as u32,
        pose_x_m: sensor.0,
        pose_y_m: sensor.1,
        pose_z_m: sensor.2,
        qw: 1.0,
        ..PointsHeader::default()
    };
    (header, pts)
}

fn route_event(line: &str) -> Option<(String, String)> {
    let v: Value = serde_json::from_str(line).ok()?;
    (v["type"] == "route").then(|| {
        (
            v["event"].as_str().unwrap_or_default().to_string(),
            v["outcome"].as_str().unwrap_or_default().to_string(),
        )
    })
}

#[test]
fn a_live_run_plans_on_the_sensor_map_and_ends_when_the_vehicle_arrives() {
    let _wd = Watchdog::new("run --points", Duration::from_secs(240));
    let prefix = unique_prefix("run-points");
    let _ipc = IpcCleanup::new(&prefix);
    let mut run = ProcBuilder::new("vctp run --points", bin("vctp"))
        .args([
            "run",
            "--points",
            "--grid",
            "0,0,20,8",
            "--resolution",
            "0.2",
        ])
        .args([
            "--start",
            "3,4,0",
            "--goal",
            "16,4",
            "--json",
            "--timeout-s",
            "200",
        ])
        .args(["--prefix", &prefix])
        .spawn();
    // The launcher refuses a prefix with live nodes: join only once it has started.
    let (lines, started) = run.lines_until(Duration::from_secs(60), |l| l.contains("\"run\""));
    assert!(started, "no run note: {lines:?}\n{}", run.stderr_text());

    let node = create_node("run-points-test", Some(&prefix)).unwrap();
    let mut points = PointsPublisher::create(&node, &SENSOR_POINTS).unwrap();
    let end = Instant::now() + Duration::from_secs(60);
    while points.subscriber_count() < 1 {
        assert!(Instant::now() < end, "the live mapper never subscribed");
        assert!(run.is_running(), "vctp run exited: {}", run.stderr_text());
        std::thread::sleep(Duration::from_millis(20));
    }
    let (header, pts) = scan();
    points.publish_slice(header, &pts).unwrap();

    let (lines, planned) = run.lines_until(Duration::from_secs(120), |l| {
        route_event(l).is_some_and(|(e, o)| e == "planned" && o == "reached")
    });
    assert!(planned, "no reached plan: {lines:?}\n{}", run.stderr_text());
    assert!(
        run.is_running(),
        "a live run must not end before the vehicle arrives"
    );

    // The vehicle is at the goal: plannerd publishes Arrived and the run ends, exit 0.
    let mut poses = PosePublisher::create(&node).unwrap();
    let end = Instant::now() + Duration::from_secs(60);
    let mut rest = Vec::new();
    let status = loop {
        assert!(
            Instant::now() < end,
            "the run did not end on arrival: {rest:?}"
        );
        poses
            .send(VehiclePose::new(
                GOAL.0,
                GOAL.1,
                0.0,
                0.0,
                Direction::Stopped,
            ))
            .unwrap();
        while let Some(l) = run.recv_line(Duration::from_millis(50)) {
            rest.push(l);
        }
        if let Some(s) = run.wait_timeout(Duration::from_millis(10)) {
            break s;
        }
    };
    rest.extend(run.all_lines(Duration::from_secs(5)));
    assert!(status.success(), "exit {status:?}: {}", run.stderr_text());
    assert!(
        rest.iter()
            .any(|l| route_event(l).is_some_and(|(e, _)| e == "arrived")),
        "{rest:?}"
    );
    let summary: Value = rest
        .iter()
        .rev()
        .find_map(|l| {
            serde_json::from_str::<Value>(l)
                .ok()
                .filter(|v| v["type"] == "summary")
        })
        .expect("a summary line");
    assert!(
        summary["cost_updates"].as_u64().unwrap_or(0) >= 1,
        "{summary}"
    );
}
