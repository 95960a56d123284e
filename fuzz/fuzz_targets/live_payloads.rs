//! Fuzz target: the live payload checks — `vctp/sensor/points` (the 96-byte
//! `ipc_types::PointsHeader` + 16-byte points, checked and converted to map points
//! by `mapper::sensors::live::to_map_points` with fuzzed range limits and crop) and
//! `vctp/vehicle/pose` (the 80-byte `ipc_types::VehiclePose`, `check`).
//!
//! The first byte picks the payload; for points, the next 12 bytes pick the
//! filters (min/max range, crop origin and size). Invariants: a header the check
//! accepts is finite with a unit quaternion and as many points as it announces;
//! every point is either kept (finite, inside the crop) or counted as dropped; an
//! accepted pose is finite, within the coordinate bound, with known codes; errors
//! have text.
#![no_main]

use ipc_types::{PointsHeader, VehiclePose};
use libfuzzer_sys::fuzz_target;
use mapper::sensors::hygiene::{Crop, Filters, RangeLimits};
use mapper::sensors::live::to_map_points;
use vctp_fuzz::{assert_error_text, point, points_header, vehicle_pose, Le};

fn filters(b: &[u8]) -> Filters {
    let b = Le(b);
    let min_m = f64::from(b.u16(0)) * 0.01;
    let max_m = match b.u16(2) {
        0 => f64::INFINITY,
        m => min_m + f64::from(m) * 0.1,
    };
    let crop = (b.u8(4) & 1 != 0).then(|| Crop {
        x0_m: f64::from(b.u16(5) as i16),
        y0_m: f64::from(b.u16(7) as i16),
        width_m: 0.5 + f64::from(b.u8(9)),
        height_m: 0.5 + f64::from(b.u8(10)),
    });
    Filters {
        ranges: RangeLimits { min_m, max_m },
        self_box: None,
        crop,
    }
}

fn check_points(data: &[u8]) {
    let (f, rest) = data.split_at(data.len().min(12));
    let filters = filters(f);
    let Some(head) = rest.get(..PointsHeader::SIZE) else {
        return;
    };
    let header = points_header(head);
    let points: Vec<_> = rest[PointsHeader::SIZE..]
        .chunks_exact(ipc_types::Point::SIZE)
        .map(point)
        .collect();
    let mut out = Vec::new();
    match to_map_points(&header, &points, &filters, None, &mut out) {
        Ok(counts) => {
            assert_eq!(header.point_count as usize, points.len());
            let q = [header.qx, header.qy, header.qz, header.qw];
            let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() <= 1e-3);
            assert_eq!(out.len() as u64 + counts.drops.total(), points.len() as u64);
            for p in &out {
                assert!(
                    p.x_m.is_finite() && p.y_m.is_finite() && p.z_m.is_finite(),
                    "{p:?}"
                );
                if let Some(c) = &filters.crop {
                    assert!(c.contains(p.x_m, p.y_m));
                }
            }
        }
        Err(e) => {
            assert!(out.is_empty());
            assert_error_text(&e);
        }
    }
}

fn check_pose(data: &[u8]) {
    let Some(b) = data.get(..VehiclePose::SIZE) else {
        return;
    };
    let p = vehicle_pose(b);
    match p.check() {
        Ok(()) => {
            let max = ipc_types::bounds::MAX_COORD_M;
            assert!(p.x_m.is_finite() && p.x_m.abs() <= max);
            assert!(p.y_m.is_finite() && p.y_m.abs() <= max);
            assert!(p.psi_rad.is_finite());
            assert!(p.speed_mps.is_finite() && p.speed_mps >= 0.0);
            assert!(ipc_types::Direction::from_code(p.direction).is_some());
            assert!(ipc_types::PoseQuality::from_code(p.quality).is_some());
        }
        Err(e) => assert_error_text(&e),
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&selector, rest)) = data.split_first() else {
        return;
    };
    if selector % 2 == 0 {
        check_points(rest);
    } else {
        check_pose(rest);
    }
});
