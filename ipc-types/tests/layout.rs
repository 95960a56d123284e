//! Pins every offset and size of the increment layout against `docs/ipc.md`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
use core::mem::{align_of, offset_of, size_of};
use ipc_types::codec::{decode_increment, encode_increment};
use ipc_types::{MapCell, MapIncrementHeader, PROTOCOL_VERSION};

#[test]
fn increment_header_layout() {
    assert_eq!(size_of::<MapIncrementHeader>(), 88);
    assert_eq!(align_of::<MapIncrementHeader>(), 8);
    assert_eq!(offset_of!(MapIncrementHeader, schema_version), 0);
    assert_eq!(offset_of!(MapIncrementHeader, flags), 4);
    assert_eq!(offset_of!(MapIncrementHeader, seq), 8);
    assert_eq!(offset_of!(MapIncrementHeader, stamp_ns), 16);
    assert_eq!(offset_of!(MapIncrementHeader, sent_ns), 24);
    assert_eq!(offset_of!(MapIncrementHeader, map_id), 32);
    assert_eq!(offset_of!(MapIncrementHeader, origin_x_m), 40);
    assert_eq!(offset_of!(MapIncrementHeader, origin_y_m), 48);
    assert_eq!(offset_of!(MapIncrementHeader, resolution_m), 56);
    assert_eq!(offset_of!(MapIncrementHeader, width), 60);
    assert_eq!(offset_of!(MapIncrementHeader, height), 64);
    assert_eq!(offset_of!(MapIncrementHeader, patch_i0), 68);
    assert_eq!(offset_of!(MapIncrementHeader, patch_j0), 72);
    assert_eq!(offset_of!(MapIncrementHeader, patch_w), 76);
    assert_eq!(offset_of!(MapIncrementHeader, patch_h), 80);
    assert_eq!(offset_of!(MapIncrementHeader, reserved), 84);
}

#[test]
fn map_cell_layout() {
    assert_eq!(size_of::<MapCell>(), 16);
    assert_eq!(offset_of!(MapCell, z_support_m), 0);
    assert_eq!(offset_of!(MapCell, z_upper_m), 4);
    assert_eq!(offset_of!(MapCell, confidence), 8);
    assert_eq!(offset_of!(MapCell, surface), 12);
    assert_eq!(offset_of!(MapCell, flags), 13);
    assert_eq!(offset_of!(MapCell, reserved), 14);
}

#[test]
fn encoding_is_little_endian_at_the_documented_offsets() {
    let h = MapIncrementHeader {
        schema_version: PROTOCOL_VERSION,
        flags: 1,
        seq: 0x0102_0304_0506_0708,
        stamp_ns: 7,
        sent_ns: 9,
        map_id: 42,
        origin_x_m: -3.5,
        origin_y_m: 2.25,
        resolution_m: 0.2,
        width: 200,
        height: 120,
        patch_i0: 3,
        patch_j0: 4,
        patch_w: 1,
        patch_h: 2,
        reserved: 0,
    };
    let cells = [
        MapCell {
            z_support_m: 1.5,
            z_upper_m: f32::NAN,
            confidence: 0.5,
            surface: 3,
            flags: 3,
            reserved: 0,
        },
        MapCell::UNOBSERVED,
    ];
    let bytes = encode_increment(&h, &cells);
    assert_eq!(bytes.len(), 88 + 32);
    assert_eq!(&bytes[8..16], &0x0102_0304_0506_0708u64.to_le_bytes());
    assert_eq!(&bytes[40..48], &(-3.5f64).to_le_bytes());
    assert_eq!(&bytes[56..60], &0.2f32.to_le_bytes());
    assert_eq!(&bytes[60..64], &200u32.to_le_bytes());
    assert_eq!(&bytes[88..92], &1.5f32.to_le_bytes());
    assert_eq!(bytes[88 + 12], 3);
    assert_eq!(bytes[88 + 13], 3);
    let (h2, c2) = decode_increment(&bytes).unwrap();
    assert_eq!(h2, h);
    assert_eq!(c2[0].z_support_m, 1.5);
    assert!(c2[0].z_upper_m.is_nan());
    assert_eq!(c2.len(), 2);
}

