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
    // Each daemon's own counters (vctp/stage/counters), from the daemon's process.
    let pid_of = |name: &str| {
        v["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|n| n["name"] == name && n["state"] == "alive")
            .map(|n| n["pid"].clone())
            .unwrap()
    };
    let counters = v["counters"].as_array().unwrap();
    for (stage, names) in [
        ("costd", ["increments", "updates", "gaps", "resyncs"]),
        (
            "plannerd",
            ["goals", "cost_updates", "routes_published", "rejected"],
        ),
    ] {
        let c = counters
            .iter()
            .find(|c| c["stage"] == stage)
            .unwrap_or_else(|| panic!("no counters of {stage}: {v}"));
        assert_eq!(c["pid"], pid_of(stage), "{v}");
        assert_eq!(c["final"], false, "{v}");
        assert!(c["uptime_s"].as_f64().unwrap() > 0.0, "{v}");
        for n in names {
            assert_eq!(c["values"][n], 0, "{stage}.{n} (nothing was sent yet): {v}");
        }
    }
    assert_eq!(v["counters_refused"], 0, "{v}");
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

/// A hand-started pipeline on the hidden-object scenario (costd, plannerd, and a
/// replayer started after `before_replay` ran), with a goal sent to plannerd.
/// (Fields drop in order: the processes first, the prefix's files last.)
struct HiddenObjectRun {
    /// The goal's client, kept for the run: its publisher holds the goal's history
    /// (delivered to a plannerd it reached late when pumped).
    client: vctp_tests::pipeline::Client,
    _replayer: vctp_tests::Proc,
    _daemons: (vctp_tests::Proc, vctp_tests::Proc),
    _dir: vctp_tests::ScratchDir,
    _ipc: IpcCleanup,
    /// The recording's increments.
    increments: u64,
}

impl HiddenObjectRun {
    fn start(prefix: &str, before_replay: impl FnOnce()) -> Self {
        use terrain::scenario::Family;
        use vctp_tests::pipeline::{replayer, write_scenario, Client};
        let ipc = IpcCleanup::new(prefix);
        let dir = vctp_tests::ScratchDir::new(prefix);
        let map = dir.join("hidden-object-0.mcap");
        let info = write_scenario(Family::HiddenObject, 0, &map);
        let increments = terrain::recording::read_recording(&map)
            .unwrap()
            .increments
            .len() as u64;
        let daemons = start_daemons(prefix, &[]);
        before_replay();
        let mut client = Client::new(prefix);
        client.send_goal(1, &info);
        let replayer = replayer(prefix, &map, 0.0).spawn();
        Self {
            client,
            _replayer: replayer,
            _daemons: daemons,
            _dir: dir,
            _ipc: ipc,
            increments,
        }
    }
}

/// `vctp watch`: the cost updates and route events of a hand-started pipeline, one
/// JSON line each, until `--count` messages.
#[test]
fn watch_prints_the_streams_of_a_pipeline() {
    let _wd = Watchdog::new("watch", Duration::from_secs(120));
    let prefix = unique_prefix("watch");
    let mut watch = None;
    let _run = HiddenObjectRun::start(&prefix, || {
        watch = Some(
            ProcBuilder::new("vctp watch", bin("vctp"))
                .args(["watch", "--prefix", &prefix, "--count", "5", "--json"])
                .args(["--timeout-s", "60"])
                .spawn(),
        );
    });
    let mut watch = watch.unwrap();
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

/// Counters of a running pipeline through `vctp status --json`: the replayer's
/// published increments reach costd's applied ones, and plannerd counts its goal,
/// all while the stages keep running (the counters are live, not only at exit).
#[test]
fn status_shows_the_live_counters_of_each_stage() {
    let _wd = Watchdog::new("status_counters", Duration::from_secs(120));
    let prefix = unique_prefix("status_counters");
    let mut run = HiddenObjectRun::start(&prefix, || {});
    let total = run.increments;
    let value = |v: &serde_json::Value, stage: &str, name: &str| {
        v["counters"]
            .as_array()
            .and_then(|a| a.iter().find(|c| c["stage"] == stage))
            .and_then(|c| c["values"][name].as_u64())
    };
    let end = Instant::now() + Duration::from_secs(60);
    let last = loop {
        let mut status = ProcBuilder::new("vctp status", bin("vctp"))
            .args(["status", "--prefix", &prefix, "--window-s", "0.2", "--json"])
            .spawn();
        status.expect_success(Duration::from_secs(30));
        let v: serde_json::Value =
            serde_json::from_str(&status.all_lines(Duration::from_secs(2)).join("\n")).unwrap();
        let done = value(&v, "replayer", "published") == Some(total)
            && value(&v, "costd", "increments") == Some(total)
            && value(&v, "plannerd", "goals") == Some(1)
            && value(&v, "plannerd", "routes_published").is_some_and(|n| n >= 1);
        if done || Instant::now() > end {
            break v;
        }
        // Pumping updates the goal publisher's connections, as every client does.
        run.client.pump(Duration::from_millis(200));
    };
    assert_eq!(value(&last, "replayer", "published"), Some(total), "{last}");
    assert_eq!(value(&last, "replayer", "total"), Some(total), "{last}");
    assert_eq!(value(&last, "costd", "increments"), Some(total), "{last}");
    assert_eq!(value(&last, "costd", "gaps"), Some(0), "{last}");
    assert_eq!(value(&last, "costd", "invalid"), Some(0), "{last}");
    assert_eq!(value(&last, "plannerd", "goals"), Some(1), "{last}");
    assert!(
        value(&last, "plannerd", "routes_published").is_some_and(|n| n >= 1),
        "{last}"
    );
    assert!(last["counters"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["final"] == false));
}
