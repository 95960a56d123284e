//! Cross-process: SIGKILL of one stage mid-stream, then a restart. The final field
//! and route still equal the offline results, and the other daemons kept running.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::RouteEvent;
use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::{offline, replayer, same_route, start_daemons, write_scenario, Client};
use vctp_tests::{unique_prefix, IpcCleanup, ScratchDir, Watchdog};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Victim {
    Costd,
    Plannerd,
    Replayer,
}

fn kill_and_restart(victim: Victim) {
    let name = format!("kill_{victim:?}");
    let _wd = Watchdog::new(&name, Duration::from_secs(240));
    let dir = ScratchDir::new(&unique_prefix(&name));
    let path = dir.join("hidden-object-1.mcap");
    let info = write_scenario(Family::HiddenObject, 1, &path);
    let off = offline(&path);
    let n = off.increments as u64;

    let prefix = unique_prefix(&name);
    let _ipc = IpcCleanup::new(&prefix);
    let (mut costd, mut plannerd) = start_daemons(&prefix, &[]);
    let mut client = Client::new(&prefix);
    client.send_goal(1, &info);
    // Recorded speed: 100 ms per increment leaves time to kill mid-stream.
    let mut replay = replayer(&prefix, &path, 1.0).spawn();
    let pids = (costd.pid(), plannerd.pid(), replay.pid());
    client.pump_until("increment 5 to be compiled", Duration::from_secs(60), |c| {
        c.saw_map_seq(5)
    });
    let victim_proc = match victim {
        Victim::Costd => &mut costd,
        Victim::Plannerd => &mut plannerd,
        Victim::Replayer => &mut replay,
    };
    victim_proc.kill9();
    let restarted = victim_proc.builder().spawn();
    match victim {
        Victim::Costd => costd = restarted,
        Victim::Plannerd => plannerd = restarted,
        Victim::Replayer => replay = restarted,
    }
    client.pump_until(
        "a route reflecting the last increment after the restart",
        Duration::from_secs(120),
        |c| {
            c.routes.iter().any(|r| {
                r.header.map_seq >= n
                    && r.header.event != RouteEvent::Withdrawn.code()
                    && r.header.event != RouteEvent::Retained.code()
            })
        },
    );
    client.pump(Duration::from_millis(300));

    // The restart really happened and was noticed downstream.
    let restarts_seen = match victim {
        Victim::Costd => client.costs.iter().filter(|c| c.header.seq == 1).count(),
        Victim::Plannerd => client.routes.iter().filter(|r| r.header.seq == 1).count(),
        Victim::Replayer => client
            .costs
            .iter()
            .filter(|c| c.header.map_seq == 1)
            .count(),
    };
    assert!(
        restarts_seen >= 2,
        "no second stream start observed after restarting {victim:?}"
    );
    // The others kept running (same processes, still alive).
    if victim != Victim::Costd {
        assert_eq!(costd.pid(), pids.0);
        assert!(costd.is_running(), "costd died:\n{}", costd.stderr_text());
    }
    if victim != Victim::Plannerd {
        assert_eq!(plannerd.pid(), pids.1);
        assert!(
            plannerd.is_running(),
            "plannerd died:\n{}",
            plannerd.stderr_text()
        );
    }
    if victim != Victim::Replayer {
        assert_eq!(replay.pid(), pids.2);
        assert!(
            replay.is_running(),
            "replayer died:\n{}",
            replay.stderr_text()
        );
    }
    let (h, field) = client.cost_snapshot();
    assert_eq!(h.map_seq, n);
    assert!(
        field.bit_equal(&off.field),
        "after the {victim:?} restart costd's field differs from the offline field"
    );
    let last = client.final_route().expect("a final route");
    assert!(
        same_route(&last.samples, &off.plan),
        "after the {victim:?} restart the final route ({}, {} samples) differs from the \
         offline plan; events {:?}",
        last.header.event,
        last.samples.len(),
        client.route_events()
    );
    // A clean shutdown of everything still running.
    for p in [&mut replay, &mut plannerd, &mut costd] {
        let status = p.terminate(Duration::from_secs(5));
        assert!(
            status.is_some_and(|s| s.success()),
            "{} did not stop cleanly on SIGTERM: {status:?}\n{}",
            p.name(),
            p.stderr_text()
        );
    }
}

#[test]
fn costd_killed_and_restarted() {
    kill_and_restart(Victim::Costd);
}

#[test]
fn plannerd_killed_and_restarted() {
    kill_and_restart(Victim::Plannerd);
}

#[test]
fn replayer_killed_and_restarted() {
    kill_and_restart(Victim::Replayer);
}

#[test]
fn plannerd_joining_after_the_replay_starts_from_snapshots() {
    let _wd = Watchdog::new("late_plannerd", Duration::from_secs(180));
    let dir = ScratchDir::new(&unique_prefix("late"));
    let path = dir.join("hidden-object-3.mcap");
    let info = write_scenario(Family::HiddenObject, 3, &path);
    let off = offline(&path);
    let n = off.increments as u64;
    let prefix = unique_prefix("late");
    let _ipc = IpcCleanup::new(&prefix);
    let _costd = vctp_tests::pipeline::costd(&prefix, &[]).spawn();
    let mut client = Client::new(&prefix);
    // Only costd subscribes to increments now.
    let _replay = vctp_tests::ProcBuilder::new("replayer", vctp_tests::bin("replayer"))
        .arg("--map")
        .arg(path.as_os_str())
        .args([
            "--prefix",
            &prefix,
            "--rate",
            "0",
            "--wait-subscribers",
            "1",
        ])
        .spawn();
    client.pump_until("the whole replay compiled", Duration::from_secs(60), |c| {
        c.saw_map_seq(n)
    });
    // The pipeline is idle now; plannerd joins late and gets the goal.
    let mut plannerd = vctp_tests::pipeline::plannerd(&prefix).spawn();
    client.send_goal(4, &info);
    client.pump_until(
        "a route from the late plannerd",
        Duration::from_secs(60),
        |c| c.routes.iter().any(|r| !r.samples.is_empty()),
    );
    let r = client.final_route().expect("route");
    assert_eq!(r.header.event, RouteEvent::Planned.code());
    assert_eq!((r.header.goal_id, r.header.map_seq), (4, n));
    assert!(
        same_route(&r.samples, &off.plan),
        "the late joiner's route differs from the offline plan"
    );
    assert!(plannerd.is_running());
}
