//! Pins every offset and size of the increment layout against `docs/ipc.md`.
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