#[test]
fn decoding_rejects_bad_lengths_and_versions() {
    assert!(decode_increment(&[0u8; 10]).is_err());
    let mut h = MapIncrementHeader {
        schema_version: 2,
        patch_w: 1,
        patch_h: 1,
        ..Default::default()
    };
    let bytes = encode_increment(&h, &[MapCell::UNOBSERVED]);
    assert!(matches!(
        decode_increment(&bytes),
        Err(ipc_types::DecodeError::SchemaVersion { found: 2, .. })
    ));
    h.schema_version = 1;
    let bytes = encode_increment(&h, &[]);
    assert!(matches!(
        decode_increment(&bytes),
        Err(ipc_types::DecodeError::PayloadLength { .. })
    ));
    h.patch_w = u32::MAX;
    h.patch_h = u32::MAX;
    let bytes = encode_increment(&h, &[]);
    assert!(decode_increment(&bytes).is_err());
}

#[test]
fn cost_layout() {
    use ipc_types::{CellCost, HeadingCost};
    assert_eq!(size_of::<HeadingCost>(), 36);
    assert_eq!(offset_of!(HeadingCost, k), 0);
    assert_eq!(offset_of!(HeadingCost, f), 4);
    assert_eq!(offset_of!(HeadingCost, t), 8);
    assert_eq!(offset_of!(HeadingCost, u), 12);
    assert_eq!(offset_of!(HeadingCost, pitch_rad), 16);
    assert_eq!(offset_of!(HeadingCost, roll_rad), 20);
    assert_eq!(offset_of!(HeadingCost, rho_m), 24);
    assert_eq!(offset_of!(HeadingCost, delta_m), 28);
    assert_eq!(offset_of!(HeadingCost, reasons), 32);
    assert_eq!(offset_of!(HeadingCost, unknown), 33);
    assert_eq!(offset_of!(HeadingCost, reserved), 34);
    assert_eq!(size_of::<CellCost>(), 288);
}

#[test]
fn cost_update_header_layout() {
    use ipc_types::CostUpdateHeader as H;
    assert_eq!(size_of::<H>(), 120);
    assert_eq!(size_of::<H>(), H::SIZE);
    assert_eq!(align_of::<H>(), 8);
    assert_eq!(offset_of!(H, schema_version), 0);
    assert_eq!(offset_of!(H, flags), 4);
    assert_eq!(offset_of!(H, seq), 8);
    assert_eq!(offset_of!(H, stamp_ns), 16);
    assert_eq!(offset_of!(H, sent_ns), 24);
    assert_eq!(offset_of!(H, map_id), 32);
    assert_eq!(offset_of!(H, origin_x_m), 40);
    assert_eq!(offset_of!(H, origin_y_m), 48);
    assert_eq!(offset_of!(H, resolution_m), 56);
    assert_eq!(offset_of!(H, width), 60);
    assert_eq!(offset_of!(H, height), 64);
    assert_eq!(offset_of!(H, rect_i0), 68);
    assert_eq!(offset_of!(H, rect_j0), 72);
    assert_eq!(offset_of!(H, rect_w), 76);
    assert_eq!(offset_of!(H, rect_h), 80);
    assert_eq!(offset_of!(H, reserved), 84);
    assert_eq!(offset_of!(H, map_seq), 88);
    assert_eq!(offset_of!(H, recomputed_pairs), 96);
    assert_eq!(offset_of!(H, source_sent_ns), 104);
    assert_eq!(offset_of!(H, compute_ns), 112);
}

#[test]
fn route_header_layout() {
    use ipc_types::RouteHeader as H;
    assert_eq!(size_of::<H>(), 216);
    assert_eq!(size_of::<H>(), H::SIZE);
    assert_eq!(align_of::<H>(), 8);
    assert_eq!(offset_of!(H, schema_version), 0);
    assert_eq!(offset_of!(H, flags), 4);
    assert_eq!(offset_of!(H, seq), 8);
    assert_eq!(offset_of!(H, stamp_ns), 16);
    assert_eq!(offset_of!(H, sent_ns), 24);
    assert_eq!(offset_of!(H, map_id), 32);
    assert_eq!(offset_of!(H, origin_x_m), 40);
    assert_eq!(offset_of!(H, origin_y_m), 48);
    assert_eq!(offset_of!(H, resolution_m), 56);
    assert_eq!(offset_of!(H, width), 60);
    assert_eq!(offset_of!(H, height), 64);
    assert_eq!(offset_of!(H, event), 68);
    assert_eq!(offset_of!(H, outcome), 72);
    assert_eq!(offset_of!(H, gear_changes), 76);
    assert_eq!(offset_of!(H, goal_id), 80);
    assert_eq!(offset_of!(H, map_seq), 88);
    assert_eq!(offset_of!(H, cost_seq), 96);
    assert_eq!(offset_of!(H, source_sent_ns), 104);
    assert_eq!(offset_of!(H, plan_ns), 112);
    assert_eq!(offset_of!(H, expansions_grid), 120);
    assert_eq!(offset_of!(H, expansions_lattice), 128);
    assert_eq!(offset_of!(H, length_m), 136);
    assert_eq!(offset_of!(H, t_known), 144);
    assert_eq!(offset_of!(H, f_bar), 152);
    assert_eq!(offset_of!(H, c_s), 160);
    assert_eq!(offset_of!(H, c_z), 168);
    assert_eq!(offset_of!(H, u_bar), 176);
    assert_eq!(offset_of!(H, g_bar), 184);
    assert_eq!(offset_of!(H, q), 192);
    assert_eq!(offset_of!(H, j), 200);
    assert_eq!(offset_of!(H, violations), 208);
    assert_eq!(offset_of!(H, sample_count), 212);
}

