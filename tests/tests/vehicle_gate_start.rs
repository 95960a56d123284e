//! A gated map source and a simulated vehicle without a start pose, together
//! (issue 26: they used to wait for each other for ever): `replayer
//! --sensor-range-m` publishes what starts the map before any pose arrives
//! (mapper::daemon::gate), so plannerd plans, `sim-vehicle` without `--start`
//! places itself at the first route's start, and the rest of the recording is
//! revealed as it drives; it arrives.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::RouteEvent;
use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::{replayer, start_daemons, write_scenario, Client};
use vctp_tests::{bin, unique_prefix, IpcCleanup, ProcBuilder, ScratchDir, Watchdog};

#[test]
fn a_gated_replayer_and_a_vehicle_without_a_start_do_not_wait_for_each_other() {
    let _wd = Watchdog::new("gate and vehicle", Duration::from_secs(200));
    let prefix = unique_prefix("gate_start");
    let _ipc = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let map = dir.join("hidden-object-0.mcap");
    let info = write_scenario(Family::HiddenObject, 0, &map);
    let (_costd, _plannerd) = start_daemons(&prefix, &[]);
    let mut client = Client::new(&prefix);
    let _sim = ProcBuilder::new("sim-vehicle", bin("vctp"))
        .args(["sim-vehicle", "--prefix", &prefix, "--time-scale=5"])
        .env("VCTP_LOG", "info")
        .spawn();
    client.send_goal(1, &info);
    let _replayer = replayer(&prefix, &map, 4.0)
        .arg("--sensor-range-m=8")
        .spawn();
    let arrived = RouteEvent::Arrived.code();
    client.pump_until("the vehicle to arrive", Duration::from_secs(150), |c| {
        c.route_events().contains(&arrived)
    });
    let events = client.route_events();
    let first = events.first().copied();
    assert_eq!(first, Some(RouteEvent::Planned.code()), "{events:?}");
    // The object was revealed on the way (the gate followed the vehicle), and the
    // route repaired.
    assert!(
        events.contains(&RouteEvent::Withdrawn.code())
            && events.contains(&RouteEvent::Repaired.code()),
        "{events:?}"
    );
}
