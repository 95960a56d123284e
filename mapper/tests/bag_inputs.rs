//! Sensor hygiene and the inputs users have, on bags written here: zero and
//! non-finite returns, range limits, the self box (sensor frame and base frame),
//! the crop, the grid from the kept points, the start-patch fill; the causes of
//! dropped scans and the frame suggested when every scan is dropped; bag
//! directories (metadata.yaml), sqlite3 `.db3` bags (written with rusqlite) and a
//! points topic of another type.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use mapper::fusion::StartFill;
use mapper::sensors::hygiene::{BoxFrame, Crop, Hygiene, SelfBox};
use mapper::sensors::ros2::cdr::{
    encode, Header, PointCloud2, PointField, Quaternion, TfMessage, Time, Transform,
    TransformStamped, Vector3,
};
use mapper::sensors::ros2::{
    fuse_bag, read_bag, BagFuseError, BagFuseParams, BagOptions, BagSummary, ScanDropCause,
    ScanOutcome,
};
use mcap::records::MessageHeader;
use mcap::WriteOptions;
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};

const T0: u64 = 1_700_000_000_000_000_000;
const PC2: &str = "sensor_msgs/msg/PointCloud2";
const TFM: &str = "tf2_msgs/msg/TFMessage";

fn time(ns: u64) -> Time {
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

fn tf(parent: &str, child: &str, ns: u64, xyz: [f64; 3]) -> TransformStamped {
    TransformStamped {
        header: Header {
            stamp: time(ns),
            frame_id: parent.into(),
        },
        child_frame_id: child.into(),
        transform: Transform {
            translation: Vector3 {
                x: xyz[0],
                y: xyz[1],
                z: xyz[2],
            },
            rotation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
        },
    }
}

fn tf_bytes(ts: Vec<TransformStamped>) -> Vec<u8> {
    encode(&TfMessage { transforms: ts }, true).unwrap()
}

/// An organized cloud (`height` rows) of xyz float32, point_step 16, `is_dense`
/// true as drivers write it even with missing returns.
fn cloud(ns: u64, frame: &str, height: u32, pts: &[[f32; 3]]) -> Vec<u8> {
    assert_eq!(pts.len() % height as usize, 0);
    let mut data = Vec::new();
    for p in pts {
        for v in p {
            data.extend_from_slice(&v.to_le_bytes());
        }
        data.extend_from_slice(&[0; 4]);
    }
    let width = pts.len() as u32 / height;
    let field = |name: &str, offset| PointField {
        name: name.into(),
        offset,
        datatype: 7,
        count: 1,
    };
    let msg = PointCloud2 {
        header: Header {
            stamp: time(ns),
            frame_id: frame.into(),
        },
        height,
        width,
        fields: vec![field("x", 0), field("y", 4), field("z", 8)],
        is_bigendian: false,
        point_step: 16,
        row_step: 16 * width,
        data: &data,
        is_dense: true,
    };
    encode(&msg, true).unwrap()
}

type Msg = (&'static str, &'static str, u64, Vec<u8>);

/// An MCAP bag of (topic, type, log time, CDR bytes) messages.
fn mcap_bytes(messages: &[Msg]) -> Vec<u8> {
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

/// The same messages as a rosbag2 sqlite3 file (the schema `ros2 bag record -s
/// sqlite3` creates).
fn write_db3(path: &Path, messages: &[Msg]) {
    let conn = rusqlite::Connection::open(path).unwrap();
    conn.execute_batch(mapper::sensors::ros2::db3::ROSBAG2_SCHEMA_SQL)
        .unwrap();
    let mut ids: BTreeMap<&str, i64> = BTreeMap::new();
    for (topic, ty, ns, data) in messages {
        let next = ids.len() as i64 + 1;
        let id = *ids.entry(topic).or_insert_with(|| {
            conn.execute(
                "INSERT INTO topics VALUES (?1, ?2, ?3, 'cdr', '')",
                rusqlite::params![next, topic, ty],
            )
            .unwrap();
            next
        });
        conn.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
            rusqlite::params![id, *ns as i64, data],
        )
        .unwrap();
    }
}

fn metadata(storage: &str, files: &[&str]) -> String {
    let list: String = files.iter().map(|f| format!("    - {f}\n")).collect();
    format!(
        "rosbag2_bagfile_information:\n  version: 4\n  storage_identifier: {storage}\n  \
         relative_file_paths:\n{list}  compression_format: \"\"\n  compression_mode: \"\"\n"
    )
}

struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("vctp-bag-inputs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A ground grid around the sensor: 2 m below it, 0.1 m spacing over ±`half` m.
fn ground(half: f32) -> Vec<[f32; 3]> {
    let n = (2.0 * half / 0.1) as i32;
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            v.push([
                -half + 0.05 + 0.1 * i as f32,
                -half + 0.05 + 0.1 * j as f32,
                -2.0,
            ]);
        }
    }
    v
}

