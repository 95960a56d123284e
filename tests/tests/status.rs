//! `vctp status`: the nodes, services and stream rates of a running pipeline, and
//! a clear failure when nothing runs under the prefix.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::transport::{create_node, PosePublisher};
use ipc_types::{Direction, VehiclePose};
use std::time::{Duration, Instant};
use vctp_tests::pipeline::start_daemons;
use vctp_tests::{bin, unique_prefix, IpcCleanup, ProcBuilder, Watchdog};

#[test]
fn status_lists_the_stages_services_and_rates_of_a_pipeline() {
    let _wd = Watchdog::new("status", Duration::from_secs(120));
    let prefix = unique_prefix("status");
    let _ipc = IpcCleanup::new(&prefix);
    let (_costd, _plannerd) = start_daemons(&prefix, &[]);
    // A localiser publishing poses at about 50 Hz while status watches.
    let node = create_node("vctp-test-localiser", Some(&prefix)).unwrap();
    let mut poses = PosePublisher::create(&node).unwrap();
    // Wait until both daemons have their services up (their nodes come first).
    let end = Instant::now() + Duration::from_secs(20);
    let up = || {
        let s = ipc_types::transport::list_services(Some(&prefix)).unwrap();
        ["vctp/cost/updates", "vctp/plan/routes", "vctp/plan/goals"]
            .iter()
            .all(|n| s.iter().any(|x| x.name == *n))
    };
    while !up() {
        assert!(Instant::now() < end, "the daemons did not come up");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut status = ProcBuilder::new("vctp status", bin("vctp"))
        .args(["status", "--prefix", &prefix, "--window-s", "1.5", "--json"])
        .spawn();
    let mut x = 0.0;
    while status.wait_timeout(Duration::from_millis(20)).is_none() {
        x += 0.02;
        poses
            .send(VehiclePose::new(x, 1.0, 0.0, 0.0, Direction::Stopped))
            .unwrap();
    }
    status.expect_success(Duration::from_secs(1));
    let line = status.all_lines(Duration::from_secs(2)).join("\n");
    let v: serde_json::Value = serde_json::from_str(&line).expect("one JSON object");
    let names: Vec<&str> = v["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|n| n["state"] == "alive")
        .filter_map(|n| n["name"].as_str())
        .collect();
    for stage in ["costd", "plannerd", "vctp-test-localiser"] {
        assert!(names.contains(&stage), "{stage} not listed alive: {v}");
    }
    let services: Vec<&str> = v["services"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|s| s["name"].as_str())
        .collect();
    for s in [
        "vctp/map/increments",
        "vctp/cost/updates",
        "vctp/plan/goals",
        "vctp/plan/routes",
    ] {
        assert!(services.contains(&s), "{s} not listed: {v}");
    }
    let poses_seen = v["streams"]["vehicle_poses"]["messages"].as_u64().unwrap();
    assert!(poses_seen > 0, "{v}");
    assert!(
        v["streams"]["vehicle_poses"]["rate_hz"].as_f64().unwrap() > 0.0,
        "{v}"
    );
    assert!(
        v["streams"]["vehicle_poses"]["newest"].as_str().is_some(),
        "{v}"
    );
    assert_eq!(v["streams"]["routes"]["messages"], 0, "{v}");
}

#[test]
fn status_of_an_empty_prefix_says_so_and_fails() {
    let prefix = unique_prefix("status_none");
    let mut p = ProcBuilder::new("vctp status", bin("vctp"))
        .args(["status", "--prefix", &prefix])
        .spawn();
    let code = p
        .wait_timeout(Duration::from_secs(30))
        .expect("exits")
        .code();
    assert_eq!(code, Some(1));
    assert!(
        p.stderr_text()
            .contains("no live iceoryx2 node under prefix"),
        "{}",
        p.stderr_text()
    );
}

/// `vctp watch`: the cost updates and route events of a hand-started pipeline, one
/// JSON line each, until `--count` messages.
#[test]
fn watch_prints_the_streams_of_a_pipeline() {
    use terrain::scenario::Family;
    use vctp_tests::pipeline::{replayer, write_scenario, Client};
    let _wd = Watchdog::new("watch", Duration::from_secs(120));
    let prefix = unique_prefix("watch");
    let _ipc = IpcCleanup::new(&prefix);
    let dir = vctp_tests::ScratchDir::new(&prefix);
    let map = dir.join("hidden-object-0.mcap");
    let info = write_scenario(Family::HiddenObject, 0, &map);
    let (_costd, _plannerd) = start_daemons(&prefix, &[]);
    let mut watch = ProcBuilder::new("vctp watch", bin("vctp"))
        .args(["watch", "--prefix", &prefix, "--count", "5", "--json"])
        .args(["--timeout-s", "60"])
        .spawn();
    let mut client = Client::new(&prefix);
    client.send_goal(1, &info);
    let _replayer = replayer(&prefix, &map, 0.0).spawn();
    watch.expect_success(Duration::from_secs(90));
    let lines = vctp_tests::json_lines(&watch.all_lines(Duration::from_secs(2)));
    assert!(lines.len() >= 5, "{lines:?}");
    assert!(lines.iter().any(|l| l["type"] == "cost"), "{lines:?}");
    assert!(
        lines
            .iter()
            .all(|l| l["type"] == "cost" || l["type"] == "route"),
        "{lines:?}"
    );
}
