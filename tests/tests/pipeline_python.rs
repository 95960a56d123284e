//! Interop: a Python client using PyPI `iceoryx2==0.10.0`, written from
//! docs/ipc.md (`tests/python/iceoryx2_client.py`), sends a goal to the real
//! pipeline and receives the route events for it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::{replayer, start_daemons, write_scenario};
use vctp_tests::{unique_prefix, IpcCleanup, ProcBuilder, ScratchDir, Watchdog};

/// The interpreter of the test venv (created on first use, see `vctp_tests::python_env`).
fn python() -> PathBuf {
    vctp_tests::python_env::python()
}

fn require_iceoryx2() {
    let out = Command::new(python())
        .args(["-c", "import iceoryx2, sys; print(sys.version)"])
        .output();
    match out {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "the Python package iceoryx2 is missing from {} (see tests/python/requirements.txt)\n{}",
            python().display(),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("cannot run {} ({e})", python().display()),
    }
}

/// Runs the Python client (goal 7 on the hidden-object scenario, `extra` flags)
/// against the real stages until it exits 0; its route lines and the scenario.
fn run_client(tag: &str, extra: &[&str]) -> (Vec<serde_json::Value>, terrain::ScenarioInfo) {
    require_iceoryx2();
    let dir = ScratchDir::new(&unique_prefix(tag));
    let path = dir.join("hidden-object-0.mcap");
    let info = write_scenario(Family::HiddenObject, 0, &path);
    let prefix = unique_prefix(tag);
    let _ipc = IpcCleanup::new(&prefix);
    let (_costd, _plannerd) = start_daemons(&prefix, &[]);
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python/iceoryx2_client.py");
    let mut client = ProcBuilder::new("iceoryx2_client.py", python())
        .arg(script.as_os_str())
        .args(["--prefix", &prefix, "--goal-id", "7", "--timeout", "90"])
        .arg("--start")
        .arg(format!(
            "{},{},{}",
            info.start_x_m, info.start_y_m, info.start_psi_deg
        ))
        .arg("--goal")
        .arg(format!("{},{}", info.goal_x_m, info.goal_y_m))
        .args(extra.iter().copied())
        .spawn();
    let (first, sent) = client.lines_until(Duration::from_secs(30), |l| l.contains("goal_sent"));
    assert!(
        sent,
        "the client did not send its goal: {first:?}\n{}",
        client.stderr_text()
    );
    let _replay = replayer(&prefix, &path, 4.0).spawn();
    client.expect_success(Duration::from_secs(120));
    let lines = client.all_lines(Duration::from_secs(5));
    let records = lines
        .iter()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .collect();
    (records, info)
}

/// The route records among the client's output.
fn routes_of(records: &[serde_json::Value]) -> Vec<serde_json::Value> {
    records
        .iter()
        .filter(|v| v["type"] == "route")
        .cloned()
        .collect()
}

#[test]
fn python_client_gets_its_goal_planned() {
    let _wd = Watchdog::new("python_client", Duration::from_secs(180));
    let (records, info) = run_client("py", &["--min-counter-stages", "3"]);
    let routes = routes_of(&records);
    let planned = routes
        .iter()
        .find(|v| v["goal_id"] == 7 && v["event"] == "planned")
        .unwrap_or_else(|| panic!("no planned route for goal 7 in {routes:?}"));
    assert_eq!(planned["outcome"], "reached");
    // The element count comes from the iceoryx2 header (issue #1533), and equals
    // the header's sample_count.
    assert_eq!(planned["elements"], planned["sample_count"]);
    assert!(planned["sample_count"].as_u64().unwrap_or(0) > 10);
    let last = planned["last"].as_array().expect("route end point");
    let (x, y) = (last[0].as_f64().unwrap(), last[1].as_f64().unwrap());
    assert!(
        (x - info.goal_x_m).hypot(y - info.goal_y_m) <= 1.0 + 1e-9,
        "route ends at ({x}, {y}), not within 1 m of the goal"
    );
    // The stages' counters (docs/ipc.md §4.10), decoded by the Python mirror.
    assert!(
        !records.iter().any(|v| v["type"] == "counters_refused"),
        "{records:?}"
    );
    for (stage, key) in [("costd", "increments"), ("plannerd", "goals")] {
        let c = records
            .iter()
            .find(|v| v["type"] == "counters" && v["stage"] == stage)
            .unwrap_or_else(|| panic!("no counters of {stage} reached Python: {records:?}"));
        assert!(c["pid"].as_u64().unwrap() > 0, "{c}");
        let values = c["values"].as_object().unwrap();
        assert!(values.contains_key(key), "{c}");
        assert!(
            values.contains_key("rejected") || values.contains_key("invalid"),
            "{c}"
        );
    }
}

/// The client also publishes a vehicle pose (docs/ipc.md §4.9) 3.5 m beside the
/// planned route: plannerd withdraws the route and repairs from that pose.
#[test]
fn python_client_publishes_a_pose_and_the_repair_starts_there() {
    let _wd = Watchdog::new("python_pose", Duration::from_secs(180));
    let (records, _) = run_client("pypose", &["--pose", "8,8.5,0", "--until", "repaired"]);
    let routes = routes_of(&records);
    let events: Vec<&str> = routes.iter().filter_map(|v| v["event"].as_str()).collect();
    let w = events.iter().position(|e| *e == "withdrawn");
    let r = events.iter().position(|e| *e == "repaired");
    assert!(matches!((w, r), (Some(w), Some(r)) if w < r), "{events:?}");
    let repaired = routes.iter().find(|v| v["event"] == "repaired").unwrap();
    let first = repaired["first"].as_array().expect("route start");
    let (x, y) = (first[0].as_f64().unwrap(), first[1].as_f64().unwrap());
    assert!(
        (x - 8.0).hypot(y - 8.5) <= 0.05,
        "the repair begins at ({x}, {y}), not at the client's pose (8, 8.5)"
    );
}