#[test]
fn route_sample_layout() {
    use ipc_types::RouteSample as S;
    assert_eq!(size_of::<S>(), 40);
    assert_eq!(size_of::<S>(), S::SIZE);
    assert_eq!(align_of::<S>(), 8);
    assert_eq!(offset_of!(S, x_m), 0);
    assert_eq!(offset_of!(S, y_m), 8);
    assert_eq!(offset_of!(S, s_m), 16);
    assert_eq!(offset_of!(S, psi_rad), 24);
    assert_eq!(offset_of!(S, v_mps), 28);
    assert_eq!(offset_of!(S, kappa_1pm), 32);
    assert_eq!(offset_of!(S, dir), 36);
    assert_eq!(offset_of!(S, reserved), 37);
}

#[test]
fn goal_request_layout() {
    use ipc_types::GoalRequest as G;
    assert_eq!(size_of::<G>(), 88);
    assert_eq!(size_of::<G>(), G::SIZE);
    assert_eq!(align_of::<G>(), 8);
    assert_eq!(offset_of!(G, schema_version), 0);
    assert_eq!(offset_of!(G, flags), 4);
    assert_eq!(offset_of!(G, seq), 8);
    assert_eq!(offset_of!(G, stamp_ns), 16);
    assert_eq!(offset_of!(G, sent_ns), 24);
    assert_eq!(offset_of!(G, map_id), 32);
    assert_eq!(offset_of!(G, goal_id), 40);
    assert_eq!(offset_of!(G, start_x_m), 48);
    assert_eq!(offset_of!(G, start_y_m), 56);
    assert_eq!(offset_of!(G, start_psi_rad), 64);
    assert_eq!(offset_of!(G, goal_x_m), 72);
    assert_eq!(offset_of!(G, goal_y_m), 80);
}

#[test]
fn vehicle_pose_layout() {
    use ipc_types::VehiclePose as P;
    assert_eq!(size_of::<P>(), 80);
    assert_eq!(size_of::<P>(), P::SIZE);
    assert_eq!(align_of::<P>(), 8);
    assert_eq!(offset_of!(P, schema_version), 0);
    assert_eq!(offset_of!(P, flags), 4);
    assert_eq!(offset_of!(P, seq), 8);
    assert_eq!(offset_of!(P, stamp_ns), 16);
    assert_eq!(offset_of!(P, sent_ns), 24);
    assert_eq!(offset_of!(P, map_id), 32);
    assert_eq!(offset_of!(P, x_m), 40);
    assert_eq!(offset_of!(P, y_m), 48);
    assert_eq!(offset_of!(P, psi_rad), 56);
    assert_eq!(offset_of!(P, speed_mps), 64);
    assert_eq!(offset_of!(P, direction), 68);
    assert_eq!(offset_of!(P, quality), 69);
    assert_eq!(offset_of!(P, reserved), 70);
    assert_eq!(offset_of!(P, sigma_xy_m), 72);
    assert_eq!(offset_of!(P, sigma_psi_rad), 76);
    // The header fields sit where they sit in GoalRequest (the other fixed payload).
    use ipc_types::GoalRequest as G;
    assert_eq!(offset_of!(P, map_id), offset_of!(G, map_id));
    assert_eq!(offset_of!(P, sent_ns), offset_of!(G, sent_ns));
}

#[test]
fn vehicle_pose_codes_and_service_are_stable() {
    use ipc_types::{Direction as D, PoseQuality as Q};
    for (d, code) in [(D::Reverse, -1), (D::Stopped, 0), (D::Forward, 1)] {
        assert_eq!(d.code(), code);
        assert_eq!(D::from_code(code), Some(d));
    }
    assert_eq!(D::from_code(2), None);
    for (q, code) in [(Q::Invalid, 0), (Q::Degraded, 1), (Q::Good, 2)] {
        assert_eq!(q.code(), code);
        assert_eq!(Q::from_code(code), Some(q));
    }
    assert_eq!(Q::from_code(3), None);
    assert_eq!(ipc_types::pose_flags::ALL, 0);
    assert_eq!(ipc_types::services::VEHICLE_POSE, "vctp/vehicle/pose");
    let s = ipc_types::transport::VEHICLE_POSE;
    assert_eq!(
        (
            s.history_size,
            s.subscriber_max_buffer_size,
            s.max_publishers,
            s.max_subscribers
        ),
        (1, 16, 4, 8)
    );
}