/// The vehicle's tf: map -> base_link (dynamic, T0 .. T0 + 1 s, 0.1 s apart),
/// base_link -> lidar static 2 m up.
fn vehicle_tf() -> Vec<Msg> {
    let mut m: Vec<Msg> = vec![(
        "/tf_static",
        TFM,
        T0,
        tf_bytes(vec![tf("base_link", "lidar", T0, [0.0, 0.0, 2.0])]),
    )];
    for k in 0..=10u64 {
        let ns = T0 + k * 100_000_000;
        m.push((
            "/tf",
            TFM,
            ns,
            tf_bytes(vec![tf("map", "base_link", ns, [k as f64 * 0.1, 0.0, 0.0])]),
        ));
    }
    m
}

fn fuse(path: &Path, topic: &str, params: &BagFuseParams) -> Result<BagSummary, BagFuseError> {
    let mut bag = read_bag(
        path,
        &BagOptions {
            topic: topic.into(),
            ..BagOptions::default()
        },
    )?;
    fuse_bag(&mut bag, None, params, &mut |_, _| {}).map(|(_, s, _)| s)
}

fn write(dir: &Scratch, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.0.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn zero_and_non_finite_returns_are_dropped_and_counted_apart() {
    let dir = Scratch::new("zeros");
    // An organized 2-row cloud: ground, 40 zeros (no return), 6 NaN / inf.
    let mut pts = ground(3.0);
    pts.extend(std::iter::repeat_n([0.0, 0.0, 0.0], 40));
    pts.extend([
        [f32::NAN, 0.0, 0.0],
        [1.0, f32::INFINITY, 0.0],
        [0.0, 0.0, f32::NAN],
    ]);
    pts.extend([[f32::NAN; 3], [-0.0, 0.0, 0.0], [1.0, 1.0, -2.0]]);
    let mut msgs = vehicle_tf();
    msgs.push((
        "/points",
        PC2,
        T0 + 50_000_000,
        cloud(T0 + 50_000_000, "lidar", 2, &pts),
    ));
    let bag = write(&dir, "b.mcap", &mcap_bytes(&msgs));
    let s = fuse(&bag, "/points", &BagFuseParams::default()).unwrap();
    assert_eq!(s.point_drops.zero, 41, "{s:?}"); // -0.0 is a zero too
    assert_eq!(s.point_drops.non_finite, 4, "{s:?}");
    assert_eq!(s.points_read, pts.len() as u64);
    assert_eq!(s.points_used + s.points_dropped, s.points_read);
    // The zeros are not in the grid: without dropping them the sensor origin
    // (map z = 2) would be a cell with returns at 2 m above the ground.
    let (ox, oy, w, h, r) = s.grid;
    assert!(ox >= -3.0 - 0.2 && oy >= -3.0 - 0.2, "{:?}", s.grid);
    assert!(f64::from(w) * f64::from(r) <= 6.6 && f64::from(h) * f64::from(r) <= 6.6);
}

fn hygiene_bag(dir: &Scratch) -> PathBuf {
    // Ground to ±6 m, a body box around the sensor (0.3 m below it), a far return.
    let mut pts = ground(6.0);
    for i in 0..40 {
        let a = i as f32 * 0.15;
        pts.push([0.4 * a.cos(), 0.3 * a.sin(), -0.3]); // the vehicle's roof
    }
    pts.push([40.0, 0.0, -2.0]); // a far return
    pts.push([0.0, 0.2, 0.1]); // the mast, 0.22 m from the sensor
    let mut msgs = vehicle_tf();
    msgs.push((
        "/points",
        PC2,
        T0 + 50_000_000,
        cloud(T0 + 50_000_000, "lidar", 1, &pts),
    ));
    write(dir, "h.mcap", &mcap_bytes(&msgs))
}

#[test]
fn range_limits_self_box_and_crop_drop_and_count() {
    let dir = Scratch::new("hygiene");
    let bag = hygiene_bag(&dir);
    let plain = fuse(&bag, "/points", &BagFuseParams::default()).unwrap();
    assert_eq!(plain.point_drops.total(), 0);
    // The far return stretches the grid to x ≈ 40 m.
    assert!(
        f64::from(plain.grid.2) * f64::from(plain.grid.4) > 40.0,
        "{:?}",
        plain.grid
    );
    let with = |h: Hygiene| {
        fuse(
            &bag,
            "/points",
            &BagFuseParams {
                hygiene: h,
                ..BagFuseParams::default()
            },
        )
        .unwrap()
    };
    // --max-range 20: the far return goes, and the grid is the kept points' extent.
    let s = with(Hygiene {
        max_range_m: Some(20.0),
        ..Hygiene::default()
    });
    assert_eq!(s.point_drops.max_range, 1, "{s:?}");
    assert!(
        f64::from(s.grid.2) * f64::from(s.grid.4) < 13.0,
        "{:?}",
        s.grid
    );
    // --min-range 0.25: the mast only (the roof is ≥ 0.3 m away).
    let s = with(Hygiene {
        min_range_m: Some(0.25),
        ..Hygiene::default()
    });
    assert_eq!(s.point_drops.min_range, 1, "{s:?}");
    // A self box in base_link (the sensor is 2 m above it): the roof, 1.7 m up.
    let body = SelfBox::new(
        BoxFrame::Named("base_link".into()),
        [-0.5, -0.35, 0.1],
        [0.5, 0.35, 1.8],
    )
    .unwrap();
    let s = with(Hygiene {
        self_box: Some(SelfBox {
            min_range_m: 0.0,
            ..body.clone()
        }),
        ..Hygiene::default()
    });
    assert_eq!(
        (s.point_drops.self_box, s.point_drops.min_range),
        (40, 0),
        "{s:?}"
    );
    // With the box's default minimum range (1 m) the mast goes too.
    let s = with(Hygiene {
        self_box: Some(body.clone()),
        ..Hygiene::default()
    });
    assert_eq!(
        (s.point_drops.self_box, s.point_drops.min_range),
        (40, 1),
        "{s:?}"
    );
    // The same box in the sensor frame.
    let s = with(Hygiene {
        self_box: Some(
            SelfBox::new(BoxFrame::Sensor, [-0.5, -0.35, -1.9], [0.5, 0.35, -0.2]).unwrap(),
        ),
        min_range_m: Some(0.0),
        ..Hygiene::default()
    });
    assert_eq!(s.point_drops.self_box, 40, "{s:?}");
    // --crop in map metres (the scan sits at map x = 0.05).
    let s = with(Hygiene {
        crop: Some(Crop::parse("--crop", "0,0,4,4").unwrap()),
        ..Hygiene::default()
    });
    assert!(s.point_drops.crop > 10_000, "{s:?}");
    assert_eq!((s.grid.0, s.grid.1), (0.0, 0.0));
    assert!(s.grid.2 <= 20 && s.grid.3 <= 20, "{:?}", s.grid);
    // A box in a frame the bag does not have, without [sensor_pose]: an error
    // naming the frame and the remedy.
    let e = fuse(
        &bag,
        "/points",
        &BagFuseParams {
            hygiene: Hygiene {
                self_box: Some(SelfBox {
                    frame: BoxFrame::Named("chassis".into()),
                    ..body.clone()
                }),
                ..Hygiene::default()
            },
            ..BagFuseParams::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("chassis") && e.contains("sensor_pose"), "{e}");
    // … with it, the file's pose is used.
    let s = with(Hygiene {
        self_box: Some(SelfBox {
            frame: BoxFrame::Named("chassis".into()),
            sensor_pose: Some(nalgebra::Isometry3::translation(0.0, 0.0, 2.0)),
            min_range_m: 0.0,
            ..body
        }),
        ..Hygiene::default()
    });
    assert_eq!(s.point_drops.self_box, 40, "{s:?}");
}

#[test]
fn every_point_dropped_is_an_error_naming_the_causes() {
    let dir = Scratch::new("allzero");
    let mut msgs = vehicle_tf();
    msgs.push(("/points", PC2, T0, cloud(T0, "lidar", 1, &[[0.0; 3]; 8])));
    let bag = write(&dir, "z.mcap", &mcap_bytes(&msgs));
    let e = fuse(&bag, "/points", &BagFuseParams::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("every point") && e.contains("zero (no return) 8"),
        "{e}"
    );
}

#[test]
fn start_fill_fills_the_start_patch_of_a_bag() {
    let dir = Scratch::new("fill");
    // Ground with a 1.5 m hole around the start (the lidar's blind spot).
    let pts: Vec<[f32; 3]> = ground(5.0)
        .into_iter()
        .filter(|p| p[0].abs() > 0.75 || p[1].abs() > 0.75)
        .collect();
    let mut msgs = vehicle_tf();
    msgs.push(("/points", PC2, T0, cloud(T0, "lidar", 1, &pts)));
    let bag = write(&dir, "f.mcap", &mcap_bytes(&msgs));
    let off = fuse(&bag, "/points", &BagFuseParams::default()).unwrap();
    assert_eq!(off.cells_inferred, 0);
    let mut params = BagFuseParams::default();
    params.fusion.start_fill = Some(StartFill::at(0.0, 0.0));
    let on = fuse(&bag, "/points", &params).unwrap();
    assert!(on.cells_inferred >= 40, "{on:?}");
    assert_eq!(on.cells_observed, off.cells_observed + on.cells_inferred);
}

/// Scans at T0 − 7 s (before the first map -> base_link), T0 + 3 s (after the
/// last), in an unknown frame, in a frame of another tree, and one that works.
fn dropped_scans_bag(dir: &Scratch, with_good: bool) -> PathBuf {
    let mut msgs = vehicle_tf();
    msgs.push((
        "/tf_static",
        TFM,
        T0,
        tf_bytes(vec![tf("world", "gps", T0, [0.0; 3])]),
    ));
    let pts = ground(2.0);
    let mut add = |ns: u64, frame: &'static str| {
        msgs.push(("/points", PC2, ns, cloud(ns, frame, 1, &pts)));
    };
    add(T0 - 7_000_000_000, "lidar");
    if with_good {
        add(T0 + 3_000_000_000, "lidar");
        add(T0 + 100_000_000, "camera_unknown");
        add(T0 + 200_000_000, "gps");
        add(T0 + 300_000_000, "lidar");
    }
    write(dir, "d.mcap", &mcap_bytes(&msgs))
}

#[test]
fn dropped_scans_are_counted_per_cause() {
    let dir = Scratch::new("causes");
    let path = dropped_scans_bag(&dir, true);
    let options = BagOptions {
        frame: Some("map".into()),
        ..BagOptions::default()
    };
    let mut bag = read_bag(&path, &options).unwrap();
    let causes: Vec<ScanDropCause> = (0..bag.len())
        .filter_map(|k| match bag.scan(k).unwrap() {
            ScanOutcome::Dropped { cause, .. } => Some(cause),
            ScanOutcome::Scan(_) => None,
        })
        .collect();
    let texts: Vec<String> = causes.iter().map(ToString::to_string).collect();
    assert_eq!(texts.len(), 4, "{texts:?}");
    assert_eq!(
        texts[0],
        "time outside the transform range: 7.000 s before the first transform map -> base_link"
    );
    assert_eq!(texts[1], "frame camera_unknown is absent from tf");
    assert_eq!(
        texts[2],
        "no chain of transforms between frames gps and map"
    );
    assert_eq!(
        texts[3],
        "time outside the transform range: 2.000 s after the last transform map -> base_link"
    );
    let (_, s, _) = fuse_bag(&mut bag, None, &BagFuseParams::default(), &mut |_, _| {}).unwrap();
    assert_eq!(s.scans_dropped, 4);
    let count = |k: &str| s.scan_drop_causes.get(k).copied().unwrap_or(0);
    assert_eq!(count("time before the first transform"), 1, "{s:?}");
    assert_eq!(count("time after the last transform"), 1);
    assert_eq!(count("frame absent from tf"), 1);
    assert_eq!(count("no chain between frames"), 1);
    assert!(
        s.warnings[0].contains("message 0") && s.warnings[0].contains("7.000 s before"),
        "{:?}",
        s.warnings
    );
}

#[test]
fn every_scan_dropped_names_the_cause_and_a_frame_that_works() {
    let dir = Scratch::new("allgone");
    let path = dropped_scans_bag(&dir, false);
    let options = BagOptions {
        frame: Some("map".into()),
        ..BagOptions::default()
    };
    let mut bag = read_bag(&path, &options).unwrap();
    let e = fuse_bag(&mut bag, None, &BagFuseParams::default(), &mut |_, _| {})
        .map(|_| ())
        .unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("every scan on /points was dropped (1 of 1)")
            && text.contains("7.000 s before the first transform map -> base_link")
            && text.contains("--frame base_link places every scan"),
        "{text}"
    );
    // The hint to hold the transform says how far it moves over the span (the
    // test vehicle drives 1 m in its one second of poses).
    assert!(
        text.contains(
            "--tf-tolerance 7.0 places them by holding transform map -> base_link 7.000 s \
             before its first sample; over its first 7.0 s it moves 1.00 m and 0.0°"
        ),
        "{text}"
    );
    // And it works, counted and warned.
    let mut bag = read_bag(
        &path,
        &BagOptions {
            frame: Some("map".into()),
            tf_tolerance_ns: 7_000_000_000,
            ..BagOptions::default()
        },
    )
    .unwrap();
    let (_, s, _) = fuse_bag(&mut bag, None, &BagFuseParams::default(), &mut |_, _| {}).unwrap();
    assert_eq!((s.scans_dropped, s.scans_held, s.increments), (0, 1, 1));
    assert!((s.max_held_s - 7.0).abs() < 1e-9, "{s:?}");
    assert!(
        s.warnings[0].contains("placed with --tf-tolerance")
            && s.warnings[0].contains("moves 1.00 m"),
        "{:?}",
        s.warnings
    );
    // And --frame base_link works.
    let mut bag = read_bag(
        &path,
        &BagOptions {
            frame: Some("base_link".into()),
            ..BagOptions::default()
        },
    )
    .unwrap();
    let (_, s, _) = fuse_bag(&mut bag, None, &BagFuseParams::default(), &mut |_, _| {}).unwrap();
    assert_eq!((s.scans_dropped, s.increments), (0, 1));
}

