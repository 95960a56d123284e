//! Live point samples (`vctp/sensor/points`, docs/ipc.md §9) turned into
//! registered points for fusion: each point moved from the sensor frame into the
//! map frame with the sample's pose, its wire label decoded. Pure (no IPC).

use ipc_types::{point_labels, PointsError, PointsHeader};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::fusion::{Point, PointLabel};
use terrain::map::MAX_SURFACE_ID;

/// What converting one sample gave besides the points.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LiveCounts {
    /// Points whose label is neither 0, a surface ID nor 0xFFFF (used unlabelled).
    pub bad_labels: usize,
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

/// Checks `header` against the payload and writes the points, in the map frame,
/// into `out` (cleared first). Non-finite points are passed on (fusion drops and
/// counts them).
pub fn to_map_points(
    header: &PointsHeader,
    points: &[ipc_types::Point],
    out: &mut Vec<Point>,
) -> Result<LiveCounts, PointsError> {
    header.check(points.len())?;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(
        header.qw, header.qx, header.qy, header.qz,
    ));
    let t = Vector3::new(header.pose_x_m, header.pose_y_m, header.pose_z_m);
    let mut counts = LiveCounts::default();
    out.clear();
    out.reserve(points.len());
    for p in points {
        let v = t + q * Vector3::new(f64::from(p.x_m), f64::from(p.y_m), f64::from(p.z_m));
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

    #[test]
    fn pose_moves_points_into_the_map_frame() {
        // 90° about z, origin (10, 20, 1).
        let h = std::f64::consts::FRAC_PI_4;
        let header = PointsHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            point_count: 2,
            pose_x_m: 10.0,
            pose_y_m: 20.0,
            pose_z_m: 1.0,
            qz: h.sin(),
            qw: h.cos(),
            ..PointsHeader::default()
        };
        let pts = [
            ipc_types::Point {
                x_m: 1.0,
                y_m: 0.0,
                z_m: -1.0,
                label: 3,
                reserved: 0,
            },
            ipc_types::Point {
                x_m: 0.0,
                y_m: 2.0,
                z_m: 0.0,
                label: 999,
                reserved: 0,
            },
        ];
        let mut out = Vec::new();
        let c = to_map_points(&header, &pts, &mut out).unwrap();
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
        assert!(to_map_points(&bad, &pts, &mut out).is_err());
    }
}
