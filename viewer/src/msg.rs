//! The Foxglove message types the view publishes, as the JSON the official JSON
//! schemas describe (`docs/foxglove-schemas/`, [`crate::schema`]): field names as in
//! the schemas, enums as their integer values, `Grid.data` as base64, times as
//! `{sec, nsec}`. Only the fields and primitives we use are modelled; every field of
//! a struct is always written (the schemas require none, Foxglove fills defaults).
//!
//! Why JSON and not the SDK's protobuf types: the JSON of these structs is exactly
//! what the stored official schemas validate, so the recording's messages can be
//! checked against them by an independent validator (docs/decisions.md, "Foxglove
//! view"). The SDK's own serde support writes enums as names, which those schemas
//! do not accept.

use base64::Engine;
use serde::{Serialize, Serializer};

/// Serialises field-less enums as their `u8` code (Foxglove's JSON enum values).
macro_rules! serialize_as_u8 {
    ($($t:ty),+) => {
        $(impl Serialize for $t {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_u8(*self as u8)
            }
        })+
    };
}

serialize_as_u8!(NumericType, LineType, DeletionType);

/// A time, seconds and nanoseconds since the Unix epoch (`time` in the schemas).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Timestamp {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, 0..=999,999,999.
    pub nsec: u32,
}

impl Timestamp {
    /// The time `ns` nanoseconds after the epoch (saturating at u32 seconds).
    pub fn from_ns(ns: u64) -> Self {
        let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
        // < 1e9 always fits in u32.
        let nsec = u32::try_from(ns % 1_000_000_000).unwrap_or(0);
        Self { sec, nsec }
    }
}

/// A signed duration (`duration` in the schemas); zero = forever for lifetimes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, 0..=999,999,999.
    pub nsec: u32,
}

/// `foxglove.Vector2`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Vector2 {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
}

/// `foxglove.Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Vector3 {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

/// `foxglove.Point3`.
pub type Point3 = Vector3;

/// `foxglove.Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// A rotation by `psi_rad` about +z (counter-clockwise seen from above).
    pub fn yaw(psi_rad: f64) -> Self {
        let h = 0.5 * psi_rad;
        Self {
            x: 0.0,
            y: 0.0,
            z: h.sin(),
            w: h.cos(),
        }
    }
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// `foxglove.Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Pose {
    /// Position, m.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// At (x, y, z) m, rotated by `psi_rad` about +z.
    pub fn at(x: f64, y: f64, z: f64, psi_rad: f64) -> Self {
        Self {
            position: Vector3 { x, y, z },
            orientation: Quaternion::yaw(psi_rad),
        }
    }
}

/// `foxglove.Color`, each channel 0..1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha (1 = opaque).
    pub a: f64,
}

impl Color {
    /// A colour from its channels.
    pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Self {
        Self { r, g, b, a }
    }
}

/// `foxglove.NumericType` values (the schema's integer enum).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NumericType {
    /// 1: unsigned 8-bit integer.
    Uint8 = 1,
    /// 7: 32-bit float (little-endian).
    Float32 = 7,
}

impl NumericType {
    /// Bytes per value.
    pub fn size(self) -> u32 {
        match self {
            NumericType::Uint8 => 1,
            NumericType::Float32 => 4,
        }
    }
}

/// `foxglove.PackedElementField`: one field of each grid cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PackedElementField {
    /// Field name (what Foxglove offers as "color field").
    pub name: String,
    /// Byte offset within the cell.
    pub offset: u32,
    /// Value type.
    #[serde(rename = "type")]
    pub kind: NumericType,
}

fn base64_bytes<S: Serializer>(bytes: &[u8], s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&base64::engine::general_purpose::STANDARD.encode(bytes))
}

/// `foxglove.Grid`: a 2D grid of packed cells in the x-y plane of `pose`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    /// Time of the grid.
    pub timestamp: Timestamp,
    /// Frame of reference.
    pub frame_id: String,
    /// The grid's corner (cell (0, 0)'s outer corner) in the frame.
    pub pose: Pose,
    /// Columns (x).
    pub column_count: u32,
    /// Cell size, m.
    pub cell_size: Vector2,
    /// Bytes per row.
    pub row_stride: u32,
    /// Bytes per cell.
    pub cell_stride: u32,
    /// The fields of a cell.
    pub fields: Vec<PackedElementField>,
    /// Cells, row-major from the origin corner (written as base64).
    #[serde(serialize_with = "base64_bytes")]
    pub data: Vec<u8>,
}

/// `foxglove.LineType` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineType {
    /// 0: connected segments 0-1, 1-2, ….
    Strip = 0,
    /// 1: closed polygon.
    Loop = 1,
}

/// `foxglove.LinePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePrimitive {
    /// Strip or loop.
    #[serde(rename = "type")]
    pub kind: LineType,
    /// Origin of the points.
    pub pose: Pose,
    /// Line width (m, or pixels when `scale_invariant`).
    pub thickness: f64,
    /// Width in pixels instead of metres.
    pub scale_invariant: bool,
    /// Vertices.
    pub points: Vec<Point3>,
    /// Colour of the whole line (when `colors` is empty).
    pub color: Color,
    /// Per-vertex colours (empty, or one per point).
    pub colors: Vec<Color>,
    /// Vertex indices (empty: all points in order).
    pub indices: Vec<u32>,
}

