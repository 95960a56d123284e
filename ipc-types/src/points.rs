//! Live point clouds: a sensor driver → the mapper on `vctp/sensor/points`
//! (`[Point]` payload in the sensor frame + [`PointsHeader`] with the sensor's
//! pose in the map frame). docs/ipc.md §9 documents every byte.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::wire_header;
use crate::PROTOCOL_VERSION;

/// Largest number of points one sample may carry (an OS1-128 scan is 131,072):
/// the subscriber refuses larger samples, so a driver cannot make the mapper
/// allocate without bound.
pub const MAX_POINTS_PER_SAMPLE: usize = 262_144;

/// Bits of [`PointsHeader::flags`].
pub mod points_flags {
    /// All bits defined by protocol v1 (none yet).
    pub const ALL: u32 = 0;
}

/// Values of [`Point::label`].
pub mod point_labels {
    /// No label: geometry only.
    pub const UNLABELLED: u16 = 0;
    /// Obstruction evidence (a building, a tree, a post).
    pub const OBSTRUCTION: u16 = 0xFFFF;
    // 1..=255: a vote for that surface catalogue ID; other values are refused
    // point by point (counted, the point is used as unlabelled).
}

/// One return in the sensor frame (16 bytes, little-endian).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("vctp.Point.v1")]
#[repr(C)]
pub struct Point {
    /// x in the sensor frame, m. Offset 0.
    pub x_m: f32,
    /// y in the sensor frame, m. Offset 4.
    pub y_m: f32,
    /// z in the sensor frame, m. Offset 8.
    pub z_m: f32,
    /// [`point_labels`]: 0 none, 1–255 surface ID, 0xFFFF obstruction. Offset 12.
    pub label: u16,
    /// Zero. Offset 14.
    pub reserved: u16,
}

impl Point {
    /// Encoded size in bytes.
    pub const SIZE: usize = 16;
}

wire_header!(
    stamp,
    /// User header of one point sample (96 bytes, little-endian): the stamp prefix
    /// ([`crate::header`]) with `flags` = [`points_flags`] and `stamp_ns` the
    /// acquisition time of the scan (the increment's stamp). The pose maps the sensor
    /// frame into the map frame: p_map = t + q · p_sensor.
    #[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
    #[type_name("vctp.PointsHeader.v1")]
    pub struct PointsHeader {
        /// Points in the payload (≤ [`MAX_POINTS_PER_SAMPLE`]). Offset 32.
        pub point_count: u32,
        /// Zero. Offset 36.
        pub reserved: u32,
        /// Sensor origin x in the map frame, m. Offset 40.
        pub pose_x_m: f64,
        /// Sensor origin y in the map frame, m. Offset 48.
        pub pose_y_m: f64,
        /// Sensor origin z in the map frame, m. Offset 56.
        pub pose_z_m: f64,
        /// Rotation sensor → map, quaternion x. Offset 64.
        pub qx: f64,
        /// Quaternion y. Offset 72.
        pub qy: f64,
        /// Quaternion z. Offset 80.
        pub qz: f64,
        /// Quaternion w. Offset 88.
        pub qw: f64,
    }
);

impl PointsHeader {
    /// Encoded size in bytes.
    pub const SIZE: usize = 96;

    /// Refuses a wrong version, unknown flags, a non-finite pose, a quaternion
    /// whose norm is not 1 (± 1e-3), too many points, or a payload of `len`
    /// points that differs from `point_count`.
    pub fn check(&self, len: usize) -> Result<(), PointsError> {
        if self.schema_version != PROTOCOL_VERSION {
            return Err(PointsError::SchemaVersion {
                found: self.schema_version,
                expected: PROTOCOL_VERSION,
            });
        }
        if self.flags & !points_flags::ALL != 0 {
            return Err(PointsError::UnknownFlags { flags: self.flags });
        }
        let pose = [
            ("pose_x_m", self.pose_x_m),
            ("pose_y_m", self.pose_y_m),
            ("pose_z_m", self.pose_z_m),
            ("qx", self.qx),
            ("qy", self.qy),
            ("qz", self.qz),
            ("qw", self.qw),
        ];
        if let Some((field, value)) = pose.iter().find(|(_, v)| !v.is_finite()) {
            return Err(PointsError::Pose {
                field,
                value: *value,
            });
        }
        let norm =
            (self.qx * self.qx + self.qy * self.qy + self.qz * self.qz + self.qw * self.qw).sqrt();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(PointsError::Quaternion { norm });
        }
        let need = self.point_count as usize;
        if need > MAX_POINTS_PER_SAMPLE {
            return Err(PointsError::TooMany { count: need });
        }
        if len != need {
            return Err(PointsError::PayloadLength { len, need });
        }
        Ok(())
    }
}

/// Why a received point sample is not valid protocol v1.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointsError {
    /// `schema_version` differs from [`PROTOCOL_VERSION`].
    #[error("points: schema_version is {found}, expected {expected}")]
    SchemaVersion {
        /// Found.
        found: u32,
        /// Expected.
        expected: u32,
    },
    /// Flag bits undefined in v1.
    #[error("points: flags {flags:#x} have bits undefined in protocol v1")]
    UnknownFlags {
        /// Flags found.
        flags: u32,
    },
    /// A pose field is NaN or infinite.
    #[error("points: pose field {field} is {value}, not finite")]
    Pose {
        /// Field name.
        field: &'static str,
        /// Value found.
        value: f64,
    },
    /// The rotation is not a unit quaternion.
    #[error("points: quaternion norm is {norm}, expected 1")]
    Quaternion {
        /// Norm found.
        norm: f64,
    },
    /// `point_count` above [`MAX_POINTS_PER_SAMPLE`].
    #[error("points: point_count {count} exceeds {MAX_POINTS_PER_SAMPLE}")]
    TooMany {
        /// Count announced.
        count: usize,
    },
    /// The payload length differs from `point_count`.
    #[error("points: payload has {len} points, header says {need}")]
    PayloadLength {
        /// Points present.
        len: usize,
        /// Points announced.
        need: usize,
    },
}
