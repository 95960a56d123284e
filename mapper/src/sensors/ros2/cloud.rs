//! `sensor_msgs/msg/PointCloud2` byte decoding by the message's own `fields`:
//! x, y, z (any numeric datatype) and an optional label field (an integer
//! datatype), at any offset and in any order, any point step and row step, either
//! byte order (`is_bigendian`). Pure; a layout that does not fit its bytes is a
//! [`CloudError`] naming the field.

use super::cdr::{PointCloud2, PointField};

/// A point in the cloud's frame, m, with its label if the cloud has one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudPoint {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// z, m.
    pub z_m: f64,
    /// Value of the label field (`None` if no label field is configured).
    pub label: Option<u32>,
}

/// The finite points of one cloud and how many were dropped.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CloudPoints {
    /// Points with finite x, y and z, in row-major order.
    pub points: Vec<CloudPoint>,
    /// Points in the message (`width × height`).
    pub total: usize,
    /// Points dropped because x, y or z is NaN or infinite.
    pub non_finite: usize,
}

/// Why a cloud's layout does not fit its bytes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("field {field}: {problem}")]
pub struct CloudError {
    /// The field (`x`, `label`, `point_step`, `row_step`, `data`, …).
    pub field: String,
    /// What is wrong.
    pub problem: String,
}

fn bad(field: &str, problem: String) -> CloudError {
    CloudError {
        field: field.to_string(),
        problem,
    }
}

