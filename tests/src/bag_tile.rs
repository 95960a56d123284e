//! Big ROS 2 bags for the streaming tests (docs/reliability.md §5): a bag's point
//! clouds repeated `n` times, each copy's header stamps shifted by `step_ns`,
//! written with zstd chunks; other messages (tf) once. Optionally the copies are
//! written in reverse time order (the reader must still fuse them in stamp order).

use mapper::sensors::ros2::cdr::{encode, Header, PointCloud2, PointField, Time};
use mcap::records::MessageHeader;
use mcap::{Compression, WriteOptions};
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

/// A one-frame bag of `points` points (xyz float32, point_step 16) on `/points` in
/// frame `lidar` (no tf): a gently rolling 100 × 100 m patch seen from 2 m up.
pub fn write_frame_bag(path: &Path, points: usize, stamp_ns: u64) {
    let mut data = Vec::with_capacity(points * 16);
    let side = (points as f64).sqrt().ceil() as usize;
    for k in 0..points {
        let (i, j) = ((k % side) as f32, (k / side) as f32);
        let x = i * 100.0 / side as f32 - 50.0;
        let y = j * 100.0 / side as f32 - 50.0;
        let z = -2.0 + 0.3 * (x * 0.1).sin() + 0.2 * (y * 0.07).cos();
        for v in [x, y, z, 0.0f32] {
            data.extend_from_slice(&v.to_le_bytes());
        }
    }
    let msg = PointCloud2 {
        header: Header {
            stamp: Time {
                sec: (stamp_ns / 1_000_000_000) as i32,
                nanosec: (stamp_ns % 1_000_000_000) as u32,
            },
            frame_id: "lidar".into(),
        },
        height: 1,
        width: points as u32,
        // x, y, z float32 (datatype 7) at 0, 4, 8.
        fields: [("x", 0), ("y", 4), ("z", 8)]
            .map(|(name, offset)| PointField {
                name: name.into(),
                offset,
                datatype: 7,
                count: 1,
            })
            .to_vec(),
        is_bigendian: false,
        point_step: 16,
        row_step: 16 * points as u32,
        data: &data,
        is_dense: true,
    };
    let bytes = encode(&msg, true).unwrap();
    let messages = vec![Message {
        topic: "/points".into(),
        schema: "sensor_msgs/msg/PointCloud2".into(),
        log_time: stamp_ns,
        data: bytes,
    }];
    write(path, &messages, 1, 0, false);
}

/// One message of a bag.
struct Message {
    topic: String,
    schema: String,
    log_time: u64,
    data: Vec<u8>,
}

/// The messages of the MCAP file `src`, in file order.
fn read(src: &Path) -> Vec<Message> {
    let bytes = std::fs::read(src).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            Message {
                topic: m.channel.topic.clone(),
                schema: m
                    .channel
                    .schema
                    .as_ref()
                    .map_or(String::new(), |s| s.name.clone()),
                log_time: m.log_time,
                data: m.data.into_owned(),
            }
        })
        .collect()
}

/// `data` (a little-endian CDR message starting with a header) with its stamp
/// moved `shift_ns` later.
fn shifted(data: &[u8], shift_ns: u64) -> Vec<u8> {
    let mut d = data.to_vec();
    let sec = i32::from_le_bytes(d[4..8].try_into().unwrap());
    let nsec = u32::from_le_bytes(d[8..12].try_into().unwrap());
    let ns = sec as u64 * 1_000_000_000 + u64::from(nsec) + shift_ns;
    d[4..8].copy_from_slice(&((ns / 1_000_000_000) as i32).to_le_bytes());
    d[8..12].copy_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
    d
}

/// Writes `messages` to `out`: the PointCloud2 ones `n` times (copy `i` shifted
/// by `i * step_ns`; copies in reverse order if `reverse`), the others once.
fn write(out: &Path, messages: &[Message], n: usize, step_ns: u64, reverse: bool) {
    let file = BufWriter::new(std::fs::File::create(out).unwrap());
    let mut w = WriteOptions::new()
        .profile("ros2")
        .compression(Some(Compression::Zstd))
        .create(file)
        .unwrap();
    let mut channels: BTreeMap<String, u16> = BTreeMap::new();
    let mut seq = 0u32;
    let copies: Vec<usize> = if reverse {
        (0..n).rev().collect()
    } else {
        (0..n).collect()
    };
    for (c, &i) in copies.iter().enumerate() {
        for m in messages {
            let cloud = m.schema == "sensor_msgs/msg/PointCloud2";
            if !cloud && c > 0 {
                continue;
            }
            let id = match channels.get(&m.topic) {
                Some(id) => *id,
                None => {
                    let s = w.add_schema(&m.schema, "ros2msg", b"").unwrap();
                    let id = w.add_channel(s, &m.topic, "cdr", &BTreeMap::new()).unwrap();
                    channels.insert(m.topic.clone(), id);
                    id
                }
            };
            let shift = if cloud { i as u64 * step_ns } else { 0 };
            let data = if cloud {
                shifted(&m.data, shift)
            } else {
                m.data.clone()
            };
            let header = MessageHeader {
                channel_id: id,
                sequence: seq,
                log_time: m.log_time + shift,
                publish_time: m.log_time + shift,
            };
            seq += 1;
            w.write_to_known_channel(&header, &data).unwrap();
        }
    }
    w.finish().unwrap();
}

/// The MCAP bag `src` with its clouds repeated `n` times, `step_ns` apart, into
/// `out` (see the module docs).
pub fn tile_bag(src: &Path, n: usize, step_ns: u64, reverse: bool, out: &Path) {
    write(out, &read(src), n, step_ns, reverse);
}
