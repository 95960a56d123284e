//! In-process round trips over real iceoryx2 shared memory (unique prefix per test).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ipc_types::transport::{
    create_node, settings, unique_prefix, CostSnapshotClient, CostSnapshotServer,
    IncrementPublisher, IncrementSubscriber, IpcCleanup, PoseSubscriber, MAX_PREFIX_LEN,
};
use ipc_types::{CellCost, CostUpdateHeader, MapCell, MapIncrementHeader, SeqEvent, SeqTracker};

/// "type name size" of a service's user header and of its payload (element).
fn layout(
    d: &iceoryx2::service::static_config::message_type_details::MessageTypeDetails,
) -> [String; 2] {
    [
        format!("{} {}", d.user_header.type_name(), d.user_header.size()),
        format!("{} {}", d.payload.type_name(), d.payload.size()),
    ]
}

#[test]
fn services_carry_the_versioned_type_names() {
    use iceoryx2::prelude::PortFactory;
    let prefix = unique_prefix("names");
    let _ipc = IpcCleanup::new(&prefix);
    let node = create_node("t_names", Some(&prefix)).unwrap();
    let inc = ipc_types::transport::open_stream::<MapCell, MapIncrementHeader>(
        &node,
        &settings::MAP_INCREMENTS,
    )
    .unwrap();
    assert_eq!(
        layout(inc.static_config().message_type_details()),
        ["vctp.MapIncrementHeader.v1 88", "vctp.MapCell.v1 16"]
    );
    let cost = ipc_types::transport::open_stream::<CellCost, CostUpdateHeader>(
        &node,
        &settings::COST_UPDATES,
    )
    .unwrap();
    assert_eq!(
        layout(cost.static_config().message_type_details()),
        ["vctp.CostUpdateHeader.v1 120", "vctp.CellCost.v1 288"]
    );
    let routes =
        ipc_types::transport::open_stream::<ipc_types::RouteSample, ipc_types::RouteHeader>(
            &node,
            &settings::PLAN_ROUTES,
        )
        .unwrap();
    assert_eq!(
        layout(routes.static_config().message_type_details()),
        ["vctp.RouteHeader.v1 216", "vctp.RouteSample.v1 40"]
    );
    // The other users of the header prefix macro keep their names and sizes too.
    let points = ipc_types::transport::open_stream::<ipc_types::Point, ipc_types::PointsHeader>(
        &node,
        &settings::SENSOR_POINTS,
    )
    .unwrap();
    assert_eq!(
        layout(points.static_config().message_type_details()),
        ["vctp.PointsHeader.v1 96", "vctp.Point.v1 16"]
    );
    let goals = ipc_types::transport::open_goal_service(&node).unwrap();
    let poses = ipc_types::transport::open_fixed_service::<ipc_types::VehiclePose>(&node).unwrap();
    assert_eq!(
        [
            layout(goals.static_config().message_type_details())[1].clone(),
            layout(poses.static_config().message_type_details())[1].clone(),
        ],
        ["vctp.GoalRequest.v1 88", "vctp.VehiclePose.v1 80"]
    );
    let counters =
        ipc_types::transport::open_fixed_service::<ipc_types::StageCounters>(&node).unwrap();
    assert_eq!(
        layout(counters.static_config().message_type_details())[1],
        "vctp.StageCounters.v1 1096"
    );
    // A mismatching payload type on an existing service is refused.
    assert!(
        ipc_types::transport::open_stream::<CellCost, MapIncrementHeader>(
            &node,
            &settings::MAP_INCREMENTS
        )
        .is_err()
    );
}