fn simple_messages() -> Vec<Msg> {
    let mut msgs = vehicle_tf();
    for k in 0..3u64 {
        let ns = T0 + 100_000_000 + k * 200_000_000;
        msgs.push(("/points", PC2, ns, cloud(ns, "lidar", 1, &ground(2.0))));
    }
    msgs
}

fn all_points(path: &Path) -> Vec<(u64, usize, f64)> {
    let mut bag = read_bag(path, &BagOptions::default()).unwrap();
    (0..bag.len())
        .map(|k| match bag.scan(k).unwrap() {
            ScanOutcome::Scan(s) => (
                s.stamp_ns,
                s.points.len(),
                s.points
                    .iter()
                    .map(|p| p.x_m + 3.0 * p.y_m + 7.0 * p.z_m)
                    .sum(),
            ),
            ScanOutcome::Dropped { .. } => panic!("dropped"),
        })
        .collect()
}

#[test]
fn bag_directories_follow_metadata_yaml() {
    let dir = Scratch::new("dirs");
    let msgs = simple_messages();
    let mcap = mcap_bytes(&msgs);
    // As ros2 bag record writes it.
    let bag = dir.0.join("rec");
    std::fs::create_dir(&bag).unwrap();
    std::fs::write(bag.join("rec_0.mcap"), &mcap).unwrap();
    std::fs::write(bag.join("metadata.yaml"), metadata("mcap", &["rec_0.mcap"])).unwrap();
    let from_dir = all_points(&bag);
    assert_eq!(from_dir.len(), 3);
    assert_eq!(from_dir, all_points(&bag.join("rec_0.mcap")));
    // Split into two files: the same scans.
    let (a, b) = msgs.split_at(msgs.len() - 1);
    let split = dir.0.join("split");
    std::fs::create_dir(&split).unwrap();
    std::fs::write(split.join("s_0.mcap"), mcap_bytes(a)).unwrap();
    std::fs::write(split.join("s_1.mcap"), mcap_bytes(b)).unwrap();
    std::fs::write(
        split.join("metadata.yaml"),
        metadata("mcap", &["s_0.mcap", "s_1.mcap"]),
    )
    .unwrap();
    assert_eq!(all_points(&split), from_dir);
    // metadata.yaml says sqlite3, but its file is missing.
    let e = |p: &Path| read_bag(p, &BagOptions::default()).unwrap_err().to_string();
    std::fs::write(
        bag.join("metadata.yaml"),
        metadata("sqlite3", &["rec_0.db3"]),
    )
    .unwrap();
    let t = e(&bag);
    assert!(
        t.contains("sqlite3")
            && t.contains("rec_0.db3")
            && t.contains("no such file")
            && t.contains("rec_0.mcap"),
        "{t}"
    );
    // … names an existing file of the other storage.
    std::fs::write(
        bag.join("metadata.yaml"),
        metadata("sqlite3", &["rec_0.mcap"]),
    )
    .unwrap();
    let t = e(&bag);
    assert!(
        t.contains("says storage sqlite3, but the file is mcap"),
        "{t}"
    );
    // … an unknown plugin, a compressed bag, not a bag at all.
    std::fs::write(
        bag.join("metadata.yaml"),
        metadata("rosbag_v1", &["rec_0.mcap"]),
    )
    .unwrap();
    assert!(e(&bag).contains("storage_identifier \"rosbag_v1\""));
    std::fs::write(
        bag.join("metadata.yaml"),
        metadata("mcap", &["rec_0.mcap"])
            .replace("compression_mode: \"\"", "compression_mode: FILE"),
    )
    .unwrap();
    assert!(e(&bag).contains("compressed bags are not supported"));
    std::fs::write(bag.join("metadata.yaml"), "hello: world\n").unwrap();
    assert!(e(&bag).contains("not a rosbag2 metadata file"));
    // Without metadata.yaml, a directory with one storage file is read.
    std::fs::remove_file(bag.join("metadata.yaml")).unwrap();
    assert_eq!(all_points(&bag), from_dir);
    let text = write(&dir, "notes.txt", b"not a bag at all");
    assert!(e(&text).contains("neither an MCAP file nor a sqlite3"));
}

