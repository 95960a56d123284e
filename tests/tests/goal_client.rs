//! `vctp goal` drives a standalone plannerd (issue 26 item 2): costd and plannerd
//! started by hand under a prefix, a replayer publishing a scenario, and `vctp goal
//! --prefix P --wait --json` as the only client — it sends the goal and prints the
//! planner's answer, with the exit code of its outcome class.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::{replayer, start_daemons, write_scenario};
use vctp_tests::{bin, unique_prefix, IpcCleanup, ProcBuilder, ScratchDir, Watchdog};

fn goal(prefix: &str, start: &str, goal: &str) -> (Option<i32>, Vec<Value>) {
    let mut p = ProcBuilder::new("vctp goal", bin("vctp"))
        .args(["goal", "--prefix", prefix, "--start", start, "--goal", goal])
        .args(["--wait", "--json", "--timeout-s", "60"])
        .spawn();
    let status = p
        .wait_timeout(Duration::from_secs(90))
        .expect("vctp goal finished");
    let lines = p
        .all_lines(Duration::from_secs(5))
        .iter()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .collect();
    (status.code(), lines)
}

#[test]
fn vctp_goal_drives_a_standalone_plannerd() {
    let _wd = Watchdog::new("vctp goal", Duration::from_secs(240));
    let dir = ScratchDir::new(&unique_prefix("goal-client"));
    let map = dir.join("cs.mcap");
    let info = write_scenario(Family::CrossSlope, 0, &map);
    let prefix = unique_prefix("goal");
    let _ipc = IpcCleanup::new(&prefix);
    let (_costd, _plannerd) = start_daemons(&prefix, &[]);
    // The replayer publishes the map and keeps serving snapshots (it ends with the
    // test, reaped when dropped).
    let _replay = replayer(&prefix, &map, 0.0).spawn();
    let start = format!(
        "{},{},{}",
        info.start_x_m, info.start_y_m, info.start_psi_deg
    );
    let target = format!("{},{}", info.goal_x_m, info.goal_y_m);
    let (code, events) = goal(&prefix, &start, &target);
    println!("vctp goal: exit {code:?}, events {events:?}");
    assert_eq!(code, Some(0), "{events:?}");
    let last = events.last().expect("a route event");
    assert_eq!(last["event"], "planned");
    assert_eq!(last["outcome"], "reached");
    assert!(last["length_m"].as_f64().unwrap() > 25.0, "{last}");
    // A goal off the map: answered, exit 3.
    let (code, events) = goal(&prefix, &start, "500,12");
    println!("vctp goal off the map: exit {code:?}, events {events:?}");
    assert_eq!(code, Some(3), "{events:?}");
    assert_eq!(events.last().unwrap()["outcome"], "goal_outside_map");
}

/// Without `--wait`, `vctp goal` must not leave before plannerd has taken the goal:
/// iceoryx2 drops a sample whose publisher left before the subscriber connected to
/// it (`ipc-types/tests/goal_delivery.rs`). Here the "plannerd" is this test's own
/// goal subscriber, which looks only 500 ms after the client sent (a busy planner)
/// and never answers: the client lingers (`--linger-s`) and the goal arrives. (The
/// client used to leave at once; a real plannerd then took 1 of 10 goals sent
/// 0.5 s apart.)
#[test]
fn vctp_goal_without_wait_stays_until_the_goal_is_taken() {
    use ipc_types::transport::{create_node, GoalSubscriber};
    let _wd = Watchdog::new("vctp goal, no wait", Duration::from_secs(120));
    let prefix = unique_prefix("goalnw");
    let _ipc = IpcCleanup::new(&prefix);
    let node = create_node("fake_plannerd", Some(&prefix)).unwrap();
    let goals = GoalSubscriber::create(&node).unwrap();
    let mut client = ProcBuilder::new("vctp goal", bin("vctp"))
        .args([
            "goal", "--prefix", &prefix, "--start", "1,2,0", "--goal", "9,2",
        ])
        .args(["--goal-id", "41", "--linger-s", "3", "--timeout-s", "60"])
        .spawn();
    // Wait for the send (its line on stdout), then look only 500 ms later.
    let (lines, sent) =
        client.lines_until(Duration::from_secs(60), |l| l.starts_with("sent goal 41"));
    assert!(sent, "vctp goal did not send: {lines:?}");
    std::thread::sleep(Duration::from_millis(500));
    let got = goals.take_all().unwrap();
    let status = client
        .wait_timeout(Duration::from_secs(30))
        .expect("vctp goal left");
    assert!(status.success(), "{status}");
    assert_eq!(got.len(), 1, "the goal was lost: {got:?}");
    assert_eq!(got[0].goal_id, 41);
}