#[test]
fn snapshot_request_layout() {
    use ipc_types::SnapshotRequest as R;
    assert_eq!(size_of::<R>(), 24);
    assert_eq!(size_of::<R>(), R::SIZE);
    assert_eq!(align_of::<R>(), 8);
    assert_eq!(offset_of!(R, schema_version), 0);
    assert_eq!(offset_of!(R, flags), 4);
    assert_eq!(offset_of!(R, seq), 8);
    assert_eq!(offset_of!(R, sent_ns), 16);
}

#[test]
fn common_header_prefix_is_shared() {
    use ipc_types::{CostUpdateHeader, RouteHeader};
    // The first 68 bytes (schema_version .. height) mean the same in every header.
    assert_eq!(
        offset_of!(MapIncrementHeader, height),
        offset_of!(CostUpdateHeader, height)
    );
    assert_eq!(
        offset_of!(MapIncrementHeader, height),
        offset_of!(RouteHeader, height)
    );
    assert_eq!(
        offset_of!(MapIncrementHeader, map_id),
        offset_of!(RouteHeader, map_id)
    );
}

#[test]
fn enum_codes_are_stable() {
    use ipc_types::{RouteEvent as E, RouteOutcome as O};
    let events = [
        (E::Planned, 1),
        (E::Retained, 2),
        (E::Withdrawn, 3),
        (E::Repaired, 4),
        (E::NoContinuation, 5),
        (E::Failed, 6),
        (E::Arrived, 7),
    ];
    for (e, code) in events {
        assert_eq!(e.code(), code);
        assert_eq!(E::from_code(code), Some(e));
    }
    assert_eq!(E::from_code(0), None);
    assert_eq!(E::from_code(8), None);
    let outcomes = [
        (O::Reached, 1),
        (O::Partial, 2),
        (O::NoRoute, 3),
        (O::StartInadmissible, 4),
        (O::GoalOutsideMap, 5),
        (O::BudgetExhausted, 6),
        (O::Cancelled, 7),
    ];
    for (o, code) in outcomes {
        assert_eq!(o.code(), code);
        assert_eq!(O::from_code(code), Some(o));
    }
    assert_eq!(O::from_code(0), None);
    assert_eq!(O::from_code(8), None);
}

#[test]
fn flag_bits_are_stable() {
    use ipc_types::{cost_flags, goal_flags, route_flags};
    assert_eq!(cost_flags::FULL, 1);
    assert_eq!(cost_flags::RESET, 2);
    assert_eq!(cost_flags::RESYNC, 4);
    assert_eq!(cost_flags::SNAPSHOT, 8);
    assert_eq!(cost_flags::SNAPSHOT_DUE, 16);
    assert_eq!(cost_flags::ALL, 31);
    assert_eq!(route_flags::UNKNOWN_SUPPORT, 1);
    assert_eq!(route_flags::START_ENCLOSED, 2);
    assert_eq!(route_flags::GOAL_ENCLOSED, 4);
    assert_eq!(route_flags::MANOEUVRE, 8);
    assert_eq!(route_flags::BLOCKED_REASONS, 0xff00);
    assert_eq!(route_flags::BLOCKED_UNKNOWN, 0x1_0000);
    assert_eq!(route_flags::BLOCKED_MAP_EDGE, 0x2_0000);
    assert_eq!(route_flags::ALL, 0x3_3f0f);
    assert_eq!(goal_flags::CANCEL, 1);
    use ipc_types::transport::event_ids;
    assert_eq!(event_ids::SAMPLE, 1);
    assert_eq!(event_ids::RESPONSE, 2);
    assert_eq!(event_ids::NOTIFIER_DEAD, 3);
    assert_eq!(event_ids::NOTIFIER_CREATED, 4);
    assert_eq!(event_ids::NOTIFIER_DROPPED, 5);
}

