//! Cross-process: a deliberately slow costd (`--slow-ms`) under a replayer playing
//! as fast as possible. Increments overflow costd's buffer; the gaps are detected
//! and repaired from `vctp/map/snapshot`, and the final field and route still
//! equal the offline results.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::{cost_flags, RouteEvent};
use std::time::Duration;
use terrain::recording::{write_recording, Recording};
use terrain::scenario::{self, Family};
use terrain::Increment;
use vctp_tests::pipeline::{costd, offline, plannerd, replayer, same_route, Client};
use vctp_tests::{unique_prefix, IpcCleanup, ScratchDir, Watchdog};

/// The hidden-object scenario with `extra` small soft-cost patches (1 cm bumps on
/// already revealed ground) inserted before the final, obstruction-revealing increment.
fn long_recording(path: &std::path::Path, extra: usize) -> terrain::ScenarioInfo {
    let s = scenario::generate(Family::HiddenObject, 2).expect("scenario");
    let mut incs = s.increments.clone();
    let last = incs.pop().expect("increments");
    let first = incs[0].clone();
    let w = first.header.patch_w.min(40);
    let h = first.header.patch_h.min(40);
    for k in 0..extra {
        let (i0, j0) = (
            (k as u32 * 7) % (first.header.patch_w - w + 1),
            (k as u32 * 13) % (first.header.patch_h - h + 1),
        );
        let i0 = i0.min(first.header.patch_w.saturating_sub(8));
        let j0 = j0.min(first.header.patch_h.saturating_sub(8));
        let (pw, ph) = (8u32, 8u32);
        let mut header = first.header;
        header.flags = 0;
        header.patch_i0 = first.header.patch_i0 + i0;
        header.patch_j0 = first.header.patch_j0 + j0;
        header.patch_w = pw;
        header.patch_h = ph;
        let mut cells = Vec::new();
        for dj in 0..ph {
            for di in 0..pw {
                let src = (j0 + dj) * first.header.patch_w + (i0 + di);
                let mut c = first.cells[src as usize];
                c.z_support_m += 0.01 * ((k % 3) as f32);
                if c.z_upper_m.is_finite() {
                    c.z_upper_m += 0.01 * ((k % 3) as f32);
                }
                cells.push(c);
            }
        }
        incs.push(Increment { header, cells });
    }
    incs.push(last);
    for (k, inc) in incs.iter_mut().enumerate() {
        inc.header.seq = k as u64 + 1;
        inc.header.stamp_ns = (k as u64 + 1) * 10_000_000;
    }
    let info = s.info.clone();
    write_recording(
        path,
        &Recording {
            increments: incs,
            scenario: Some(s.info),
        },
    )
    .expect("write");
    info
}

#[test]
fn slow_costd_resyncs_and_ends_equal_to_offline() {
    let _wd = Watchdog::new("slow_costd", Duration::from_secs(240));
    let dir = ScratchDir::new(&unique_prefix("slow"));
    let path = dir.join("long.mcap");
    let info = long_recording(&path, 80);
    let off = offline(&path);
    let n = off.increments as u64;

    let prefix = unique_prefix("slow");
    let _ipc = IpcCleanup::new(&prefix);
    let mut costd = costd(&prefix, &["--slow-ms", "25"]).spawn();
    let mut plannerd = plannerd(&prefix).spawn();
    let mut client = Client::new(&prefix);
    client.send_goal(1, &info);
    let _replay = replayer(&prefix, &path, 0.0).spawn();
    client.pump_until(
        "a route reflecting the last increment",
        Duration::from_secs(180),
        |c| {
            c.routes.iter().any(|r| {
                r.header.map_seq >= n
                    && r.header.event != RouteEvent::Withdrawn.code()
                    && r.header.event != RouteEvent::Retained.code()
            })
        },
    );
    client.pump(Duration::from_millis(300));
    // Fewer cost updates than increments: some were lost to overflow, and the loss
    // was repaired by a resync (a header-only RESYNC|SNAPSHOT_DUE update and the snapshot), not silently.
    let resyncs = client
        .costs
        .iter()
        .filter(|c| c.header.flags & cost_flags::RESYNC != 0)
        .count();
    assert!(
        resyncs >= 1,
        "no RESYNC cost update although the replay outran costd ({} cost updates for {n} increments)\ncostd:\n{}",
        client.costs.len(),
        costd.stderr_text()
    );
    assert!(client.costs.len() < n as usize);
    let (h, field) = client.cost_snapshot();
    assert_eq!(h.map_seq, n);
    assert!(
        field.bit_equal(&off.field),
        "final field differs from the offline field"
    );
    let last = client.final_route().expect("a final route");
    assert!(
        same_route(&last.samples, &off.plan),
        "final route differs from the offline plan; events {:?}",
        client.route_events()
    );
    assert!(costd.is_running() && plannerd.is_running());
}
