//! Cross-process: a recording replayed through replayer → costd → plannerd (real
//! binaries, unique prefix) yields the offline field (`costd::Compiler::full`) and
//! the offline route, and a second run gives the same route stream.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::transport::RouteSeen;
use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::{
    offline, replayer, route_stream_bytes, same_route, start_daemons, write_scenario, Client,
};
use vctp_tests::{unique_prefix, IpcCleanup, ScratchDir, Watchdog};

/// Runs the pipeline once; returns the route stream and costd's final field.
fn run_once(
    path: &std::path::Path,
    info: &terrain::ScenarioInfo,
    n: u64,
) -> (Vec<RouteSeen>, costd::QueryField) {
    let prefix = unique_prefix("replay");
    let _ipc = IpcCleanup::new(&prefix);
    let (_costd, mut plannerd) = start_daemons(&prefix, &[]);
    let mut client = Client::new(&prefix);
    client.send_goal(1, info);
    let mut replay = replayer(&prefix, path, 4.0).spawn();
    client.pump_until(
        "the route answering the last increment",
        Duration::from_secs(120),
        |c| {
            c.routes.iter().any(|r| {
                r.header.map_seq >= n && r.header.event != ipc_types::RouteEvent::Withdrawn.code()
            })
        },
    );
    // Anything still in flight (there should be nothing more).
    client.pump(Duration::from_millis(300));
    let (h, field) = client.cost_snapshot();
    assert_eq!(h.map_seq, n, "costd's snapshot reflects every increment");
    assert!(plannerd.is_running(), "plannerd kept running");
    assert!(
        replay.is_running(),
        "the replayer serves snapshots until stopped"
    );
    (client.routes, field)
}

#[test]
fn replay_matches_offline_and_is_deterministic() {
    let _wd = Watchdog::new(
        "replay_matches_offline_and_is_deterministic",
        Duration::from_secs(300),
    );
    let dir = ScratchDir::new(&unique_prefix("replay"));
    let path = dir.join("hidden-object-0.mcap");
    let info = write_scenario(Family::HiddenObject, 0, &path);
    let off = offline(&path);
    let n = off.increments as u64;

    let (routes, field) = run_once(&path, &info, n);
    assert!(
        field.bit_equal(&off.field),
        "the pipeline's final field differs from Compiler::full of the recording"
    );
    let events: Vec<u32> = routes.iter().map(|r| r.header.event).collect();
    use ipc_types::RouteEvent as E;
    assert_eq!(
        events.first(),
        Some(&E::Planned.code()),
        "events {events:?}"
    );
    assert!(
        events.contains(&E::Withdrawn.code()),
        "the block withdraws the route: {events:?}"
    );
    let last = routes
        .iter()
        .rev()
        .find(|r| !r.samples.is_empty())
        .expect("a final route");
    assert_eq!(last.header.event, E::Repaired.code(), "events {events:?}");
    assert_eq!(last.header.map_seq, n);
    assert!(
        same_route(&last.samples, &off.plan),
        "the repaired route differs from the offline plan on the final map \
         ({} samples, L {:.3} m vs offline {:?})",
        last.samples.len(),
        last.header.length_m,
        off.plan
            .route
            .as_ref()
            .map(|r| (r.samples.len(), r.length_m))
    );
    // Every route message reflects a cost update and names the goal.
    assert!(routes
        .iter()
        .all(|r| r.header.goal_id == 1 && r.header.cost_seq >= 1));

    let (routes2, field2) = run_once(&path, &info, n);
    assert!(field2.bit_equal(&field));
    assert_eq!(
        route_stream_bytes(&routes),
        route_stream_bytes(&routes2),
        "two runs of the same recording gave different route streams"
    );
}
