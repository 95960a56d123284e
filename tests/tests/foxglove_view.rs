//! The Foxglove view end to end: `vctp demo --foxglove 127.0.0.1:<port> --record
//! OUT.mcap` starts the view stage (`vctp foxglove`) beside the pipeline; a Python
//! WebSocket client (`tests/python/foxglove_client.py`, written from the protocol,
//! not from the Rust SDK; it offers `foxglove.websocket.v1` and its current name
//! `foxglove.sdk.v1`, and the SDK's server negotiates the latter) gets
//! the advertised channels and grids and scene updates that validate against the
//! advertised schemas; after the demo, every Foxglove message of the recording
//! validates against the official JSON schemas stored in `docs/foxglove-schemas/`
//! (`tests/python/validate_foxglove_mcap.py`, Python `mcap` + `jsonschema`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::net::TcpListener;
use std::path::PathBuf;
use std::time::Duration;
use vctp_tests::{bin, unique_prefix, ProcBuilder, ScratchDir, Watchdog};

const GRID_TOPICS: [&str; 5] = [
    "/vctp/map/support_elevation",
    "/vctp/map/surface",
    "/vctp/map/confidence",
    "/vctp/map/obstruction",
    "/vctp/cost/k",
];
const SCENE_TOPICS: [&str; 3] = [
    "/vctp/scene/route",
    "/vctp/scene/vehicle",
    "/vctp/scene/obstruction",
];

fn repo_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel)
}

fn free_port() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").expect("a free port");
    l.local_addr().expect("local address").port()
}

/// Waits (up to 5 s) until the process's stderr contains `needle` (its reader
/// thread may still be copying the last lines after the exit).
fn stderr_contains(p: &vctp_tests::Proc, needle: &str) -> bool {
    for _ in 0..100 {
        if p.stderr_text().contains(needle) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

fn json_line(lines: &[String]) -> Value {
    lines
        .iter()
        .rev()
        .find_map(|l| serde_json::from_str::<Value>(l).ok())
        .unwrap_or_else(|| panic!("no JSON line in {lines:?}"))
}

#[test]
fn demo_serves_a_foxglove_websocket_and_records_valid_mcap() {
    let _wd = Watchdog::new("foxglove_view", Duration::from_secs(240));
    let python = vctp_tests::python_env::python();
    let dir = ScratchDir::new(&unique_prefix("fox"));
    let record = dir.join("view.mcap");
    let addr = format!("127.0.0.1:{}", free_port());
    let schemas = repo_path("docs/foxglove-schemas");
    let mut demo = ProcBuilder::new("vctp demo --foxglove", bin("vctp"))
        .args([
            "demo",
            "--json",
            "--time-scale",
            "2",
            "--foxglove",
            &addr,
            "--record",
        ])
        .arg(record.as_os_str())
        .spawn();
    let mut client = ProcBuilder::new("foxglove_client.py", &python)
        .arg(repo_path("tests/python/foxglove_client.py").as_os_str())
        .args(["--url", &format!("ws://{addr}"), "--timeout", "90"])
        .arg("--schemas")
        .arg(schemas.as_os_str())
        .spawn();
    client.expect_success(Duration::from_secs(120));
    let live = json_line(&client.all_lines(Duration::from_secs(5)));
    // Protocol v1 under its current name: the Foxglove SDK's server (0.25 and later)
    // accepts only `foxglove.sdk.v1` / `foxglove.sdk.v1.1`.
    assert_eq!(live["subprotocol"], "foxglove.sdk.v1", "{live}");
    assert_eq!(live["server_name"], "vctp");
    let channels = live["channels"].as_object().expect("channels");
    for t in GRID_TOPICS {
        assert_eq!(channels[t]["schemaName"], "foxglove.Grid", "{t}: {live}");
        assert_eq!(channels[t]["encoding"], "json");
        assert_eq!(channels[t]["schemaEncoding"], "jsonschema");
    }
    for t in SCENE_TOPICS {
        assert_eq!(
            channels[t]["schemaName"], "foxglove.SceneUpdate",
            "{t}: {live}"
        );
    }
    assert!(
        live["grids"].as_u64() >= Some(1) && live["scenes"].as_u64() >= Some(1),
        "{live}"
    );
    assert_eq!(live["errors"], serde_json::json!([]), "{live}");

    demo.expect_success(Duration::from_secs(150));
    let lines = demo.all_lines(Duration::from_secs(5));
    assert!(
        lines
            .iter()
            .any(|l| l.contains("\"foxglove\"") && l.contains(&addr)),
        "the timeline names the view's address: {lines:?}"
    );
    let out = std::process::Command::new(&python)
        .arg(repo_path("tests/python/validate_foxglove_mcap.py"))
        .arg(&record)
        .arg("--schemas")
        .arg(&schemas)
        .output()
        .expect("run the validator");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: Value = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| {
        panic!(
            "validator output is not JSON ({e}): {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert!(out.status.success(), "invalid recording: {report}");
    for t in GRID_TOPICS.iter().chain(SCENE_TOPICS.iter()) {
        assert!(
            report["messages"][t].as_u64() >= Some(1),
            "{t} not recorded: {report}"
        );
    }
    // The recording ends on the demo's story: the repaired route (driven to the
    // goal: `arrived`), the simulated vehicle drawn from its own poses, and the
    // revealed obstruction.
    let last = &report["last"];
    let route = &last["/vctp/scene/route"][0];
    let event = route["metadata"]["event"].as_str().unwrap_or("");
    assert!(event == "repaired" || event == "arrived", "{report}");
    assert_eq!(
        last["/vctp/scene/vehicle"][0]["metadata"]["source"], "pose",
        "{report}"
    );
    let obstruction = &last["/vctp/scene/obstruction"][0]["metadata"];
    let revealed: u64 = obstruction["revealed_cells"]
        .as_str()
        .unwrap_or("0")
        .parse()
        .unwrap_or(0);
    assert!(revealed > 0, "no revealed obstruction: {report}");
    assert_eq!(last["/vctp/scene/vehicle"][0]["lines"], 2, "{report}");
}

#[test]
fn the_view_stage_refuses_what_it_cannot_do() {
    let _wd = Watchdog::new("foxglove_args", Duration::from_secs(60));
    let mut p = ProcBuilder::new("vctp foxglove", bin("vctp"))
        .args(["foxglove", "--prefix", &unique_prefix("foxargs")])
        .spawn();
    let status = p.wait_timeout(Duration::from_secs(30)).expect("exits");
    assert!(!status.success());
    assert!(stderr_contains(&p, "nothing to do"), "{}", p.stderr_text());
    let mut p = ProcBuilder::new("vctp demo --foxglove name", bin("vctp"))
        .args(["demo", "--foxglove", "localhost:8765"])
        .spawn();
    let status = p.wait_timeout(Duration::from_secs(30)).expect("exits");
    assert_eq!(status.code(), Some(2), "{}", p.stderr_text());
    assert!(stderr_contains(&p, "IP:PORT"), "{}", p.stderr_text());
}