#[test]
fn stream_stamps_seq_and_sent_ns_and_notifies() {
    let prefix = unique_prefix("stream");
    let _ipc = IpcCleanup::new(&prefix);
    let node = create_node("t_stream", Some(&prefix)).unwrap();
    let mut publisher = IncrementPublisher::create(&node, &settings::MAP_INCREMENTS).unwrap();
    let subscriber = IncrementSubscriber::create(&node, &settings::MAP_INCREMENTS).unwrap();
    let header = MapIncrementHeader {
        schema_version: 1,
        resolution_m: 0.2,
        width: 4,
        height: 4,
        patch_w: 2,
        patch_h: 1,
        ..Default::default()
    };
    let cells = [
        MapCell::UNOBSERVED,
        MapCell {
            z_support_m: 1.0,
            flags: 1,
            ..MapCell::UNOBSERVED
        },
    ];
    let mut tracker = SeqTracker::new();
    for expected in 1..=3u64 {
        let before = ipc_types::monotonic_ns();
        assert_eq!(publisher.publish_slice(header, &cells).unwrap(), expected);
        let events = subscriber.drain_events().unwrap();
        assert_eq!(events.samples, 1);
        let sample = subscriber.receive().unwrap().unwrap();
        let h = sample.user_header();
        assert_eq!(h.seq, expected);
        assert!(h.sent_ns >= before);
        assert_eq!(sample.payload().len(), 2);
        assert_eq!(sample.payload()[1].z_support_m, 1.0);
        assert_eq!(
            tracker.observe(sample.origin().value(), h.seq),
            SeqEvent::InOrder
        );
        assert!(ipc_types::check::check_increment(h, sample.payload().len()).is_ok());
    }
    assert_eq!(publisher.last_seq(), 3);
    assert_eq!(subscriber.publisher_count(), 1);
}

#[test]
fn cost_snapshot_round_trip() {
    let prefix = unique_prefix("snap");
    let _ipc = IpcCleanup::new(&prefix);
    let stop = Arc::new(AtomicBool::new(false));
    let server_prefix = prefix.clone();
    let server_stop = stop.clone();
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let server = std::thread::spawn(move || {
        let node = create_node("t_server", Some(&server_prefix)).unwrap();
        let server = CostSnapshotServer::create(&node, &settings::COST_SNAPSHOT).unwrap();
        ready_tx.send(()).unwrap();
        let header = CostUpdateHeader {
            schema_version: 1,
            flags: ipc_types::cost_flags::FULL | ipc_types::cost_flags::SNAPSHOT,
            seq: 5,
            map_seq: 9,
            resolution_m: 0.2,
            width: 3,
            height: 2,
            rect_w: 3,
            rect_h: 2,
            ..Default::default()
        };
        let mut answered = 0;
        while !server_stop.load(Ordering::Relaxed) {
            let _ = server
                .listener()
                .timed_wait(|_| {}, Duration::from_millis(20));
            answered += server
                .serve_with(&header, 6, |k| {
                    let mut c = CellCost::default();
                    c.headings[k % 8].k = k as f32;
                    c
                })
                .unwrap();
        }
        answered
    });
    ready_rx.recv().unwrap();
    let node = create_node("t_client", Some(&prefix)).unwrap();
    let mut client = CostSnapshotClient::create(&node, &settings::COST_SNAPSHOT).unwrap();
    let (h, cells) = client.request(Duration::from_secs(10)).unwrap();
    assert_eq!(h.seq, 5);
    assert_eq!(h.map_seq, 9);
    assert_eq!(cells.len(), 6);
    assert_eq!(cells[4].headings[4].k, 4.0);
    assert!(ipc_types::check::check_cost_update(&h, cells.len()).is_ok());
    stop.store(true, Ordering::Relaxed);
    assert_eq!(server.join().unwrap(), 1);
}

