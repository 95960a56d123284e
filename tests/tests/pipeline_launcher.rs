//! The user-facing launcher commands end to end: `vctp demo`, `vctp run` and
//! `vctp stress` start the stage processes themselves (siblings of `vctp`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::write_scenario;
use vctp_tests::{bin, json_lines, unique_prefix, IpcCleanup, ProcBuilder, ScratchDir, Watchdog};

#[test]
fn demo_shows_planned_withdrawn_repaired() {
    let _wd = Watchdog::new("demo", Duration::from_secs(180));
    let mut p = ProcBuilder::new("vctp demo", bin("vctp"))
        .args(["demo", "--rate", "4", "--time-scale", "5", "--json"])
        .spawn();
    p.expect_success(Duration::from_secs(150));
    let v = json_lines(&p.all_lines(Duration::from_secs(5)));
    let events: Vec<&str> = v
        .iter()
        .filter(|x| x["type"] == "route")
        .filter_map(|x| x["event"].as_str())
        .collect();
    let pos = |e: &str| events.iter().position(|x| *x == e);
    let (Some(a), Some(b), Some(c)) = (pos("planned"), pos("withdrawn"), pos("repaired")) else {
        panic!("events {events:?}");
    };
    assert!(a < b && b < c, "events out of order: {events:?}");
    let summary = v.iter().find(|x| x["type"] == "summary").expect("summary");
    // Every withdrawal is repaired. Usually once; the repair starts from the
    // simulated vehicle's pose at the withdrawal, which depends on the machine's load,
    // and a repaired route that passes close to the object may be withdrawn again
    // when a later increment reveals more of it (seen once under CI load).
    let repaired = summary["route_events"]["repaired"].as_u64().unwrap_or(0);
    assert!(repaired >= 1, "{summary}");
    assert_eq!(
        summary["route_events"]["withdrawn"].as_u64(),
        Some(repaired),
        "{summary}"
    );
    assert_eq!(summary["stage_crashes"], 0);
    // The simulated vehicle drove, repaired from its own pose and ended at the goal.
    let d = pos("arrived").expect("arrived");
    assert!(c < d, "events out of order: {events:?}");
    assert_eq!(summary["route_events"]["arrived"], 1);
    let vehicle = v.iter().find(|x| x["type"] == "vehicle").expect("vehicle");
    assert_eq!(vehicle["arrived"], 1);
    assert!(
        vehicle["final_goal_distance_m"].as_f64().unwrap() <= 1.0,
        "{vehicle}"
    );
    assert!(vehicle["distance_m"].as_f64().unwrap() > 25.0, "{vehicle}");
    let repair = &vehicle["repairs"][0];
    assert_eq!(repair["from_vehicle"], true, "{vehicle}");
    assert!(repair["from_start_m"].as_f64().unwrap() > 1.0, "{vehicle}");
}

#[test]
fn run_replays_a_recording_to_the_end() {
    let _wd = Watchdog::new("run", Duration::from_secs(180));
    let dir = ScratchDir::new(&unique_prefix("run"));
    let path = dir.join("surface-avoidance-0.mcap");
    write_scenario(Family::SurfaceAvoidance, 0, &path);
    let n = terrain::recording::read_recording(&path)
        .expect("recording")
        .increments
        .len();
    let mut p = ProcBuilder::new("vctp run", bin("vctp"))
        .arg("run")
        .arg("--map")
        .arg(path.as_os_str())
        .args(["--rate", "0", "--json"])
        .spawn();
    p.expect_success(Duration::from_secs(150));
    let v = json_lines(&p.all_lines(Duration::from_secs(5)));
    let summary = v.iter().find(|x| x["type"] == "summary").expect("summary");
    assert_eq!(summary["increments"], n);
    // The last cost update reflects the whole recording and a route answered it.
    let last_cost = v
        .iter()
        .filter(|x| x["type"] == "cost")
        .filter_map(|x| x["map_seq"].as_u64())
        .max();
    assert_eq!(last_cost, Some(n as u64));
    assert!(v
        .iter()
        .any(|x| x["type"] == "route" && x["map_seq"] == n && x["outcome"] == "reached"));
}

#[test]
fn stress_reports_latencies_for_every_increment() {
    let _wd = Watchdog::new("stress", Duration::from_secs(180));
    let mut p = ProcBuilder::new("vctp stress", bin("vctp"))
        .args(["stress", "--rate", "50", "--duration", "1", "--json"])
        .spawn();
    p.expect_success(Duration::from_secs(150));
    let v = json_lines(&p.all_lines(Duration::from_secs(5)));
    let r = v.first().expect("a JSON report");
    assert_eq!(r["increments_published"], 50);
    let costs = r["cost_updates"].as_u64().unwrap_or(0);
    let reflected = 50 - r["increments_not_reflected"].as_u64().unwrap_or(50);
    assert!(costs >= reflected && reflected > 0, "{r}");
    for stage in ["increment_to_cost", "cost_to_route", "end_to_end"] {
        assert!(
            r[stage]["n"].as_u64().unwrap_or(0) > 0,
            "no samples for {stage}: {r}"
        );
        let (p50, p99) = (r[stage]["p50_ms"].as_f64(), r[stage]["p99_ms"].as_f64());
        assert!(p50 <= p99, "{stage}: p50 {p50:?} > p99 {p99:?}");
    }
}

/// Processes whose command line mentions `needle`.
fn processes_mentioning(needle: &str) -> Vec<u32> {
    let mut out = Vec::new();
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in dir.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        if pid == std::process::id() {
            continue;
        }
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            if String::from_utf8_lossy(&cmd).contains(needle) {
                // Zombies have an empty cmdline; a listed process is alive.
                out.push(pid);
            }
        }
    }
    out
}

#[test]
fn sigterm_stops_run_and_its_stages() {
    let _wd = Watchdog::new("sigterm_run", Duration::from_secs(120));
    let dir = ScratchDir::new(&unique_prefix("term"));
    let path = dir.join("hidden-object-0.mcap");
    write_scenario(Family::HiddenObject, 0, &path);
    let prefix = unique_prefix("term");
    let _ipc = IpcCleanup::new(&prefix);
    let mut p = ProcBuilder::new("vctp run", bin("vctp"))
        .arg("run")
        .arg("--map")
        .arg(path.as_os_str())
        .args(["--rate", "0.1", "--prefix", &prefix])
        .spawn();
    // Wait until the first cost update is on the timeline: all stages are up.
    let (lines, ok) = p.lines_until(Duration::from_secs(60), |l| l.contains(" cost "));
    assert!(ok, "no cost update: {lines:?}\n{}", p.stderr_text());
    assert_eq!(
        processes_mentioning(&prefix).len(),
        4,
        "vctp and its three stage processes"
    );
    let status = p.terminate(Duration::from_secs(20)).expect("exit status");
    assert!(!status.success(), "an interrupted run reports failure");
    assert!(
        p.stderr_text().contains("interrupted"),
        "{}",
        p.stderr_text()
    );
    let left = processes_mentioning(&prefix);
    assert!(left.is_empty(), "stage processes left behind: {left:?}");
}
