//! CDR decoding (and encoding, for tests and tools) of the two ROS 2 messages a bag input uses
//! (`sensor_msgs/msg/PointCloud2`, `tf2_msgs/msg/TFMessage`), with the
//! `cdr-encoding` serde deserializer. Pure: bytes in, typed messages out; every
//! failure is a [`CdrError`] naming what was wrong.

use byteorder::{BigEndian, LittleEndian};
use serde::{Deserialize, Serialize};

/// Why a CDR message does not decode.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// Shorter than the 4-byte encapsulation header.
    #[error("{len} bytes, shorter than the 4-byte CDR encapsulation header")]
    Short {
        /// Message length, bytes.
        len: usize,
    },
    /// The encapsulation is not plain CDR (e.g. a parameter list or XCDR2).
    #[error(
        "unsupported CDR representation 0x{0:04x} (only plain CDR: 0x0000 big-endian, 0x0001 little-endian)"
    )]
    Representation(u16),
    /// The serde deserializer refused the bytes (truncated, bad string, …).
    #[error("{0}")]
    Body(String),
    /// A header stamp is out of range.
    #[error("header stamp sec {sec} nanosec {nanosec} is not a time after 1970 (nanosec < 10^9)")]
    Stamp {
        /// Seconds field.
        sec: i32,
        /// Nanoseconds field.
        nanosec: u32,
    },
}

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub struct Time {
    /// Seconds since 1970.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// The time in nanoseconds since 1970.
    pub fn ns(&self) -> Result<u64, CdrError> {
        if self.sec < 0 || self.nanosec >= 1_000_000_000 {
            return Err(CdrError::Stamp {
                sec: self.sec,
                nanosec: self.nanosec,
            });
        }
        Ok(self.sec as u64 * 1_000_000_000 + u64::from(self.nanosec))
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
pub struct Header {
    /// Acquisition time.
    pub stamp: Time,
    /// Frame of the data.
    pub frame_id: String,
}

/// `sensor_msgs/msg/PointField`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
pub struct PointField {
    /// Field name (`x`, `y`, `z`, `intensity`, …).
    pub name: String,
    /// Byte offset within a point.
    pub offset: u32,
    /// Datatype code (1 INT8 … 8 FLOAT64).
    pub datatype: u8,
    /// Elements in the field.
    pub count: u32,
}

/// `sensor_msgs/msg/PointCloud2`, borrowing its point bytes.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
pub struct PointCloud2<'a> {
    /// Stamp and frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Points per row.
    pub width: u32,
    /// The point layout.
    pub fields: Vec<PointField>,
    /// Byte order of `data`.
    pub is_bigendian: bool,
    /// Bytes per point.
    pub point_step: u32,
    /// Bytes per row.
    pub row_step: u32,
    /// `height × row_step` bytes of points.
    #[serde(borrow)]
    pub data: &'a [u8],
    /// Whether there are no invalid points (not trusted).
    pub is_dense: bool,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// `geometry_msgs/msg/Transform`: the child frame's pose in the parent frame.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct Transform {
    /// Translation, m.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// Child frame.
    pub child_frame_id: String,
    /// Child pose in the parent.
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

/// Decodes one CDR-encapsulated message: the 4-byte encapsulation header picks
/// the byte order (plain CDR only), alignment counts from the byte after it.
pub fn decode<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<T, CdrError> {
    let (head, body) = match (bytes.get(..4), bytes.get(4..)) {
        (Some(h), Some(b)) => (h, b),
        _ => return Err(CdrError::Short { len: bytes.len() }),
    };
    let representation = u16::from_be_bytes([head[0], head[1]]);
    let decoded = match representation {
        0x0000 => cdr_encoding::from_bytes::<T, BigEndian>(body),
        0x0001 => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        other => return Err(CdrError::Representation(other)),
    };
    decoded
        .map(|(value, _consumed)| value)
        .map_err(|e| CdrError::Body(e.to_string()))
}

/// Encodes `value` as a CDR-encapsulated message (plain CDR, the given byte order).
pub fn encode<T: Serialize>(value: &T, little_endian: bool) -> Result<Vec<u8>, CdrError> {
    let body = if little_endian {
        cdr_encoding::to_vec::<T, LittleEndian>(value)
    } else {
        cdr_encoding::to_vec::<T, BigEndian>(value)
    }
    .map_err(|e| CdrError::Body(e.to_string()))?;
    let mut out = vec![0, u8::from(little_endian), 0, 0];
    out.extend_from_slice(&body);
    Ok(out)
}