/// A PointField datatype (sensor_msgs/msg/PointField constants).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Datatype {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Datatype {
    fn of(code: u8) -> Option<Self> {
        Some(match code {
            1 => Self::I8,
            2 => Self::U8,
            3 => Self::I16,
            4 => Self::U16,
            5 => Self::I32,
            6 => Self::U32,
            7 => Self::F32,
            8 => Self::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }
}

/// One field to read: offset within a point and datatype.
#[derive(Debug, Clone, Copy)]
struct Slot {
    offset: usize,
    datatype: Datatype,
}

impl Slot {
    /// Reads the value at `point` (a slice of exactly `point_step` bytes, which
    /// the layout check guarantees covers `offset + size`).
    fn read(self, point: &[u8], big_endian: bool) -> f64 {
        let Some(b) = point.get(self.offset..self.offset + self.datatype.size()) else {
            return f64::NAN;
        };
        macro_rules! num {
            ($t:ty, $n:literal) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(b);
                if big_endian {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        match self.datatype {
            Datatype::I8 => f64::from(b[0] as i8),
            Datatype::U8 => f64::from(b[0]),
            Datatype::I16 => num!(i16, 2),
            Datatype::U16 => num!(u16, 2),
            Datatype::I32 => num!(i32, 4),
            Datatype::U32 => num!(u32, 4),
            Datatype::F32 => num!(f32, 4),
            Datatype::F64 => num!(f64, 8),
        }
    }
}

fn slot(fields: &[PointField], name: &str, point_step: usize) -> Result<Slot, CloudError> {
    let mut found = fields.iter().filter(|f| f.name == name);
    let Some(f) = found.next() else {
        let names: Vec<&str> = fields.iter().map(|f| f.name.as_str()).collect();
        return Err(bad(name, format!("not among the cloud's fields {names:?}")));
    };
    if found.next().is_some() {
        return Err(bad(name, "declared more than once".to_string()));
    }
    let datatype = Datatype::of(f.datatype).ok_or_else(|| {
        bad(
            name,
            format!(
                "datatype {} is not a PointField datatype (1..=8)",
                f.datatype
            ),
        )
    })?;
    if f.count == 0 {
        return Err(bad(name, "count is 0".to_string()));
    }
    let offset = f.offset as usize;
    let end = offset.checked_add(datatype.size());
    if end.is_none_or(|end| end > point_step) {
        return Err(bad(
            name,
            format!(
                "offset {} + size {} does not fit in point_step {point_step}",
                f.offset,
                datatype.size()
            ),
        ));
    }
    Ok(Slot { offset, datatype })
}

/// Decodes the points of `cloud`: x, y and z must be fields of the message, and
/// `label_field` too if given (an integer datatype, or a float one whose values
/// are whole numbers, as some tools store classes). Non-finite points are dropped
/// and counted.
pub fn decode_points(
    cloud: &PointCloud2<'_>,
    label_field: Option<&str>,
) -> Result<CloudPoints, CloudError> {
    let point_step = cloud.point_step as usize;
    let row_step = cloud.row_step as usize;
    let (width, height) = (cloud.width as usize, cloud.height as usize);
    let x = slot(&cloud.fields, "x", point_step)?;
    let y = slot(&cloud.fields, "y", point_step)?;
    let z = slot(&cloud.fields, "z", point_step)?;
    let label = match label_field {
        Some(name) => {
            let s = slot(&cloud.fields, name, point_step)?;
            Some((name, s))
        }
        None => None,
    };
    let row_bytes = width.checked_mul(point_step);
    if row_bytes.is_none_or(|b| b > row_step) {
        return Err(bad(
            "row_step",
            format!("row_step {row_step} is less than width {width} × point_step {point_step}"),
        ));
    }
    let need = row_step.checked_mul(height);
    if need != Some(cloud.data.len()) {
        return Err(bad(
            "data",
            format!(
                "{} bytes, but height {height} × row_step {row_step} needs {}",
                cloud.data.len(),
                need.map_or("more than usize".to_string(), |n| n.to_string())
            ),
        ));
    }
    let total = width * height;
    let mut out = CloudPoints {
        points: Vec::with_capacity(total),
        total,
        non_finite: 0,
    };
    let big = cloud.is_bigendian;
    for row in cloud.data.chunks_exact(row_step.max(1)).take(height) {
        for point in row.chunks_exact(point_step.max(1)).take(width) {
            let (px, py, pz) = (x.read(point, big), y.read(point, big), z.read(point, big));
            if !(px.is_finite() && py.is_finite() && pz.is_finite()) {
                out.non_finite += 1;
                continue;
            }
            let label = match label {
                None => None,
                Some((name, s)) => {
                    let v = s.read(point, big);
                    if !(v >= 0.0 && v <= f64::from(u32::MAX) && v.fract() == 0.0) {
                        return Err(bad(
                            name,
                            format!(
                                "point {} has the label {v} (labels are whole numbers 0–{})",
                                out.points.len(),
                                u32::MAX
                            ),
                        ));
                    }
                    Some(v as u32)
                }
            };
            out.points.push(CloudPoint {
                x_m: px,
                y_m: py,
                z_m: pz,
                label,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::sensors::ros2::cdr::{Header, Time};

    fn field(name: &str, offset: u32, datatype: u8) -> PointField {
        PointField {
            name: name.to_string(),
            offset,
            datatype,
            count: 1,
        }
    }

    fn cloud<'a>(
        fields: Vec<PointField>,
        step: u32,
        width: u32,
        data: &'a [u8],
    ) -> PointCloud2<'a> {
        PointCloud2 {
            header: Header {
                stamp: Time { sec: 1, nanosec: 0 },
                frame_id: "lidar".into(),
            },
            height: 1,
            width,
            fields,
            is_bigendian: false,
            point_step: step,
            row_step: step * width,
            data,
            is_dense: false,
        }
    }

    #[test]
    fn fields_in_any_order_and_nan_dropped() {
        let mut data = Vec::new();
        for (x, y, z, l) in [(1.0f32, 2.0f32, 3.0f32, 7u16), (f32::NAN, 0.0, 0.0, 1)] {
            data.extend_from_slice(&l.to_le_bytes());
            data.extend_from_slice(&[0, 0]);
            data.extend_from_slice(&z.to_le_bytes());
            data.extend_from_slice(&x.to_le_bytes());
            data.extend_from_slice(&y.to_le_bytes());
        }
        let fields = vec![
            field("label", 0, 4),
            field("z", 4, 7),
            field("x", 8, 7),
            field("y", 12, 7),
        ];
        let c = cloud(fields, 16, 2, &data);
        let p = decode_points(&c, Some("label")).unwrap();
        assert_eq!((p.total, p.non_finite, p.points.len()), (2, 1, 1));
        assert_eq!(
            p.points[0],
            CloudPoint {
                x_m: 1.0,
                y_m: 2.0,
                z_m: 3.0,
                label: Some(7)
            }
        );
    }

    #[test]
    fn inconsistent_layouts_name_the_field() {
        let data = [0u8; 24];
        let ok = || vec![field("x", 0, 7), field("y", 4, 7), field("z", 8, 7)];
        // z does not fit in a 10-byte point.
        let e = decode_points(&cloud(ok(), 10, 2, &data[..20]), None).unwrap_err();
        assert_eq!(e.field, "z");
        // 2 points of 12 bytes need 24 bytes, not 20.
        let mut c = cloud(ok(), 12, 2, &data[..20]);
        c.row_step = 24;
        assert_eq!(decode_points(&c, None).unwrap_err().field, "data");
        // row_step shorter than a row.
        c.row_step = 12;
        assert_eq!(decode_points(&c, None).unwrap_err().field, "row_step");
        // A missing configured label, a bad datatype.
        let c = cloud(ok(), 12, 2, &data);
        assert_eq!(decode_points(&c, Some("class")).unwrap_err().field, "class");
        let c = cloud(
            vec![field("x", 0, 9), field("y", 4, 7), field("z", 8, 7)],
            12,
            2,
            &data,
        );
        assert_eq!(decode_points(&c, None).unwrap_err().field, "x");
        // A float label (datatype 7, f32) is read when its values are whole
        // numbers (here z, 0.0), and refused naming the point otherwise.
        let mut f = ok();
        f.push(field("label", 8, 7));
        let c = cloud(f.clone(), 12, 2, &data);
        let labels: Vec<_> = decode_points(&c, Some("label"))
            .unwrap()
            .points
            .iter()
            .map(|p| p.label)
            .collect();
        assert_eq!(labels, [Some(0), Some(0)]);
        let mut half = data;
        half[20..24].copy_from_slice(&6.5f32.to_le_bytes());
        let c = cloud(f, 12, 2, &half);
        let e = decode_points(&c, Some("label")).unwrap_err();
        assert_eq!(e.field, "label");
        assert!(
            e.problem.contains("point 1 has the label 6.5"),
            "{}",
            e.problem
        );
        // Huge declared offsets do not overflow.
        let c = cloud(
            vec![field("x", u32::MAX, 8), field("y", 4, 7), field("z", 8, 7)],
            12,
            2,
            &data,
        );
        assert_eq!(decode_points(&c, None).unwrap_err().field, "x");
    }

    #[test]
    fn big_endian_float64() {
        let mut data = Vec::new();
        for v in [1.5f64, -2.0, 0.25] {
            data.extend_from_slice(&v.to_be_bytes());
        }
        let mut c = cloud(
            vec![field("x", 0, 8), field("y", 8, 8), field("z", 16, 8)],
            24,
            1,
            &data,
        );
        c.is_bigendian = true;
        let p = decode_points(&c, None).unwrap();
        assert_eq!(
            (p.points[0].x_m, p.points[0].y_m, p.points[0].z_m),
            (1.5, -2.0, 0.25)
        );
    }
}
