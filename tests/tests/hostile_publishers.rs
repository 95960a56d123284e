//! Cross-process (issue 24): hostile live publishers beside a running live pipeline
//! (`vctp run --points`: mapper on `vctp/sensor/points` → costd → plannerd). A
//! sensor driver gone wrong (NaN/inf points, 10⁹ m coordinates, samples of the
//! maximum point count as fast as it can, a header whose count lies), a pose
//! publisher that jumps 1 km and spams at 10 kHz, and a client sending goals for
//! another map at a high rate. The pipeline keeps running, rejects and counts the
//! bad samples (the stages' exit counters), every stage's memory stays bounded
//! (VmRSS before and after, printed) and a good scan and pose afterwards still give
//! a reached route for the run's own goal.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::{Duration, Instant};

use ipc_types::transport::settings::SENSOR_POINTS;
use ipc_types::transport::{
    create_node, goal_request, GoalPublisher, PointsPublisher, PosePublisher,
};
use ipc_types::{
    Direction, Point, PointsHeader, VehiclePose, MAX_POINTS_PER_SAMPLE, PROTOCOL_VERSION,
};
use serde_json::Value;
use vctp_tests::{bin, unique_prefix, IpcCleanup, Proc, ProcBuilder, Watchdog};

const RES: f64 = 0.2;
const SENSOR: (f64, f64, f64) = (10.0, 4.0, 1.5);

fn header(stamp_ns: u64, n: usize) -> PointsHeader {
    PointsHeader {
        schema_version: PROTOCOL_VERSION,
        stamp_ns,
        point_count: n as u32,
        pose_x_m: SENSOR.0,
        pose_y_m: SENSOR.1,
        pose_z_m: SENSOR.2,
        qw: 1.0,
        ..PointsHeader::default()
    }
}

/// A flat 20 × 8 m ground scan in the sensor frame.
fn scan() -> Vec<Point> {
    let mut pts = Vec::new();
    for j in 0..40 {
        for i in 0..100 {
            let (cx, cy) = ((f64::from(i) + 0.5) * RES, (f64::from(j) + 0.5) * RES);
            for (dx, dy) in [(-0.04, -0.04), (0.04, -0.04), (-0.04, 0.04), (0.04, 0.04)] {
                pts.push(Point {
                    x_m: (cx + dx - SENSOR.0) as f32,
                    y_m: (cy + dy - SENSOR.1) as f32,
                    z_m: (0.0 - SENSOR.2) as f32,
                    label: 1,
                    reserved: 0,
                });
            }
        }
    }
    pts
}

fn route_event(line: &str) -> Option<(String, String, u64)> {
    let v: Value = serde_json::from_str(line).ok()?;
    (v["type"] == "route").then(|| {
        (
            v["event"].as_str().unwrap_or_default().to_string(),
            v["outcome"].as_str().unwrap_or_default().to_string(),
            v["goal_id"].as_u64().unwrap_or_default(),
        )
    })
}

/// PIDs and stage names of the live children of `parent`.
fn stages(parent: u32) -> Vec<(u32, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        let rest = stat.rsplit(')').next().unwrap_or("");
        let f: Vec<&str> = rest.split_whitespace().collect();
        if f.len() > 1 && f[1].parse::<u32>().ok() == Some(parent) && f[0] != "Z" {
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            let name = cmd
                .split(|&b| b == 0)
                .nth(1)
                .map(|w| String::from_utf8_lossy(w).into_owned())
                .unwrap_or_default();
            out.push((pid, name));
        }
    }
    out.sort();
    out
}

