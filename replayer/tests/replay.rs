//! The replayer against an in-process subscriber and snapshot client over real
//! iceoryx2 shared memory (unique prefix per test).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ipc_types::transport::{
    create_node, settings, unique_prefix, IncrementSubscriber, IpcCleanup, MapSnapshotClient,
};
use ipc_types::{SeqEvent, SeqTracker};
use mapper::daemon::PlayParams;
use replayer::{ReplayerConfig, ReplayerError};
use terrain::recording::{validate, write_recording, Recording};
use terrain::scenario::{generate, Family};
use terrain::{GridGeometry, MapParams, TerrainMap};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vctp-replayer-{}", unique_prefix(name)));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn recording() -> Recording {
    let s = generate(Family::HiddenObject, 0).unwrap();
    Recording {
        increments: s.increments,
        scenario: Some(s.info),
    }
}

fn same_cells(a: &TerrainMap, b: &TerrainMap) -> bool {
    a.geometry() == b.geometry()
        && a.map_id() == b.map_id()
        && (0..a.geometry().len()).all(|k| {
            let (x, y) = (a.cell(k), b.cell(k));
            x.z_support_m.to_bits() == y.z_support_m.to_bits()
                && x.z_upper_m.to_bits() == y.z_upper_m.to_bits()
                && x.confidence.to_bits() == y.confidence.to_bits()
                && x.surface == y.surface
                && x.flags == y.flags
        })
}