/// The limit is real (iceoryx2 0.10's listener socket path): a prefix of exactly
/// [`MAX_PREFIX_LEN`] bytes opens a listener, a longer one is refused up front with a
/// reason instead of failing later at the first listener.
#[test]
fn prefixes_up_to_the_limit_open_listeners() {
    let unique = unique_prefix("limit");
    let pad = MAX_PREFIX_LEN - unique.len();
    let longest = format!("{}{}_", &unique[..unique.len() - 1], "p".repeat(pad));
    assert_eq!(longest.len(), MAX_PREFIX_LEN);
    let _ipc = IpcCleanup::new(&longest);
    {
        let node = create_node("t_limit", Some(&longest)).unwrap();
        PoseSubscriber::create(&node).unwrap();
    }
    let too_long = format!("{longest}q");
    let err = create_node("t_limit", Some(&too_long)).unwrap_err();
    assert!(err.to_string().contains("at most 57"), "{err}");
}

/// Generated prefixes stay within the limit whatever the CI tag and the test name.
#[test]
fn generated_prefixes_fit_the_limit() {
    let p = unique_prefix("a_very_long_test_name_indeed_longer_than_anything");
    let own = p.len() - ipc_types::transport::prefix_tag().len();
    assert!(own + 16 <= MAX_PREFIX_LEN, "{p}");
}

/// Files named with `prefix` in `/dev/shm` and (two levels deep) under `/tmp/iceoryx2`.
fn files_named(prefix: &str) -> usize {
    fn walk(dir: &std::path::Path, prefix: &str, depth: u32) -> usize {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return 0;
        };
        entries
            .flatten()
            .map(|e| {
                let p = e.path();
                if p.is_dir() && depth > 0 {
                    walk(&p, prefix, depth - 1)
                } else {
                    usize::from(e.file_name().to_string_lossy().starts_with(prefix))
                }
            })
            .sum()
    }
    walk(std::path::Path::new("/dev/shm"), prefix, 0)
        + walk(std::path::Path::new("/tmp/iceoryx2"), prefix, 2)
}

/// The guard removes what a node and a port of its prefix leave behind (iceoryx2
/// keeps a `*.global_mgmt` file per prefix after its last node is gone).
#[test]
fn the_cleanup_guard_leaves_no_file_of_its_prefix() {
    let prefix = unique_prefix("guard");
    {
        let _ipc = IpcCleanup::new(&prefix);
        let node = create_node("t_guard", Some(&prefix)).unwrap();
        let _sub = IncrementSubscriber::create(&node, &settings::MAP_INCREMENTS).unwrap();
        assert!(files_named(&prefix) > 0, "the test must create files");
    }
    assert_eq!(files_named(&prefix), 0);
}

#[test]
fn counters_reach_a_late_monitor_rate_limited_and_final() {
    use ipc_types::transport::{CountersPublisher, CountersSubscriber};
    struct Summary {
        updates: u64,
        gaps: u64,
    }
    ipc_types::counter_source!(Summary { updates, gaps });
    let prefix = unique_prefix("counters");
    let _ipc = IpcCleanup::new(&prefix);
    let node = create_node("t_counters", Some(&prefix)).unwrap();
    let mut publisher = CountersPublisher::create(&node, "costd").unwrap();
    let s = Summary {
        updates: 4,
        gaps: 1,
    };
    assert!(publisher.publish_due(&s));
    // Within the interval nothing more is sent.
    assert!(!publisher.publish_due(&s));
    // A monitor that joins later gets the newest sample from the history.
    let monitor = CountersSubscriber::create(&node).unwrap();
    let mut got = Vec::new();
    for _ in 0..50 {
        got = monitor.take_all().unwrap();
        if !got.is_empty() {
            break;
        }
        // History is delivered when the publisher next sends or updates connections.
        assert!(publisher.publish_final(&s));
        std::thread::sleep(Duration::from_millis(10));
    }
    let last = got.last().expect("the monitor received the counters");
    last.check().unwrap();
    assert_eq!(last.stage_name(), "costd");
    assert_eq!(last.pid, std::process::id());
    assert_eq!(
        last.entries().collect::<Vec<_>>(),
        [("updates".to_string(), 4), ("gaps".to_string(), 1)]
    );
    assert!(got.iter().any(|c| c.is_final()));
    assert_eq!(publisher.send_errors(), 0);
}
