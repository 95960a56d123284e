//! `vctp run --stage NAME='COMMAND …'`: a program of one's own in place of a
//! stage, started with `--prefix P` appended and `VCTP_PREFIX=P` set, supervised
//! like the stage it replaces (docs/deploy.md "Swapping a stage").
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::write_scenario;
use vctp_tests::{bin, json_lines, unique_prefix, ProcBuilder, ScratchDir, Watchdog};

/// The hidden-object run with costd replaced by the standalone `costd` program
/// and plannerd by a shell that starts the standalone `plannerd` with the prefix
/// from `VCTP_PREFIX` (the appended `--prefix P` are the shell's `$1 $2`, unused):
/// the route is planned, withdrawn when the object is revealed, repaired from the
/// vehicle's pose, and the vehicle arrives.
#[test]
fn swapped_costd_and_plannerd_reach_and_repair_on_the_hidden_object() {
    let _wd = Watchdog::new("stage swap", Duration::from_secs(240));
    let dir = ScratchDir::new(&unique_prefix("swap"));
    let map = dir.join("hidden-object-0.mcap");
    write_scenario(Family::HiddenObject, 0, &map);
    let costd = format!("costd={} --policy A --method vctp", bin("costd").display());
    let plannerd = format!(
        "plannerd=sh -c 'exec \"$0\" --policy A --prefix \"$VCTP_PREFIX\"' {}",
        bin("plannerd").display()
    );
    let mut p = ProcBuilder::new("vctp run --stage", bin("vctp"))
        .arg("run")
        .arg("--map")
        .arg(map.as_os_str())
        .args(["--rate", "4", "--vehicle-sim", "--time-scale", "5"])
        .args(["--sensor-range-m", "12", "--json"])
        .args(["--stage", &costd, "--stage", &plannerd])
        .spawn();
    p.expect_success(Duration::from_secs(200));
    let v = json_lines(&p.all_lines(Duration::from_secs(5)));
    let notes: Vec<String> = v
        .iter()
        .filter(|x| x["type"] == "note" || x["kind"] == "stage")
        .map(|x| x.to_string())
        .collect();
    assert!(
        notes.iter().any(|n| n.contains("in place of vctp's own")),
        "{notes:?}"
    );
    let summary = v.iter().find(|x| x["type"] == "summary").expect("summary");
    let events = &summary["route_events"];
    assert!(events["planned"].as_u64().unwrap_or(0) >= 1, "{summary}");
    assert!(events["withdrawn"].as_u64().unwrap_or(0) >= 1, "{summary}");
    assert_eq!(events["repaired"], events["withdrawn"], "{summary}");
    assert_eq!(events["arrived"], 1, "{summary}");
    assert_eq!(summary["stage_crashes"], 0, "{summary}");
}

/// A foreign stage that refuses to start ends the run at once, naming the stage
/// and its last log line; a program that does not exist is named; a command for
/// a stage the run does not start, or an unknown stage, is refused.
#[test]
fn a_failing_or_misnamed_foreign_stage_is_reported() {
    let _wd = Watchdog::new("stage swap errors", Duration::from_secs(120));
    let dir = ScratchDir::new(&unique_prefix("swaperr"));
    let map = dir.join("hidden-object-0.mcap");
    write_scenario(Family::HiddenObject, 0, &map);
    let run = |stage: &str| {
        let mut p = ProcBuilder::new("vctp run --stage", bin("vctp"))
            .arg("run")
            .arg("--map")
            .arg(map.as_os_str())
            .args(["--rate", "0", "--timeout-s", "60", "--stage", stage])
            .spawn();
        let status = p.wait_timeout(Duration::from_secs(90)).expect("exits");
        (status, p.stderr_text())
    };
    let (status, err) = run("costd=sh -c 'echo my costd cannot read its config >&2; exit 3'");
    assert!(!status.success());
    assert!(
        err.contains("costd") && err.contains("my costd cannot read its config"),
        "{err}"
    );
    let (status, err) = run("plannerd=/nonexistent/my-planner --fast");
    assert!(!status.success());
    assert!(
        err.contains("cannot start plannerd") && err.contains("/nonexistent/my-planner"),
        "{err}"
    );
    let (status, err) = run("mapper=./my-mapper");
    assert!(!status.success());
    assert!(err.contains("starts no mapper"), "{err}");
    let (status, err) = run("planner=./x");
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("no stage is called `planner`"), "{err}");
}