#[test]
fn publishes_every_increment_in_order_and_serves_the_final_snapshot() {
    let rec = recording();
    let expected = validate(&rec).unwrap();
    let dir = scratch("ok");
    let path = dir.join("scene.mcap");
    write_recording(&path, &rec).unwrap();
    let prefix = unique_prefix("replay");
    let _ipc = IpcCleanup::new(&prefix);

    let node = create_node("t_consumer", Some(&prefix)).unwrap();
    let sub = IncrementSubscriber::create(&node, &settings::MAP_INCREMENTS).unwrap();
    let config = ReplayerConfig {
        map_path: path.clone(),
        play: PlayParams {
            prefix: Some(prefix.clone()),
            rate: 0.0,
            wait_subscribers: 1,
            exit_after_done: None,
            ..ReplayerConfig::default().play
        },
    };
    let shutdown = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let player = scope.spawn(|| replayer::run(config, &shutdown));
        let mut tracker = SeqTracker::new();
        let geometry = {
            let h = &rec.increments[0].header;
            GridGeometry::new(
                h.origin_x_m,
                h.origin_y_m,
                h.resolution_m,
                h.width,
                h.height,
            )
            .unwrap()
        };
        let mut map = TerrainMap::new(
            geometry,
            rec.increments[0].header.map_id,
            MapParams::default(),
        )
        .unwrap();
        let mut received = 0usize;
        let end = Instant::now() + Duration::from_secs(60);
        // Increments arrive faster than one buffer, so a gap is possible on a slow
        // machine: then the test resyncs from the snapshot like any consumer.
        let mut resynced = false;
        while tracker.last() != Some(rec.increments.len() as u64) && Instant::now() < end {
            let _ = sub.listener().timed_wait(|_| {}, Duration::from_millis(50));
            while let Some(sample) = sub.receive().unwrap() {
                let h = *sample.user_header();
                ipc_types::check::check_increment(&h, sample.payload().len()).unwrap();
                match tracker.observe(sample.origin().value(), h.seq) {
                    SeqEvent::InOrder => {
                        let inc = &rec.increments[h.seq as usize - 1];
                        assert_eq!(h.stamp_ns, inc.header.stamp_ns);
                        assert_eq!(h.patch_i0, inc.header.patch_i0);
                        assert!(h.sent_ns > 0);
                        map.apply(&h, sample.payload()).unwrap();
                        received += 1;
                    }
                    SeqEvent::Stale { .. } => {}
                    other => {
                        resynced = true;
                        let mut client =
                            MapSnapshotClient::create(&node, &settings::MAP_SNAPSHOT).unwrap();
                        let (sh, cells) = client.request(Duration::from_secs(10)).unwrap();
                        ipc_types::check::check_increment(&sh, cells.len()).unwrap();
                        map.apply(&sh, &cells).unwrap();
                        tracker.resync_to(sh.seq);
                        eprintln!("resynced after {other:?} to seq {}", sh.seq);
                    }
                }
            }
        }
        assert_eq!(tracker.last(), Some(rec.increments.len() as u64));
        assert!(received > 0);
        assert!(resynced || received == rec.increments.len());
        assert!(
            same_cells(&map, &expected),
            "consumer map differs from the recording's"
        );

        // The snapshot after the end reflects the last increment exactly.
        let mut client = MapSnapshotClient::create(&node, &settings::MAP_SNAPSHOT).unwrap();
        let (sh, cells) = client.request(Duration::from_secs(10)).unwrap();
        assert_eq!(sh.seq, rec.increments.len() as u64);
        ipc_types::check::check_increment(&sh, cells.len()).unwrap();
        let mut snap = TerrainMap::new(geometry, sh.map_id, MapParams::default()).unwrap();
        snap.apply(&sh, &cells).unwrap();
        assert!(same_cells(&snap, &expected));

        shutdown.store(true, Ordering::Relaxed);
        let summary = player.join().unwrap().unwrap();
        assert_eq!(summary.published, rec.increments.len() as u64);
        assert_eq!(summary.last_seq, rec.increments.len() as u64);
        assert!(summary.snapshots_served >= 1);
        assert!(!summary.stopped_early);
    });
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn refuses_a_corrupt_recording_before_publishing() {
    let rec = recording();
    let dir = scratch("bad");
    let path = dir.join("bad.mcap");
    write_recording(&path, &rec).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&path, &bytes).unwrap();
    let prefix = unique_prefix("bad");
    let _ipc = IpcCleanup::new(&prefix);
    let config = ReplayerConfig {
        map_path: path.clone(),
        play: PlayParams {
            prefix: Some(prefix.clone()),
            rate: 0.0,
            exit_after_done: Some(Duration::ZERO),
            ..ReplayerConfig::default().play
        },
    };
    let err = replayer::run(config, &AtomicBool::new(false)).unwrap_err();
    assert!(matches!(err, ReplayerError::Recording(_)), "{err}");
    assert!(err.to_string().contains("bad.mcap"), "{err}");
    // Nothing was published: the increments service was never created.
    let node = create_node("t_probe", Some(&prefix)).unwrap();
    let sub = IncrementSubscriber::create(&node, &settings::MAP_INCREMENTS).unwrap();
    assert_eq!(sub.publisher_count(), 0);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn refuses_an_invalid_increment_naming_its_index() {
    let mut rec = recording();
    let last = rec.increments.len() - 1;
    rec.increments[last].header.patch_i0 = rec.increments[last].header.width;
    let dir = scratch("inv");
    let path = dir.join("inv.mcap");
    // The writer stores what it is given; the replayer's validation must refuse it.
    write_recording(&path, &rec).unwrap();
    let prefix = unique_prefix("inv");
    let _ipc = IpcCleanup::new(&prefix);
    let config = ReplayerConfig {
        map_path: path.clone(),
        play: PlayParams {
            prefix: Some(prefix.clone()),
            rate: 0.0,
            exit_after_done: Some(Duration::ZERO),
            ..ReplayerConfig::default().play
        },
    };
    let err = replayer::run(config, &AtomicBool::new(false)).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("inv.mcap"), "{text}");
    assert!(text.contains(&last.to_string()), "{text}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn rejects_a_negative_rate() {
    let config = ReplayerConfig {
        play: PlayParams {
            rate: -1.0,
            ..ReplayerConfig::default().play
        },
        ..ReplayerConfig::default()
    };
    assert!(matches!(
        replayer::run(config, &AtomicBool::new(false)),
        Err(ReplayerError::Config(_))
    ));
}
