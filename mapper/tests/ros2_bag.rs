//! ROS 2 bag input on bags written here with the mcap crate: points follow the
//! message's `fields`, frames follow the interpolated tf tree, and malformed
//! inputs give errors that name the topic, the message index and the field — never
//! a panic. (Bags from the official Python tooling: tests/tests/ros2_bag.rs.)
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use mapper::sensors::ros2::cdr::{
    encode, Header, PointCloud2, PointField, Quaternion, TfMessage, Time, Transform,
    TransformStamped, Vector3,
};
use mapper::sensors::ros2::{decode_bag, BagError, BagOptions, ScanDropCause, ScanOutcome};
use mcap::records::MessageHeader;
use mcap::WriteOptions;
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::io::Cursor;
use terrain::recording::ReadLimits;

const T0: u64 = 1_700_000_000_000_000_000;

fn time(ns: u64) -> Time {
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

fn tf(parent: &str, child: &str, ns: u64, x: f64, y: f64, yaw: f64) -> TransformStamped {
    TransformStamped {
        header: Header {
            stamp: time(ns),
            frame_id: parent.into(),
        },
        child_frame_id: child.into(),
        transform: Transform {
            translation: Vector3 { x, y, z: 0.0 },
            rotation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: (yaw / 2.0).sin(),
                w: (yaw / 2.0).cos(),
            },
        },
    }
}

fn field(name: &str, offset: u32, datatype: u8) -> PointField {
    PointField {
        name: name.into(),
        offset,
        datatype,
        count: 1,
    }
}

/// xyz float32 + label uint8 at 12, point_step 16.
fn cloud_bytes(ns: u64, frame: &str, pts: &[(f32, f32, f32, u8)]) -> Vec<u8> {
    let mut data = Vec::new();
    for &(x, y, z, l) in pts {
        for v in [x, y, z] {
            data.extend_from_slice(&v.to_le_bytes());
        }
        data.extend_from_slice(&[l, 0, 0, 0]);
    }
    let msg = PointCloud2 {
        header: Header {
            stamp: time(ns),
            frame_id: frame.into(),
        },
        height: 1,
        width: pts.len() as u32,
        fields: vec![
            field("x", 0, 7),
            field("y", 4, 7),
            field("z", 8, 7),
            field("label", 12, 2),
        ],
        is_bigendian: false,
        point_step: 16,
        row_step: 16 * pts.len() as u32,
        data: &data,
        is_dense: true,
    };
    encode(&msg, true).unwrap()
}

