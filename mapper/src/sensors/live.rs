//! Live point samples (`vctp/sensor/points`, docs/ipc.md §9) turned into
//! registered points for fusion: each return judged in the sensor frame by the
//! shared hygiene filters ([`crate::sensors::hygiene`]: non-finite, zero, self box,
//! range), moved into the map frame with the sample's pose, cropped, its wire
//! label decoded. Pure (no IPC).

use ipc_types::{point_labels, PointsError, PointsHeader};
use nalgebra::{Isometry3, Quaternion, UnitQuaternion, Vector3};

use crate::fusion::{Point, PointLabel};
use crate::sensors::hygiene::{BoxFrame, DropCounts, Filters, HygieneError, PointFilter, Verdict};
use terrain::map::MAX_SURFACE_ID;

/// What converting one sample gave besides the points.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LiveCounts {
    /// Points whose label is neither 0, a surface ID nor 0xFFFF (used unlabelled).
    pub bad_labels: usize,
    /// Returns dropped, per cause.
    pub drops: DropCounts,
}

/// The wire label as fusion's label (`None` for an undefined code).
pub fn decode_label(label: u16) -> Option<PointLabel> {
    match label {
        point_labels::UNLABELLED => Some(PointLabel::Unlabelled),
        point_labels::OBSTRUCTION => Some(PointLabel::Obstruction),
        l if l >= 1 && l <= u16::from(MAX_SURFACE_ID) => Some(PointLabel::Surface(l as u8)),
        _ => None,
    }
}

/// The sensor → self-box-frame transform for live samples, which carry no tf: the
/// identity for a box in the sensor frame, else the box file's `sensor_pose`
/// (required: the error says so).
pub fn live_box_pose(filters: &Filters) -> Result<Option<Isometry3<f64>>, HygieneError> {
    let Some(b) = &filters.self_box else {
        return Ok(None);
    };
    match (&b.frame, b.sensor_pose) {
        (BoxFrame::Sensor, _) => Ok(Some(Isometry3::identity())),
        (BoxFrame::Named(_), Some(pose)) => Ok(Some(pose)),
        (BoxFrame::Named(f), None) => Err(HygieneError(format!(
            "live points carry no tf: the self box in frame {f} needs [sensor_pose] (where the \
             sensor sits in {f}) in its file, or frame = \"sensor\""
        ))),
    }
}

