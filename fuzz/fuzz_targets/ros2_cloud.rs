//! Fuzz target: ROS 2 `sensor_msgs/msg/PointCloud2` — the CDR decoder
//! (`mapper::sensors::ros2::cdr`) and the point decoder by the message's own field
//! layout (`mapper::sensors::ros2::cloud::decode_points`).
//!
//! The first byte picks the mode: even, the rest is a CDR message as in a bag;
//! odd, the rest builds a cloud with a random field layout (names, offsets,
//! datatypes, counts, steps, byte order, data length), which is encoded and
//! decoded, so that the layout checks run on every input rather than only on the
//! rare CDR message that decodes.
//!
//! Invariants: a decoded message re-encodes to bytes that decode to the same
//! message; decoded points number `width × height` minus the non-finite ones, are
//! all finite, carry a label exactly when a label field is asked for; an error names
//! its field.
#![no_main]

use libfuzzer_sys::arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use mapper::sensors::ros2::cdr::{self, Header, PointCloud2, PointField, Time};
use mapper::sensors::ros2::cloud::decode_points;
use vctp_fuzz::assert_error_text;

const NAMES: [&str; 8] = ["x", "y", "z", "label", "intensity", "ring", "t", ""];

fn field(u: &mut Unstructured<'_>) -> PointField {
    let name = match u.int_in_range(0u8..=9).unwrap_or(0) {
        k @ 0..=7 => NAMES[usize::from(k)].to_string(),
        _ => u.arbitrary::<String>().unwrap_or_default(),
    };
    let offset = if u.arbitrary::<bool>().unwrap_or(true) {
        u32::from(u.int_in_range(0u8..=32).unwrap_or(0))
    } else {
        u.arbitrary().unwrap_or(0)
    };
    PointField {
        name,
        offset,
        datatype: u.int_in_range(0u8..=9).unwrap_or(7),
        count: u32::from(u.int_in_range(0u8..=2).unwrap_or(1)),
    }
}

/// A cloud with a random layout over `data` (which outlives it).
fn random_cloud<'a>(u: &mut Unstructured<'a>) -> PointCloud2<'a> {
    let n = u.int_in_range(0usize..=6).unwrap_or(3);
    let fields = (0..n).map(|_| field(u)).collect();
    let small = |u: &mut Unstructured<'_>, max: u32| u.int_in_range(0..=max).unwrap_or(1);
    let point_step = if u.arbitrary::<bool>().unwrap_or(true) {
        small(u, 40)
    } else {
        u.arbitrary().unwrap_or(0)
    };
    let width = small(u, 16);
    let height = small(u, 4);
    let row_step = if u.arbitrary::<bool>().unwrap_or(true) {
        width.wrapping_mul(point_step).wrapping_add(small(u, 3))
    } else {
        u.arbitrary().unwrap_or(0)
    };
    let is_bigendian = u.arbitrary().unwrap_or(false);
    let is_dense = u.arbitrary().unwrap_or(true);
    let sec = u.arbitrary().unwrap_or(0);
    let nanosec = u.arbitrary().unwrap_or(0);
    // Usually exactly height × row_step bytes, else whatever is left.
    let want = (height as usize).saturating_mul(row_step as usize);
    let exact = u.arbitrary::<bool>().unwrap_or(true) && want <= u.len();
    let data = u.bytes(if exact { want } else { u.len() }).unwrap_or(&[]);
    PointCloud2 {
        header: Header {
            stamp: Time { sec, nanosec },
            frame_id: "lidar".to_string(),
        },
        height,
        width,
        fields,
        is_bigendian,
        point_step,
        row_step,
        data,
        is_dense,
    }
}

fn check_points(cloud: &PointCloud2<'_>) {
    for label_field in [None, Some("label"), Some("ring")] {
        match decode_points(cloud, label_field) {
            Ok(p) => {
                assert_eq!(p.total, cloud.width as usize * cloud.height as usize);
                assert_eq!(p.points.len() + p.non_finite, p.total);
                for q in &p.points {
                    assert!(q.x_m.is_finite() && q.y_m.is_finite() && q.z_m.is_finite());
                    assert_eq!(q.label.is_some(), label_field.is_some());
                }
            }
            Err(e) => {
                assert!(!e.field.is_empty(), "error names no field: {e}");
                assert_error_text(&e);
            }
        }
    }
}

fn round_trip(cloud: &PointCloud2<'_>, little_endian: bool) {
    let Ok(bytes) = cdr::encode(cloud, little_endian) else {
        return;
    };
    let again: Result<PointCloud2<'_>, _> = cdr::decode(&bytes);
    assert_eq!(
        again.as_ref(),
        Ok(cloud),
        "PointCloud2 changed in a round trip"
    );
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    if mode % 2 == 0 {
        match cdr::decode::<PointCloud2<'_>>(rest) {
            Ok(cloud) => {
                round_trip(&cloud, rest.get(1) == Some(&1));
                check_points(&cloud);
            }
            Err(e) => assert_error_text(&e),
        }
    } else {
        let mut u = Unstructured::new(rest);
        let cloud = random_cloud(&mut u);
        round_trip(&cloud, mode & 2 == 0);
        check_points(&cloud);
    }
});