/// `foxglove.CubePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Edge lengths, m.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.ArrowPrimitive` (points along +x of its pose).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArrowPrimitive {
    /// Tail position and direction.
    pub pose: Pose,
    /// Shaft length, m.
    pub shaft_length: f64,
    /// Shaft diameter, m.
    pub shaft_diameter: f64,
    /// Head length, m.
    pub head_length: f64,
    /// Head diameter, m.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.TextPrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TextPrimitive {
    /// Position.
    pub pose: Pose,
    /// Always face the camera.
    pub billboard: bool,
    /// Font size (pixels when `scale_invariant`).
    pub font_size: f64,
    /// Size in pixels instead of metres.
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// `foxglove.KeyValuePair` (entity metadata, shown by Foxglove's inspector).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// A primitive list the view never fills (the schema requires the key): always `[]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoPrimitives;

impl Serialize for NoPrimitives {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(std::iter::empty::<u8>())
    }
}

/// `foxglove.SceneEntity`: primitives replaced as a whole by the next entity with
/// the same `id` on the same topic.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntity {
    /// Time of the entity.
    pub timestamp: Timestamp,
    /// Frame of reference.
    pub frame_id: String,
    /// Identity (unique per topic).
    pub id: String,
    /// Zero: visible until replaced or deleted.
    pub lifetime: Duration,
    /// Whether the entity moves with its frame.
    pub frame_locked: bool,
    /// Key-value metadata.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Cubes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres (none).
    pub spheres: NoPrimitives,
    /// Cylinders (none).
    pub cylinders: NoPrimitives,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists (none).
    pub triangles: NoPrimitives,
    /// Texts.
    pub texts: Vec<TextPrimitive>,
    /// Models (none).
    pub models: NoPrimitives,
}

impl SceneEntity {
    /// An empty entity `id` in `frame_id` at `timestamp`, visible until replaced.
    pub fn new(id: &str, frame_id: &str, timestamp: Timestamp) -> Self {
        Self {
            timestamp,
            frame_id: frame_id.to_string(),
            id: id.to_string(),
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: NoPrimitives,
            cylinders: NoPrimitives,
            lines: Vec::new(),
            triangles: NoPrimitives,
            texts: Vec::new(),
            models: NoPrimitives,
        }
    }

    /// Adds a metadata pair.
    pub fn with_meta(mut self, key: &str, value: impl ToString) -> Self {
        self.metadata.push(KeyValuePair {
            key: key.to_string(),
            value: value.to_string(),
        });
        self
    }
}

/// `foxglove.SceneEntityDeletionType` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeletionType {
    /// 0: the entity with the given id.
    MatchingId = 0,
}

/// `foxglove.SceneEntityDeletion`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntityDeletion {
    /// Entities older than this are deleted.
    pub timestamp: Timestamp,
    /// Kind of deletion.
    #[serde(rename = "type")]
    pub kind: DeletionType,
    /// Entity id (for `MatchingId`).
    pub id: String,
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct SceneUpdate {
    /// Entities to remove first.
    pub deletions: Vec<SceneEntityDeletion>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_split_seconds_and_nanoseconds() {
        assert_eq!(
            Timestamp::from_ns(1_500_000_000_123),
            Timestamp {
                sec: 1500,
                nsec: 123
            }
        );
        assert_eq!(Timestamp::from_ns(u64::MAX).sec, u32::MAX);
    }

    #[test]
    fn yaw_quaternion_rotates_about_z() {
        let q = Quaternion::yaw(std::f64::consts::FRAC_PI_2);
        assert!((q.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert!((q.w - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert!((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0).abs() < 1e-12);
    }

    #[test]
    fn enums_and_bytes_serialise_as_the_schemas_want() {
        let f = PackedElementField {
            name: "k".into(),
            offset: 0,
            kind: NumericType::Float32,
        };
        let v = serde_json::to_value(&f).unwrap_or_default();
        assert_eq!(v["type"], 7);
        let g = Grid {
            timestamp: Timestamp::default(),
            frame_id: "map".into(),
            pose: Pose::default(),
            column_count: 1,
            cell_size: Vector2 { x: 1.0, y: 1.0 },
            row_stride: 3,
            cell_stride: 3,
            fields: vec![],
            data: vec![0xff, 0x00, 0x10],
        };
        let v = serde_json::to_value(&g).unwrap_or_default();
        assert_eq!(v["data"], "/wAQ");
        let d = SceneEntityDeletion {
            timestamp: Timestamp::default(),
            kind: DeletionType::MatchingId,
            id: "x".into(),
        };
        assert_eq!(serde_json::to_value(&d).unwrap_or_default()["type"], 0);
    }
}