#[test]
fn points_layout() {
    use ipc_types::{Point, PointsHeader};
    assert_eq!(size_of::<PointsHeader>(), PointsHeader::SIZE);
    assert_eq!(size_of::<PointsHeader>(), 96);
    assert_eq!(align_of::<PointsHeader>(), 8);
    assert_eq!(offset_of!(PointsHeader, schema_version), 0);
    assert_eq!(offset_of!(PointsHeader, flags), 4);
    assert_eq!(offset_of!(PointsHeader, seq), 8);
    assert_eq!(offset_of!(PointsHeader, stamp_ns), 16);
    assert_eq!(offset_of!(PointsHeader, sent_ns), 24);
    assert_eq!(offset_of!(PointsHeader, point_count), 32);
    assert_eq!(offset_of!(PointsHeader, reserved), 36);
    assert_eq!(offset_of!(PointsHeader, pose_x_m), 40);
    assert_eq!(offset_of!(PointsHeader, pose_y_m), 48);
    assert_eq!(offset_of!(PointsHeader, pose_z_m), 56);
    assert_eq!(offset_of!(PointsHeader, qx), 64);
    assert_eq!(offset_of!(PointsHeader, qy), 72);
    assert_eq!(offset_of!(PointsHeader, qz), 80);
    assert_eq!(offset_of!(PointsHeader, qw), 88);
    assert_eq!(size_of::<Point>(), Point::SIZE);
    assert_eq!(size_of::<Point>(), 16);
    assert_eq!(align_of::<Point>(), 4);
    assert_eq!(offset_of!(Point, x_m), 0);
    assert_eq!(offset_of!(Point, y_m), 4);
    assert_eq!(offset_of!(Point, z_m), 8);
    assert_eq!(offset_of!(Point, label), 12);
    assert_eq!(offset_of!(Point, reserved), 14);
}

#[test]
fn points_check_refuses_bad_samples() {
    use ipc_types::{PointsError, PointsHeader};
    let good = PointsHeader {
        schema_version: PROTOCOL_VERSION,
        point_count: 3,
        qw: 1.0,
        ..PointsHeader::default()
    };
    assert_eq!(good.check(3), Ok(()));
    assert!(matches!(
        good.check(2),
        Err(PointsError::PayloadLength { len: 2, need: 3 })
    ));
    let v = PointsHeader {
        schema_version: 2,
        ..good
    };
    assert!(matches!(
        v.check(3),
        Err(PointsError::SchemaVersion { found: 2, .. })
    ));
    let nan = PointsHeader {
        pose_y_m: f64::NAN,
        ..good
    };
    assert!(matches!(
        nan.check(3),
        Err(PointsError::Pose {
            field: "pose_y_m",
            ..
        })
    ));
    let q = PointsHeader { qw: 0.5, ..good };
    assert!(matches!(q.check(3), Err(PointsError::Quaternion { .. })));
    let flags = PointsHeader { flags: 1, ..good };
    assert!(matches!(
        flags.check(3),
        Err(PointsError::UnknownFlags { flags: 1 })
    ));
    let many = PointsHeader {
        point_count: (ipc_types::MAX_POINTS_PER_SAMPLE + 1) as u32,
        ..good
    };
    assert!(matches!(
        many.check(many.point_count as usize),
        Err(PointsError::TooMany { .. })
    ));
}

#[test]
fn stage_counters_layout() {
    use ipc_types::counters::Counter as C;
    use ipc_types::StageCounters as S;
    assert_eq!(size_of::<C>(), 32);
    assert_eq!(offset_of!(C, name), 0);
    assert_eq!(offset_of!(C, value), 24);
    assert_eq!(size_of::<S>(), 1096);
    assert_eq!(size_of::<S>(), S::SIZE);
    assert_eq!(align_of::<S>(), 8);
    assert_eq!(offset_of!(S, schema_version), 0);
    assert_eq!(offset_of!(S, flags), 4);
    assert_eq!(offset_of!(S, seq), 8);
    assert_eq!(offset_of!(S, stamp_ns), 16);
    assert_eq!(offset_of!(S, sent_ns), 24);
    assert_eq!(offset_of!(S, stage), 32);
    assert_eq!(offset_of!(S, pid), 64);
    assert_eq!(offset_of!(S, count), 68);
    assert_eq!(offset_of!(S, counters), 72);
    assert_eq!(ipc_types::counters::MAX_COUNTERS, 32);
    assert_eq!(ipc_types::counters_flags::FINAL, 1);
    assert_eq!(ipc_types::services::STAGE_COUNTERS, "vctp/stage/counters");
    let s = ipc_types::transport::STAGE_COUNTERS;
    assert_eq!(
        (
            s.history_size,
            s.subscriber_max_buffer_size,
            s.max_publishers,
            s.max_subscribers
        ),
        (1, 32, 16, 8)
    );
}
