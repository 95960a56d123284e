//! Map increments: a rectangular patch of cells replacing the same cells of the map.
//!
//! Layout (fixed, docs/design.md §8 and `docs/ipc.md`): an 88-byte user header
//! [`MapIncrementHeader`] followed by `patch_w × patch_h` 16-byte [`MapCell`]s,
//! row-major within the patch.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::wire_header;

/// Bits of [`MapIncrementHeader::flags`].
pub mod increment_flags {
    /// This increment starts a new map (new `map_id` and/or geometry): the
    /// receiver discards its map and starts from an all-unobserved grid.
    pub const NEW_MAP: u32 = 1 << 0;
    /// All bits defined by protocol v1.
    pub const ALL: u32 = NEW_MAP;
}

/// Bits of [`MapCell::flags`].
pub mod cell_flags {
    /// `z_support_m` (and `z_upper_m` if finite) are observed.
    pub const GEOMETRY_OBSERVED: u8 = 1 << 0;
    /// `surface` and `confidence` are observed.
    pub const SURFACE_OBSERVED: u8 = 1 << 1;
    /// The source marks this cell as an obstruction.
    pub const OBSTRUCTION: u8 = 1 << 2;
    /// Filled (inferred) start patch: used for planning, excluded from coverage.
    pub const INFERRED: u8 = 1 << 3;
    /// All bits defined by protocol v1.
    pub const ALL: u8 = GEOMETRY_OBSERVED | SURFACE_OBSERVED | OBSTRUCTION | INFERRED;
}

wire_header!(
    grid,
    /// User header of `vctp/map/increments` (88 bytes, little-endian): the grid
    /// prefix ([`crate::header`]) with `flags` = [`increment_flags`], `stamp_ns` the
    /// map time of the observation and `map_id` the map this patch belongs to;
    /// then the patch.
    #[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
    #[type_name("vctp.MapIncrementHeader.v1")]
    pub struct MapIncrementHeader {
        /// Patch lower-left cell column. Offset 68.
        pub patch_i0: u32,
        /// Patch lower-left cell row. Offset 72.
        pub patch_j0: u32,
        /// Patch width in cells. Offset 76.
        pub patch_w: u32,
        /// Patch height in cells. Offset 80.
        pub patch_h: u32,
        /// Reserved, 0. Offset 84.
        pub reserved: u32,
    }
);

impl MapIncrementHeader {
    /// Encoded size in bytes.
    pub const SIZE: usize = 88;

    /// Number of cells the payload must carry (`patch_w × patch_h`), or `None` on overflow.
    pub fn cell_count(&self) -> Option<usize> {
        (self.patch_w as usize).checked_mul(self.patch_h as usize)
    }
}

/// One map cell of an increment (16 bytes, little-endian).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("vctp.MapCell.v1")]
#[repr(C)]
pub struct MapCell {
    /// Lower support elevation, m. Offset 0. Ignored unless geometry is observed.
    pub z_support_m: f32,
    /// Highest observed point, m; NaN where not observed. Offset 4.
    pub z_upper_m: f32,
    /// Surface-ID confidence γ ∈ [0, 1]. Offset 8.
    pub confidence: f32,
    /// Surface ID (catalogue ID, 0 = none). Offset 12.
    pub surface: u8,
    /// [`cell_flags`]. Offset 13.
    pub flags: u8,
    /// Reserved, 0. Offset 14.
    pub reserved: u16,
}

impl MapCell {
    /// Encoded size in bytes.
    pub const SIZE: usize = 16;

    /// A cell with nothing observed.
    pub const UNOBSERVED: MapCell = MapCell {
        z_support_m: f32::NAN,
        z_upper_m: f32::NAN,
        confidence: 0.0,
        surface: 0,
        flags: 0,
        reserved: 0,
    };
}
