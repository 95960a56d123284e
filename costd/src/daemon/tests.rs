//! In-process tests of the daemon loop over real iceoryx2 (unique prefix per test):
//! hostile shared-memory input is refused and counted, never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ipc_types::transport::{
    create_node, settings, unique_prefix, CostSubscriber, IncrementPublisher, IpcCleanup,
};
use ipc_types::{cost_flags, MapCell};
use terrain::scenario::{generate, Family};

use super::{run, CostdConfig};

/// A unique prefix (removed again on drop) and a daemon configuration on it that
/// ticks every 20 ms.
fn daemon_under_test(name: &str) -> (String, IpcCleanup, CostdConfig) {
    let prefix = unique_prefix(name);
    let cleanup = IpcCleanup::new(&prefix);
    let config = CostdConfig {
        prefix: Some(prefix.clone()),
        tick: Duration::from_millis(20),
        ..CostdConfig::default()
    };
    (prefix, cleanup, config)
}

#[test]
fn hostile_increments_are_counted_and_a_new_map_still_works() {
    let (prefix, _ipc, mut config) = daemon_under_test("hostile");
    config.snapshot_timeout = Duration::from_millis(100);
    let shutdown = AtomicBool::new(false);
    let scene = generate(Family::CrossSlope, 0).unwrap();
    let first = scene.increments[0].clone();
    std::thread::scope(|scope| {
        let daemon = scope.spawn(|| run(config, &shutdown));
        let node = create_node("t_hostile", Some(&prefix)).unwrap();
        let costs = CostSubscriber::create(&node, &settings::COST_UPDATES).unwrap();
        let mut publisher = IncrementPublisher::create(&node, &settings::MAP_INCREMENTS).unwrap();
        let end = Instant::now() + Duration::from_secs(20);
        while publisher.subscriber_count() < 1 && Instant::now() < end {
            std::thread::sleep(Duration::from_millis(10));
        }
        // 1: wrong schema version.
        let mut bad = first.header;
        bad.schema_version = 2;
        publisher.publish_slice(bad, &first.cells).unwrap();
        // 2: header announces more cells than the payload carries.
        let mut short = first.header;
        short.patch_h += 1;
        publisher.publish_slice(short, &first.cells).unwrap();
        // 3: a NaN confidence (the map refuses the patch atomically).
        let mut nan = first.cells.clone();
        nan[0] = MapCell {
            confidence: f32::NAN,
            flags: ipc_types::cell_flags::SURFACE_OBSERVED,
            ..nan[0]
        };
        publisher.publish_slice(first.header, &nan).unwrap();
        // 4: a valid NEW_MAP increment: applied although seq 1..3 were refused.
        publisher.publish_slice(first.header, &first.cells).unwrap();

        let mut full = None;
        while full.is_none() && Instant::now() < end {
            let _ = costs
                .listener()
                .timed_wait(|_| {}, Duration::from_millis(50));
            while let Some(s) = costs.receive().unwrap() {
                let h = *s.user_header();
                ipc_types::check::check_cost_update(&h, s.payload().len()).unwrap();
                full = Some(h);
            }
        }
        let h = full.expect("no cost update after the valid increment");
        assert_eq!(h.map_seq, 4);
        assert_eq!(
            h.flags & (cost_flags::FULL | cost_flags::RESET),
            cost_flags::FULL | cost_flags::RESET
        );
        assert_eq!(h.seq, 1);
        shutdown.store(true, Ordering::Relaxed);
        let summary = daemon.join().unwrap().unwrap();
        assert_eq!(summary.invalid, 3, "{summary:?}");
        assert_eq!(summary.increments, 1, "{summary:?}");
        assert_eq!(summary.updates, 1, "{summary:?}");
        // No snapshot server exists: every resync attempt failed, none crashed.
        assert!(summary.failed_resyncs >= 1, "{summary:?}");
    });
}

#[test]
fn shutdown_flag_stops_an_idle_daemon() {
    let (_prefix, _ipc, config) = daemon_under_test("idle");
    let shutdown = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let daemon = scope.spawn(|| run(config, &shutdown));
        std::thread::sleep(Duration::from_millis(200));
        shutdown.store(true, Ordering::Relaxed);
        let summary = daemon.join().unwrap().unwrap();
        assert_eq!(summary.updates, 0);
    });
}

/// Every key of the exit JSON goes out on `vctp/stage/counters` too, in the same order.
#[test]
fn the_live_counters_are_the_exit_counters() {
    use ipc_types::{CounterSource, StageCounters};
    let summary = super::CostdSummary::default();
    let mut out = StageCounters::new("costd", 1, 0);
    summary.write_counters(&mut out).unwrap();
    let live: Vec<String> = out.entries().map(|(n, _)| n).collect();
    let json = summary.to_json();
    let exit: Vec<String> = json
        .split('"')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    assert_eq!(live, exit);
}
