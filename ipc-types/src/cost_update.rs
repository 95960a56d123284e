//! Cost updates: costd → plannerd on `vctp/cost/updates`, and the response of
//! `vctp/cost/snapshot`. A 120-byte user header [`CostUpdateHeader`] followed by
//! `rect_w × rect_h` [`crate::CellCost`]s, row-major within the rectangle
//! (index (j − rect_j0)·rect_w + (i − rect_i0)).

use iceoryx2::prelude::ZeroCopySend;

use crate::header::wire_header;

/// Bits of [`CostUpdateHeader::flags`].
pub mod cost_flags {
    /// The rectangle covers the whole grid (a full field, e.g. after a resync).
    pub const FULL: u32 = 1 << 0;
    /// The receiver must discard its field first: new map, new geometry or a
    /// publisher restart. Always sent together with [`FULL`].
    pub const RESET: u32 = 1 << 1;
    /// costd resynchronised its map from a snapshot (increments were lost
    /// upstream) and rebuilt its field; informational. Since [`SNAPSHOT_DUE`] it
    /// comes with that flag on the stream (the rebuilt field is not sent there).
    pub const RESYNC: u32 = 1 << 2;
    /// This message is a `vctp/cost/snapshot` response, not a published update.
    pub const SNAPSHOT: u32 = 1 << 3;
    /// Header only (empty rectangle and payload, never with [`FULL`]): the
    /// publisher's field changed in a way this stream does not carry (costd
    /// resynced its map); a receiver must fetch `vctp/cost/snapshot`, whose `seq` is
    /// at least this update's. Keeps whole fields out of the stream's sample pool.
    pub const SNAPSHOT_DUE: u32 = 1 << 4;
    /// All bits defined by the protocol.
    pub const ALL: u32 = FULL | RESET | RESYNC | SNAPSHOT | SNAPSHOT_DUE;
}

wire_header!(
    grid,
    /// User header of `vctp/cost/updates` and of `vctp/cost/snapshot` responses
    /// (120 bytes, little-endian): the grid prefix ([`crate::header`], as in
    /// [`crate::MapIncrementHeader`]) with `flags` = [`cost_flags`], `seq` the cost
    /// sequence number (`cost_seq`; in a snapshot response the `seq` of the last
    /// published update it reflects), `stamp_ns` the map time of the newest
    /// increment reflected and `map_id` the map the field belongs to.
    #[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
    #[type_name("vctp.CostUpdateHeader.v1")]
    pub struct CostUpdateHeader {
        /// Recomputed rectangle: lower-left column. Offset 68.
        pub rect_i0: u32,
        /// Recomputed rectangle: lower-left row. Offset 72.
        pub rect_j0: u32,
        /// Recomputed rectangle width in cells (0 = nothing changed). Offset 76.
        pub rect_w: u32,
        /// Recomputed rectangle height in cells. Offset 80.
        pub rect_h: u32,
        /// Reserved, 0. Offset 84.
        pub reserved: u32,
        /// `seq` of the newest map increment this field reflects (`map_seq`). Offset 88.
        pub map_seq: u64,
        /// Cell-heading pairs recomputed for this update. Offset 96.
        pub recomputed_pairs: u64,
        /// `sent_ns` of the increment that triggered this update (0 if none); for
        /// end-to-end latency. Offset 104.
        pub source_sent_ns: u64,
        /// Time costd spent applying the increment and updating the field, ns. Offset 112.
        pub compute_ns: u64,
    }
);

impl CostUpdateHeader {
    /// Encoded size in bytes.
    pub const SIZE: usize = 120;

    /// Number of cells the payload must carry (`rect_w × rect_h`), or `None` on overflow.
    pub fn cell_count(&self) -> Option<usize> {
        (self.rect_w as usize).checked_mul(self.rect_h as usize)
    }

    /// Number of cells of the whole grid, or `None` on overflow.
    pub fn grid_cell_count(&self) -> Option<usize> {
        (self.width as usize).checked_mul(self.height as usize)
    }

    /// Whether the rectangle lies inside the grid (an empty rectangle always does).
    pub fn rect_in_grid(&self) -> bool {
        if self.rect_w == 0 || self.rect_h == 0 {
            return true;
        }
        let i1 = u64::from(self.rect_i0) + u64::from(self.rect_w);
        let j1 = u64::from(self.rect_j0) + u64::from(self.rect_h);
        i1 <= u64::from(self.width) && j1 <= u64::from(self.height)
    }
}