/// VmRSS of `pid`, KiB.
fn rss_kib(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// Reads the run's stdout until a reached route event for goal `goal_id` arrives.
fn wait_reached(run: &mut Proc, goal_id: u64, what: &str) {
    let (lines, ok) = run.lines_until(Duration::from_secs(120), |l| {
        route_event(l).is_some_and(|(e, o, g)| {
            g == goal_id
                && o == "reached"
                && ["planned", "repaired", "retained"].contains(&e.as_str())
        })
    });
    assert!(
        ok,
        "{what}: no reached route: {lines:?}\n{}",
        run.stderr_text()
    );
}

#[test]
fn hostile_publishers_do_not_break_a_live_pipeline() {
    let _wd = Watchdog::new("hostile publishers", Duration::from_secs(400));
    let prefix = unique_prefix("hostile");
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
            "2,4,0",
            "--goal",
            "16,4",
            "--json",
            "--timeout-s",
            "300",
        ])
        .args(["--prefix", &prefix])
        .env("VCTP_LOG", "info")
        .spawn();
    let (lines, started) = run.lines_until(Duration::from_secs(60), |l| l.contains("\"run\""));
    assert!(started, "no run note: {lines:?}\n{}", run.stderr_text());
    let node = create_node("hostile-test", Some(&prefix)).unwrap();
    let mut points = PointsPublisher::create(&node, &SENSOR_POINTS).unwrap();
    let end = Instant::now() + Duration::from_secs(60);
    while points.subscriber_count() < 1 {
        assert!(Instant::now() < end, "the live mapper never subscribed");
        assert!(run.is_running(), "vctp run exited: {}", run.stderr_text());
        std::thread::sleep(Duration::from_millis(20));
    }
    let good = scan();
    points
        .publish_slice(header(1_000_000_000, good.len()), &good)
        .unwrap();
    // The run's own goal has goal_id 1 (the launcher's).
    wait_reached(&mut run, 1, "before");
    let kids = stages(run.pid());
    assert!(kids.len() >= 3, "stages: {kids:?}");
    let before: Vec<u64> = kids.iter().map(|(p, _)| rss_kib(*p)).collect();

    // The hostile phase.
    let mut poses = PosePublisher::create(&node).unwrap();
    let mut goals = GoalPublisher::create(&node).unwrap();
    let mut stamp = 2_000_000_000u64;
    let mut sent = [0u64; 6];
    let bad_value = |k: usize| match k % 3 {
        0 => f32::NAN,
        1 => f32::INFINITY,
        _ => 1.0e9,
    };
    // NaN / inf / 10⁹ m points in otherwise good samples.
    for k in 0..300 {
        stamp += 1_000_000;
        let mut pts = good.clone();
        for (i, p) in pts.iter_mut().enumerate().step_by(7) {
            p.x_m = bad_value(i + k);
            p.z_m = bad_value(i + k + 1);
        }
        points
            .publish_slice(header(stamp, pts.len()), &pts)
            .unwrap();
        sent[0] += 1;
    }
    // The maximum point count, all 10⁹ m away, as fast as it goes for 2 s.
    let far = vec![
        Point {
            x_m: 1.0e9,
            y_m: -1.0e9,
            z_m: 1.0e9,
            label: 1,
            reserved: 0,
        };
        MAX_POINTS_PER_SAMPLE
    ];
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(2) {
        stamp += 1_000_000;
        points
            .publish_slice(header(stamp, far.len()), &far)
            .unwrap();
        sent[1] += 1;
    }
    // Headers that lie (count, pose), and a 1 km sensor jump.
    for k in 0..200u64 {
        stamp += 1_000_000;
        let mut h = header(stamp, good.len());
        match k % 4 {
            0 => h.point_count = u32::MAX,
            1 => h.point_count += 1,
            2 => h.qw = f64::NAN,
            _ => h.pose_x_m += 1000.0,
        }
        points.publish_slice(h, &good).unwrap();
        sent[2] += 1;
    }
    // Poses 1 km away and back, at 10 kHz for 1 s; NaN poses among them.
    let t = Instant::now();
    let mut k = 0u64;
    while t.elapsed() < Duration::from_secs(1) {
        let x = if k % 2 == 0 { 1002.0 } else { 2.0 };
        let mut p = VehiclePose::new(x, 4.0, 0.0, 1.0, Direction::Forward);
        if k % 10 == 9 {
            p.y_m = f64::NAN;
        }
        poses.send(p).unwrap();
        sent[3] += 1;
        k += 1;
        std::thread::sleep(Duration::from_micros(100));
    }
    // Goals for another map, at a high rate.
    for k in 0..2000u64 {
        let mut g = goal_request(1000 + k, (2.0, 4.0, 0.0), (16.0, 4.0));
        g.map_id = 0xDEAD_BEEF_0000 + k;
        goals.send(g).unwrap();
        sent[4] += 1;
    }
    std::thread::sleep(Duration::from_millis(500));
    assert!(run.is_running(), "vctp run died: {}", run.stderr_text());
    let now = stages(run.pid());
    assert_eq!(
        now.iter().map(|(p, _)| *p).collect::<Vec<_>>(),
        kids.iter().map(|(p, _)| *p).collect::<Vec<_>>(),
        "a stage died or was restarted: {}",
        run.stderr_text()
    );
    let after: Vec<u64> = kids.iter().map(|(p, _)| rss_kib(*p)).collect();
    for (((_, name), b), a) in kids.iter().zip(&before).zip(&after) {
        eprintln!("{name}: VmRSS {b} KiB before, {a} KiB after the hostile phase");
        // Bounded: one maximum sample is 4 MiB; nothing may accumulate per sample.
        assert!(
            *a <= b * 2 + 64 * 1024,
            "{name}: VmRSS grew from {b} to {a} KiB"
        );
    }
    eprintln!("sent: bad-point samples {}, maximum samples {}, lying headers {}, poses {}, foreign goals {}", sent[0], sent[1], sent[2], sent[3], sent[4]);

    // Afterwards: a good scan and the vehicle back at the start give a reached
    // route for the run's own goal again.
    let t = Instant::now();
    let mut ok = false;
    while t.elapsed() < Duration::from_secs(60) && !ok {
        stamp += 1_000_000;
        points
            .publish_slice(header(stamp, good.len()), &good)
            .unwrap();
        poses
            .send(VehiclePose::new(2.0, 4.0, 0.0, 0.0, Direction::Stopped))
            .unwrap();
        while let Some(l) = run.recv_line(Duration::from_millis(100)) {
            if route_event(&l).is_some_and(|(e, o, g)| {
                g == 1
                    && o == "reached"
                    && ["planned", "repaired", "retained"].contains(&e.as_str())
            }) {
                ok = true;
            }
            if let Some((_, _, g)) = route_event(&l) {
                assert_eq!(g, 1, "a route for a foreign goal: {l}");
            }
        }
    }
    assert!(
        ok,
        "no reached route for goal 1 after the hostile phase\n{}",
        run.stderr_text()
    );
    let pid = iceoryx2_bb_posix::process::ProcessId::new(run.pid() as _);
    let _ = iceoryx2_bb_posix::process::Process::from_pid(pid)
        .send_signal(iceoryx2_bb_posix::signal::Signal::Interrupt);
    let status = run.wait_timeout(Duration::from_secs(30)).expect("no exit");
    let err = run.stderr_text();
    assert!(status.success(), "exit {status:?}: {err}");
    for needle in ["bad_samples", "pose_rejected", "rejected"] {
        assert!(
            err.contains(needle),
            "no {needle} counter in the logs:\n{err}"
        );
    }
    let counters: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("live mapper done") || l.contains("plannerd stopped"))
        .collect();
    eprintln!("{}", counters.join("\n"));
}