/// The reference foreign plannerd (tests/python/ref_plannerd.py, grid A* written
/// from docs/ipc.md) in place of plannerd: `vctp run` ends with a reached route on
/// the final map (exit 0), and the replayer does not wait for the foreign planner
/// to subscribe to increments.
#[test]
fn the_python_plannerd_swapped_in_reaches_the_goal() {
    let _wd = Watchdog::new("stage swap python", Duration::from_secs(240));
    let dir = ScratchDir::new(&unique_prefix("swappy"));
    let map = dir.join("hidden-object-0.mcap");
    write_scenario(Family::HiddenObject, 0, &map);
    let n = terrain::recording::read_recording(&map)
        .expect("recording")
        .increments
        .len();
    let python = vctp_tests::python_env::python();
    let plannerd = format!(
        "plannerd={} {}/python/ref_plannerd.py",
        python.display(),
        env!("CARGO_MANIFEST_DIR")
    );
    let mut p = ProcBuilder::new("vctp run --stage python", bin("vctp"))
        .arg("run")
        .arg("--map")
        .arg(map.as_os_str())
        .args(["--rate", "4", "--json", "--stage", &plannerd])
        .spawn();
    p.expect_success(Duration::from_secs(200));
    let v = json_lines(&p.all_lines(Duration::from_secs(5)));
    let summary = v.iter().find(|x| x["type"] == "summary").expect("summary");
    assert!(
        summary["route_events"]["planned"].as_u64().unwrap_or(0) >= 1,
        "{summary}"
    );
    let last = v
        .iter()
        .rev()
        .find(|x| x["type"] == "route")
        .expect("a route event");
    assert_eq!(last["outcome"], "reached", "{last}");
    assert_eq!(last["map_seq"], n, "{last}");
}

/// The reference foreign costd (tests/python/ref_costd.py, a numpy cost model of
/// its own written from docs/ipc.md) in place of costd, with the project's plannerd
/// and a simulated vehicle whose sensors reveal the parked vehicle: planned,
/// withdrawn, repaired from the vehicle's pose, arrived.
#[test]
fn the_python_costd_swapped_in_reaches_and_repairs() {
    let _wd = Watchdog::new("stage swap python costd", Duration::from_secs(240));
    let dir = ScratchDir::new(&unique_prefix("swappyc"));
    let map = dir.join("hidden-object-0.mcap");
    write_scenario(Family::HiddenObject, 0, &map);
    let costd = format!(
        "costd={} {}/python/ref_costd.py",
        vctp_tests::python_env::python().display(),
        env!("CARGO_MANIFEST_DIR")
    );
    let mut p = ProcBuilder::new("vctp run --stage python costd", bin("vctp"))
        .arg("run")
        .arg("--map")
        .arg(map.as_os_str())
        .args(["--rate", "4", "--vehicle-sim", "--time-scale", "5"])
        .args(["--sensor-range-m", "8", "--json", "--stage", &costd])
        .spawn();
    p.expect_success(Duration::from_secs(200));
    let v = json_lines(&p.all_lines(Duration::from_secs(5)));
    let summary = v.iter().find(|x| x["type"] == "summary").expect("summary");
    let events = &summary["route_events"];
    assert!(events["withdrawn"].as_u64().unwrap_or(0) >= 1, "{summary}");
    assert_eq!(events["repaired"], events["withdrawn"], "{summary}");
    assert_eq!(events["arrived"], 1, "{summary}");
}
