//! The common header prefix (docs/ipc.md §3), written once: every wire header
//! begins with the 32-byte stamp (`schema_version`, `flags`, `seq`, `stamp_ns`,
//! `sent_ns`); the three stream headers continue it to the 68-byte grid prefix
//! (`map_id`, origin, resolution, width, height). `tests/python/iceoryx2_client.py`
//! mirrors it once (`STAMP_FIELDS`, `GRID_PREFIX_FIELDS`); `tests/layout.rs` pins
//! every offset.
//!
//! A macro rather than a nested `#[repr(C)]` struct: the prefix ends on a 4-byte
//! field at offset 68 but holds `u64`s, so as a struct it would be padded to 72
//! bytes and move every later field; the macro keeps the flat layout (and the
//! field names `h.seq`, `h.width`, … that the code and docs use) byte-identical.

/// Defines a `#[repr(C)]` wire header whose first fields are the common prefix,
/// followed by the fields given:
/// - `wire_header!(stamp, /** docs */ #[derive(..)] #[type_name(..)] pub struct Name { fields })`:
///   bytes 0–31 (`schema_version` … `sent_ns`), the fields from offset 32;
/// - `wire_header!(grid, …)`: bytes 0–67 (… `map_id`, `origin_x_m`, `origin_y_m`,
///   `resolution_m`, `width`, `height`), the fields from offset 68.
///
/// What `flags`, `seq` and `stamp_ns` mean for the type is said in its doc.
macro_rules! wire_header {
    (stamp, $(#[$meta:meta])* pub struct $name:ident { $($fields:tt)* }) => {
        $(#[$meta])*
        #[repr(C)]
        pub struct $name {
            /// Contract version, = [`crate::PROTOCOL_VERSION`]. Offset 0.
            pub schema_version: u32,
            /// The type's flag bits (its `…_flags` module); unknown bits are refused. Offset 4.
            pub flags: u32,
            /// Per publisher, +1 per sample, from 1 (see the type's doc). Offset 8.
            pub seq: u64,
            /// Time of the data the sample reflects, ns (see the type's doc). Offset 16.
            pub stamp_ns: u64,
            /// CLOCK_MONOTONIC at send, ns (0 in recordings). Offset 24.
            pub sent_ns: u64,
            $($fields)*
        }
    };
    (grid, $(#[$meta:meta])* pub struct $name:ident { $($fields:tt)* }) => {
        $crate::header::wire_header!(stamp, $(#[$meta])* pub struct $name {
            /// Identity of the map. Offset 32.
            pub map_id: u64,
            /// x of the grid's lower-left corner, m (map frame, east). Offset 40.
            pub origin_x_m: f64,
            /// y of the grid's lower-left corner, m (map frame, north). Offset 48.
            pub origin_y_m: f64,
            /// Cell edge length, m. Offset 56.
            pub resolution_m: f32,
            /// Grid width in cells (x). Offset 60.
            pub width: u32,
            /// Grid height in cells (y). Offset 64.
            pub height: u32,
            $($fields)*
        });
    };
}

pub(crate) use wire_header;