#[test]
fn db3_bags_read_like_mcap_bags() {
    let dir = Scratch::new("db3");
    let msgs = simple_messages();
    let mcap = write(&dir, "same.mcap", &mcap_bytes(&msgs));
    let db3 = dir.0.join("same.db3");
    write_db3(&db3, &msgs);
    assert_eq!(all_points(&db3), all_points(&mcap));
    // In a directory, as ros2 bag record -s sqlite3 writes it.
    let bag = dir.0.join("rec");
    std::fs::create_dir(&bag).unwrap();
    std::fs::copy(&db3, bag.join("rec_0.db3")).unwrap();
    std::fs::write(
        bag.join("metadata.yaml"),
        metadata("sqlite3", &["rec_0.db3"]),
    )
    .unwrap();
    assert_eq!(all_points(&bag), all_points(&mcap));
    // Fusing gives the same summary.
    let a = fuse(&db3, "/points", &BagFuseParams::default()).unwrap();
    let b = fuse(&mcap, "/points", &BagFuseParams::default()).unwrap();
    assert_eq!(
        (a.cells_observed, a.increments, a.points_used),
        (b.cells_observed, b.increments, b.points_used)
    );
    // Limits hold before anything is loaded.
    let e = read_bag(
        &db3,
        &BagOptions {
            limits: terrain::recording::ReadLimits {
                max_total_message_bytes: 30_000,
                ..Default::default()
            },
            ..BagOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("the total point-cloud message size") && e.contains("same.db3"),
        "{e}"
    );
    // A broken file is an error naming it, never a panic.
    let mut bytes = std::fs::read(&db3).unwrap();
    let n = bytes.len();
    for b in bytes.iter_mut().skip(100).take(n / 2) {
        *b = 0xA5;
    }
    let broken = write(&dir, "broken.db3", &bytes);
    let e = read_bag(&broken, &BagOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("broken.db3"), "{e}");
}

#[test]
fn a_topic_of_another_type_is_refused_naming_its_type() {
    let dir = Scratch::new("types");
    let msgs: Vec<Msg> = vec![(
        "/velodyne_packets",
        "velodyne_msgs/msg/VelodyneScan",
        T0,
        vec![0, 1, 0, 0, 1, 2, 3, 4],
    )];
    let db3 = dir.0.join("packets.db3");
    write_db3(&db3, &msgs);
    let options = BagOptions {
        topic: "/velodyne_packets".into(),
        ..BagOptions::default()
    };
    let e = read_bag(&db3, &options).unwrap_err().to_string();
    assert!(
        e.contains(
            "/velodyne_packets is velodyne_msgs/msg/VelodyneScan (raw driver packets), not \
             sensor_msgs/msg/PointCloud2: convert it with the driver first"
        ),
        "{e}"
    );
    // The default topic: not there, and the bag has no PointCloud2 at all.
    let e = read_bag(&db3, &BagOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no channel on topic /points")
            && e.contains("/velodyne_packets [velodyne_msgs/msg/VelodyneScan]")
            && e.contains("convert it with the driver first"),
        "{e}"
    );
    // The same in MCAP; and a PointCloud2 topic under another name is suggested.
    let mcap = write(&dir, "p.mcap", &mcap_bytes(&msgs));
    let e = read_bag(&mcap, &options).unwrap_err().to_string();
    assert!(
        e.contains("velodyne_msgs/msg/VelodyneScan (raw driver packets)"),
        "{e}"
    );
    let mut other = simple_messages();
    for m in &mut other {
        if m.0 == "/points" {
            m.0 = "/os1_cloud_node/points";
        }
    }
    let e = read_bag(
        &write(&dir, "o.mcap", &mcap_bytes(&other)),
        &BagOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("give --topic /os1_cloud_node/points"), "{e}");
}