/// A bag of (topic, schema, log time, CDR bytes) messages.
fn bag(messages: &[(&str, &str, u64, Vec<u8>)]) -> Vec<u8> {
    let mut w = WriteOptions::new()
        .profile("ros2")
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let mut channels: BTreeMap<String, u16> = BTreeMap::new();
    for (i, (topic, schema, ns, data)) in messages.iter().enumerate() {
        let id = match channels.get(*topic) {
            Some(id) => *id,
            None => {
                let s = w.add_schema(schema, "ros2msg", b"").unwrap();
                let c = w.add_channel(s, topic, "cdr", &BTreeMap::new()).unwrap();
                channels.insert(topic.to_string(), c);
                c
            }
        };
        let header = MessageHeader {
            channel_id: id,
            sequence: i as u32,
            log_time: *ns,
            publish_time: *ns,
        };
        w.write_to_known_channel(&header, data).unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

const PC2: &str = "sensor_msgs/msg/PointCloud2";
const TFM: &str = "tf2_msgs/msg/TFMessage";

fn tf_bytes(ts: Vec<TransformStamped>) -> Vec<u8> {
    encode(&TfMessage { transforms: ts }, true).unwrap()
}

fn options() -> BagOptions {
    BagOptions {
        label_field: Some("label".into()),
        ..BagOptions::default()
    }
}

/// map -> base moving +x at 1 m/s (samples every 100 ms, yaw 0 -> 0.2 rad over the
/// first interval), base -> lidar static 1 m up.
fn moving_bag(extra: Vec<(&'static str, &'static str, u64, Vec<u8>)>) -> Vec<u8> {
    let mut m: Vec<(&str, &str, u64, Vec<u8>)> = vec![(
        "/tf_static",
        TFM,
        T0,
        tf_bytes(vec![tf("base", "lidar", T0, 0.0, 0.0, 0.0)]),
    )];
    for k in 0..5u64 {
        let ns = T0 + k * 100_000_000;
        let yaw = if k == 0 { 0.0 } else { 0.2 };
        m.push((
            "/tf",
            TFM,
            ns,
            tf_bytes(vec![tf("map", "base", ns, k as f64 * 0.1, 0.0, yaw)]),
        ));
    }
    m.extend(extra);
    bag(&m)
}

#[test]
fn scans_are_transformed_with_interpolated_tf_in_time_order() {
    // Two scans written out of time order; the second is halfway between samples 0 and 1.
    let late = cloud_bytes(T0 + 300_000_000, "lidar", &[(1.0, 0.0, 0.0, 4)]);
    let mid = cloud_bytes(
        T0 + 50_000_000,
        "/lidar",
        &[(1.0, 0.0, 0.5, 2), (f32::NAN, 0.0, 0.0, 1)],
    );
    let bytes = moving_bag(vec![
        ("/points", PC2, T0 + 300_000_000, late),
        ("/points", PC2, T0 + 50_000_000, mid),
    ]);
    let mut bag = decode_bag(&bytes, &options()).unwrap();
    assert_eq!(bag.frame(), "map");
    assert_eq!(bag.len(), 2);
    let ScanOutcome::Scan(first) = bag.scan(0).unwrap() else {
        panic!("scan 0 dropped")
    };
    assert_eq!((first.index, first.stamp_ns), (1, T0 + 50_000_000));
    assert_eq!(
        (first.total, first.drops.non_finite, first.points.len()),
        (2, 1, 1)
    );
    // base at x = 0.05, yaw = 0.1 (slerp halfway); the point is 1 m ahead of it.
    let p = first.points[0];
    assert!((p.x_m - (0.05 + 0.1f64.cos())).abs() < 1e-6, "{p:?}");
    assert!((p.y_m - 0.1f64.sin()).abs() < 1e-6, "{p:?}");
    assert!((p.z_m - 0.5).abs() < 1e-6);
    assert_eq!(p.label, Some(2));
    let ScanOutcome::Scan(second) = bag.scan(1).unwrap() else {
        panic!("scan 1 dropped")
    };
    assert!((second.points[0].x_m - (0.3 + 0.2f64.cos())).abs() < 1e-6);
    // --frame base: the same scan in the vehicle frame.
    let mut in_base = decode_bag(
        &bytes,
        &BagOptions {
            frame: Some("base".into()),
            ..options()
        },
    )
    .unwrap();
    let ScanOutcome::Scan(b) = in_base.scan(0).unwrap() else {
        panic!()
    };
    assert!((b.points[0].x_m - 1.0).abs() < 1e-6 && b.points[0].y_m.abs() < 1e-6);
}

#[test]
fn a_scan_without_transform_is_dropped_not_the_run() {
    let before = cloud_bytes(T0 - 1, "lidar", &[(1.0, 0.0, 0.0, 1)]);
    let after = cloud_bytes(T0 + 450_000_000, "lidar", &[(1.0, 0.0, 0.0, 1)]);
    let unknown = cloud_bytes(T0 + 100_000_000, "camera", &[(1.0, 0.0, 0.0, 1)]);
    let fine = cloud_bytes(T0 + 200_000_000, "lidar", &[(1.0, 0.0, 0.0, 1)]);
    let bytes = moving_bag(vec![
        ("/points", PC2, T0, before),
        ("/points", PC2, T0 + 1, unknown),
        ("/points", PC2, T0 + 2, fine),
        ("/points", PC2, T0 + 3, after),
    ]);
    let mut bag = decode_bag(&bytes, &options()).unwrap();
    let outcomes: Vec<ScanOutcome> = (0..bag.len()).map(|k| bag.scan(k).unwrap()).collect();
    let dropped: Vec<&ScanDropCause> = outcomes
        .iter()
        .filter_map(|o| match o {
            ScanOutcome::Dropped { cause, .. } => Some(cause),
            ScanOutcome::Scan(_) => None,
        })
        .collect();
    assert_eq!(dropped.len(), 3, "{outcomes:?}");
    assert!(matches!(dropped[0], ScanDropCause::BeforeFirst { .. }));
    assert!(matches!(dropped[1], ScanDropCause::FrameAbsent { .. }));
    assert!(matches!(dropped[2], ScanDropCause::AfterLast { .. }));
    assert!(dropped[2]
        .to_string()
        .contains("after the last transform map -> base"));
    assert!(matches!(outcomes[2], ScanOutcome::Scan(_)));
}

fn error_of(bytes: &[u8]) -> String {
    decode_bag(bytes, &options()).unwrap_err().to_string()
}

#[test]
fn inconsistent_layouts_name_topic_message_and_field() {
    let ok = cloud_bytes(T0 + 100_000_000, "lidar", &[(1.0, 0.0, 0.0, 1)]);
    // Message 1: point_step 10 while z sits at offset 8 (4 bytes).
    let data = [0u8; 20];
    let bad_step = PointCloud2 {
        header: Header {
            stamp: time(T0 + 100_000_000),
            frame_id: "lidar".into(),
        },
        height: 1,
        width: 2,
        fields: vec![
            field("x", 0, 7),
            field("y", 4, 7),
            field("z", 8, 7),
            field("label", 12, 2),
        ],
        is_bigendian: false,
        point_step: 10,
        row_step: 20,
        data: &data,
        is_dense: true,
    };
    let bytes = moving_bag(vec![
        ("/points", PC2, T0, ok.clone()),
        ("/points", PC2, T0, encode(&bad_step, true).unwrap()),
    ]);
    let e = error_of(&bytes);
    assert!(
        e.contains("/points message 1") && e.contains("field z"),
        "{e}"
    );
    // Data shorter than height × row_step.
    let short = PointCloud2 {
        point_step: 16,
        row_step: 32,
        data: &data,
        ..bad_step.clone()
    };
    let e = error_of(&moving_bag(vec![(
        "/points",
        PC2,
        T0,
        encode(&short, true).unwrap(),
    )]));
    assert!(
        e.contains("/points message 0") && e.contains("field data"),
        "{e}"
    );
    // Truncated CDR.
    let mut cut = ok.clone();
    cut.truncate(cut.len() - 10);
    let e = error_of(&moving_bag(vec![("/points", PC2, T0, cut)]));
    assert!(e.contains("/points message 0"), "{e}");
    // An unsupported CDR representation.
    let mut pl = ok.clone();
    pl[1] = 3;
    let e = error_of(&moving_bag(vec![("/points", PC2, T0, pl)]));
    assert!(e.contains("representation 0x0003"), "{e}");
    // A non-finite transform.
    let mut bad_tf = tf("map", "odom", T0, 0.0, 0.0, 0.0);
    bad_tf.transform.rotation.w = f64::NAN;
    let bytes = bag(&[
        (
            "/tf",
            TFM,
            T0,
            tf_bytes(vec![tf("map", "x", T0, 0.0, 0.0, 0.0), bad_tf]),
        ),
        ("/points", PC2, T0, ok.clone()),
    ]);
    let e = error_of(&bytes);
    assert!(
        e.contains("/tf message 0 transform 1") && e.contains("not finite"),
        "{e}"
    );
    // A wrong schema on the points topic, and a missing topic.
    let e = error_of(&bag(&[("/points", TFM, T0, ok.clone())]));
    assert!(
        e.contains("/points") && e.contains("sensor_msgs/msg/PointCloud2"),
        "{e}"
    );
    let e = error_of(&bag(&[("/cloud", PC2, T0, ok.clone())]));
    assert!(
        e.contains("no channel on topic /points") && e.contains("/cloud"),
        "{e}"
    );
    // An unknown --frame.
    let e = decode_bag(
        &moving_bag(vec![("/points", PC2, T0, ok)]),
        &BagOptions {
            frame: Some("earth".into()),
            ..options()
        },
    )
    .unwrap_err();
    assert!(
        matches!(e, BagError::Frame(_)) && e.to_string().contains("earth"),
        "{e}"
    );
}

#[test]
fn limits_are_enforced() {
    let ok = cloud_bytes(T0, "lidar", &[(1.0, 0.0, 0.0, 1)]);
    // 6 tf messages (within the count) and 7 clouds (over it).
    let clouds = (0..7).map(|_| ("/points", PC2, T0, ok.clone())).collect();
    let bytes = moving_bag(clouds);
    let limited = |max_messages| BagOptions {
        limits: ReadLimits {
            max_messages,
            ..ReadLimits::default()
        },
        ..options()
    };
    let e = decode_bag(&bytes, &limited(6)).unwrap_err();
    assert!(e.to_string().contains("point-cloud message count"), "{e}");
    // The tf messages count against the same bound.
    let e = decode_bag(&bytes, &limited(5)).unwrap_err();
    assert!(e.to_string().contains("tf message count"), "{e}");
}

#[test]
fn only_regular_files_are_read() {
    let dir = std::env::temp_dir().join(format!("vctp-bag-dir-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let e = mapper::sensors::ros2::read_bag(&dir, &options()).unwrap_err();
    assert!(e.to_string().contains("directory"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Corrupting any byte of a valid bag gives an error or a bag, never a panic;
    /// neither does reading every scan of whatever decodes.
    #[test]
    fn corrupt_bags_never_panic(pos in 0usize..4096, value: u8, cut in 0usize..4096) {
        let pts: Vec<(f32, f32, f32, u8)> = (0..20).map(|i| (i as f32, 1.0, 2.0, 1)).collect();
        let mut bytes = moving_bag(vec![
            ("/points", PC2, T0 + 100_000_000, cloud_bytes(T0 + 100_000_000, "lidar", &pts)),
        ]);
        let n = bytes.len();
        bytes[pos % n] = value;
        bytes.truncate(n - cut % 64);
        if let Ok(mut bag) = decode_bag(&bytes, &options()) {
            for k in 0..bag.len() {
                let _ = bag.scan(k);
            }
        }
    }

    /// CDR payload corruption (inside a message, where the MCAP CRCs of an
    /// uncompressed writer are absent) is refused or decoded, never a panic.
    #[test]
    fn corrupt_cdr_never_panics(edits in proptest::collection::vec((0usize..512, any::<u8>()), 1..8)) {
        let pts: Vec<(f32, f32, f32, u8)> = (0..8).map(|i| (i as f32, 1.0, 2.0, 1)).collect();
        let mut cdr = cloud_bytes(T0 + 100_000_000, "lidar", &pts);
        let n = cdr.len();
        for (at, v) in edits {
            cdr[at % n] = v;
        }
        let bytes = moving_bag(vec![("/points", PC2, T0 + 100_000_000, cdr)]);
        if let Ok(mut bag) = decode_bag(&bytes, &options()) {
            for k in 0..bag.len() {
                let _ = bag.scan(k);
            }
        }
    }
}
