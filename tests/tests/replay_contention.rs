//! Cross-process (issue 24): two replays of one recording give identical route
//! streams under contention. plannerd is slowed (`--slow-ms 150` after each cost
//! update, against increments at 50 Hz: its 16-update subscriber buffer would
//! overflow after ≈ 0.3 s) and two CPU-hog threads compete with the stages; every
//! cost update must still be answered in order (plannerd's own cost queue,
//! `plannerd/src/daemon/cost_queue.rs`), so both runs answer the same cost seqs
//! with the same route events, byte for byte (timing fields zeroed).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::transport::RouteSeen;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::{
    costd, offline, plannerd, replayer, route_stream_bytes, write_scenario, Client,
};
use vctp_tests::{unique_prefix, IpcCleanup, ScratchDir, Watchdog};

/// Spins `n` threads until `stop` is set.
fn cpu_hogs<'s>(scope: &'s std::thread::Scope<'s, '_>, n: usize, stop: &'s AtomicBool) {
    for _ in 0..n {
        scope.spawn(move || {
            let mut x = 1u64;
            while !stop.load(Ordering::Relaxed) {
                for _ in 0..10_000 {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                }
                std::hint::black_box(x);
            }
        });
    }
}

/// One replay under contention: the route stream and costd's final field.
fn run_loaded(
    path: &std::path::Path,
    info: &terrain::ScenarioInfo,
    n: u64,
) -> (Vec<RouteSeen>, costd::QueryField) {
    let prefix = unique_prefix("contend");
    let _ipc = IpcCleanup::new(&prefix);
    let _costd = costd(&prefix, &[]).spawn();
    let mut planner = plannerd(&prefix).args(["--slow-ms", "150"]).spawn();
    let mut client = Client::new(&prefix);
    client.send_goal(1, info);
    let stop = AtomicBool::new(false);
    let out = std::thread::scope(|s| {
        cpu_hogs(s, 2, &stop);
        let _replay = replayer(&prefix, path, 50.0).spawn();
        client.pump_until(
            "the route answering the last increment",
            Duration::from_secs(180),
            |c| {
                c.routes.iter().any(|r| {
                    r.header.cost_seq >= n
                        && r.header.event != ipc_types::RouteEvent::Withdrawn.code()
                })
            },
        );
        stop.store(true, Ordering::Relaxed);
        client.pump(Duration::from_millis(500));
        client.cost_snapshot()
    });
    let (h, field) = out;
    assert_eq!(h.map_seq, n, "costd's snapshot reflects every increment");
    assert!(planner.is_running(), "plannerd kept running");
    let text = planner.terminate(Duration::from_secs(10));
    assert!(text.is_some());
    let log = planner.stderr_text();
    assert!(
        !log.contains("resync from snapshot"),
        "plannerd lost cost updates and resynced:\n{log}"
    );
    (client.routes, field)
}

#[test]
fn replays_under_contention_give_identical_route_streams() {
    let _wd = Watchdog::new("replay under contention", Duration::from_secs(600));
    let dir = ScratchDir::new(&unique_prefix("contend"));
    let path = dir.join("hidden-object-0.mcap");
    let info = write_scenario(Family::HiddenObject, 0, &path);
    let off = offline(&path);
    let n = off.increments as u64;
    let (a, field_a) = run_loaded(&path, &info, n);
    let (b, field_b) = run_loaded(&path, &info, n);
    assert!(field_a.bit_equal(&off.field) && field_b.bit_equal(&off.field));
    // Every cost update was answered (a route event carries its cost seq).
    for routes in [&a, &b] {
        let mut seqs: Vec<u64> = routes.iter().map(|r| r.header.cost_seq).collect();
        seqs.dedup();
        assert_eq!(
            seqs,
            (1..=n).collect::<Vec<_>>(),
            "cost updates answered out of order or not at all"
        );
    }
    assert_eq!(
        route_stream_bytes(&a),
        route_stream_bytes(&b),
        "two replays under contention gave different route streams"
    );
    eprintln!(
        "{} route events per run, identical; every one of {n} cost updates answered",
        a.len()
    );
}