/// Checks `header` against the payload and writes the kept points, in the map
/// frame, into `out` (cleared first). `filters` judge each return in the sensor
/// frame (`box_pose` from [`live_box_pose`]), then the crop in the map frame.
pub fn to_map_points(
    header: &PointsHeader,
    points: &[ipc_types::Point],
    filters: &Filters,
    box_pose: Option<Isometry3<f64>>,
    out: &mut Vec<Point>,
) -> Result<LiveCounts, PointsError> {
    header.check(points.len())?;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(
        header.qw, header.qx, header.qy, header.qz,
    ));
    let t = Vector3::new(header.pose_x_m, header.pose_y_m, header.pose_z_m);
    let filter = PointFilter::new(filters.ranges, filters.self_box.as_ref().zip(box_pose));
    let mut counts = LiveCounts::default();
    out.clear();
    out.reserve(points.len());
    for p in points {
        let (x, y, z) = (f64::from(p.x_m), f64::from(p.y_m), f64::from(p.z_m));
        let verdict = filter.judge(x, y, z);
        if verdict != Verdict::Keep {
            counts.drops.count(verdict);
            continue;
        }
        let v = t + q * Vector3::new(x, y, z);
        if let Some(crop) = &filters.crop {
            if !crop.contains(v.x, v.y) {
                counts.drops.count(Verdict::Crop);
                continue;
            }
        }
        let label = decode_label(p.label).unwrap_or_else(|| {
            counts.bad_labels += 1;
            PointLabel::Unlabelled
        });
        out.push(Point::labelled(v.x, v.y, v.z, label));
    }
    Ok(counts)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::sensors::hygiene::{Crop, RangeLimits, SelfBox};

    fn point(x: f32, y: f32, z: f32, label: u16) -> ipc_types::Point {
        ipc_types::Point {
            x_m: x,
            y_m: y,
            z_m: z,
            label,
            reserved: 0,
        }
    }

    fn header(n: usize) -> PointsHeader {
        // 90° about z, origin (10, 20, 1).
        let h = std::f64::consts::FRAC_PI_4;
        PointsHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            point_count: n as u32,
            pose_x_m: 10.0,
            pose_y_m: 20.0,
            pose_z_m: 1.0,
            qz: h.sin(),
            qw: h.cos(),
            ..PointsHeader::default()
        }
    }

    #[test]
    fn pose_moves_points_into_the_map_frame() {
        let pts = [point(1.0, 0.0, -1.0, 3), point(0.0, 2.0, 0.0, 999)];
        let header = header(2);
        let mut out = Vec::new();
        let c = to_map_points(&header, &pts, &Filters::default(), None, &mut out).unwrap();
        assert_eq!(c.bad_labels, 1);
        assert!((out[0].x_m - 10.0).abs() < 1e-9 && (out[0].y_m - 21.0).abs() < 1e-9);
        assert!(out[0].z_m.abs() < 1e-9);
        assert_eq!(out[0].label, PointLabel::Surface(3));
        assert!((out[1].x_m - 8.0).abs() < 1e-9 && (out[1].y_m - 20.0).abs() < 1e-9);
        assert_eq!(out[1].label, PointLabel::Unlabelled);
        let bad = PointsHeader {
            qx: f64::NAN,
            ..header
        };
        assert!(to_map_points(&bad, &pts, &Filters::default(), None, &mut out).is_err());
    }

    #[test]
    fn live_returns_are_judged_like_a_bag_s() {
        let pts = [
            point(0.0, 0.0, 0.0, 0),      // zero: no return
            point(f32::NAN, 1.0, 1.0, 0), // non-finite
            point(0.2, 0.0, -0.3, 0),     // the body (self box, sensor frame)
            point(0.5, 0.0, 0.3, 0),      // near field
            point(90.0, 0.0, 0.0, 0),     // beyond max range
            point(3.0, 0.0, 0.0, 0),      // map (10, 23): outside the crop
            point(0.0, -3.0, 0.0, 0),     // map (13, 20): kept
        ];
        let filters = Filters {
            ranges: RangeLimits {
                min_m: 1.0,
                max_m: 50.0,
            },
            self_box: Some(
                SelfBox::new(BoxFrame::Sensor, [-0.5, -0.4, -0.6], [0.5, 0.4, -0.1]).unwrap(),
            ),
            crop: Some(Crop::parse("--crop", "11,15,10,10").unwrap()),
        };
        let pose = live_box_pose(&filters).unwrap();
        let mut out = Vec::new();
        let c = to_map_points(&header(pts.len()), &pts, &filters, pose, &mut out).unwrap();
        let d = c.drops;
        assert_eq!(
            (
                d.zero,
                d.non_finite,
                d.self_box,
                d.min_range,
                d.max_range,
                d.crop
            ),
            (1, 1, 1, 1, 1, 1),
            "{d:?}"
        );
        assert_eq!(out.len(), 1);
        assert!((out[0].x_m - 13.0).abs() < 1e-6 && (out[0].y_m - 20.0).abs() < 1e-6);
    }

    #[test]
    fn a_body_frame_box_needs_the_sensor_pose_live() {
        let filters = Filters {
            self_box: Some(
                SelfBox::new(
                    BoxFrame::Named("base_link".into()),
                    [-0.5, -0.35, -0.2],
                    [0.5, 0.35, 0.3],
                )
                .unwrap(),
            ),
            ..Filters::default()
        };
        let e = live_box_pose(&filters).unwrap_err();
        assert!(
            e.0.contains("sensor_pose") && e.0.contains("base_link"),
            "{e}"
        );
    }
}
