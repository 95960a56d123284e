//! The schema record's data: a JSON description of the message layout.

/// Data of the `vctp.MapIncrement.v1` schema record (encoding
/// [`super::SCHEMA_ENCODING`]): the header and cell layouts of `docs/ipc.md`.
/// Informative: readers identify the format by schema name and message encoding.
pub const SCHEMA_DATA_JSON: &str = r#"{
  "name": "vctp.MapIncrement.v1",
  "byte_order": "little-endian",
  "message": "header (88 bytes) followed by patch_w*patch_h cells (16 bytes each), row-major within the patch: cell (i, j) at index (j - patch_j0)*patch_w + (i - patch_i0)",
  "header": {
    "type_name": "vctp.MapIncrementHeader.v1",
    "size": 88,
    "fields": [
      {"name": "schema_version", "type": "u32", "offset": 0, "note": "= 1"},
      {"name": "flags", "type": "u32", "offset": 4, "note": "bit 0: NEW_MAP (first increment of a new map)"},
      {"name": "seq", "type": "u64", "offset": 8},
      {"name": "stamp_ns", "type": "u64", "offset": 16, "note": "map time, ns; = MCAP log_time"},
      {"name": "sent_ns", "type": "u64", "offset": 24, "note": "0 in recordings"},
      {"name": "map_id", "type": "u64", "offset": 32},
      {"name": "origin_x_m", "type": "f64", "offset": 40},
      {"name": "origin_y_m", "type": "f64", "offset": 48},
      {"name": "resolution_m", "type": "f32", "offset": 56},
      {"name": "width", "type": "u32", "offset": 60},
      {"name": "height", "type": "u32", "offset": 64},
      {"name": "patch_i0", "type": "u32", "offset": 68},
      {"name": "patch_j0", "type": "u32", "offset": 72},
      {"name": "patch_w", "type": "u32", "offset": 76},
      {"name": "patch_h", "type": "u32", "offset": 80},
      {"name": "reserved", "type": "u32", "offset": 84, "note": "0"}
    ]
  },
  "cell": {
    "type_name": "vctp.MapCell.v1",
    "size": 16,
    "fields": [
      {"name": "z_support_m", "type": "f32", "offset": 0},
      {"name": "z_upper_m", "type": "f32", "offset": 4, "note": "NaN where not observed"},
      {"name": "confidence", "type": "f32", "offset": 8},
      {"name": "surface", "type": "u8", "offset": 12, "note": "catalogue ID, 0 = none"},
      {"name": "flags", "type": "u8", "offset": 13, "note": "bit 0 geometry observed, bit 1 surface observed, bit 2 obstruction, bit 3 inferred"},
      {"name": "reserved", "type": "u16", "offset": 14, "note": "0"}
    ]
  }
}
"#;
