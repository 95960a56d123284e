//! Cross-process: a stage killed with SIGKILL again and again, more often than
//! `vctp/stage/counters` has publisher slots (16), still starts and publishes its
//! counters each time: dead stages' ports are cleaned up (a new stage does it when
//! it creates its counters publisher, and every daemon on its liveness tick removes
//! the dead nodes of its services; either suffices here).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::transport::{create_node, CountersSubscriber, STAGE_COUNTERS};
use std::time::{Duration, Instant};
use vctp_tests::pipeline::plannerd;
use vctp_tests::{unique_prefix, IpcCleanup, Watchdog};

#[test]
fn a_stage_killed_more_often_than_there_are_slots_still_publishes_counters() {
    let _wd = Watchdog::new("counters_restarts", Duration::from_secs(300));
    let prefix = unique_prefix("counters_restarts");
    let _ipc = IpcCleanup::new(&prefix);
    let node = create_node("vctp-test-monitor", Some(&prefix)).unwrap();
    let monitor = CountersSubscriber::create(&node).unwrap();
    let rounds = STAGE_COUNTERS.max_publishers + 2;
    for round in 0..=rounds {
        let mut stage = plannerd(&prefix).spawn();
        let pid = stage.pid();
        let end = Instant::now() + Duration::from_secs(30);
        loop {
            let seen = monitor.take_all().unwrap();
            if seen
                .iter()
                .any(|c| c.pid == pid && c.stage_name() == "plannerd")
            {
                break;
            }
            assert!(
                stage.wait_timeout(Duration::from_millis(20)).is_none(),
                "round {round}: plannerd exited: {}",
                stage.stderr_text()
            );
            assert!(
                Instant::now() < end,
                "round {round}: no counters from plannerd pid {pid}"
            );
        }
        if round < rounds {
            stage.kill9();
        }
    }
}
