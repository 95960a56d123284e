//! Snapshot requests for `vctp/map/snapshot` and `vctp/cost/snapshot`.
//!
//! Request payload: one [`SnapshotRequest`]. Responses are slices with a user header:
//! - map: user header [`crate::MapIncrementHeader`] with `flags = NEW_MAP`, the patch
//!   covering the whole grid and `seq` = the `map_seq` of the newest increment it
//!   reflects; payload `width × height` [`crate::MapCell`]s. `seq == 0` with an empty
//!   payload means "no map yet".
//! - cost: user header [`crate::CostUpdateHeader`] with `FULL | SNAPSHOT`, the
//!   rectangle covering the whole grid, `seq` = the newest published `cost_seq` and
//!   `map_seq`; payload `width × height` [`crate::CellCost`]s. `map_seq == 0` with an
//!   empty payload means "no field yet".

use iceoryx2::prelude::ZeroCopySend;

/// A snapshot request (24 bytes, little-endian).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("vctp.SnapshotRequest.v1")]
#[repr(C)]
pub struct SnapshotRequest {
    /// Contract version, = [`crate::PROTOCOL_VERSION`]. Offset 0.
    pub schema_version: u32,
    /// Reserved flags, 0. Offset 4.
    pub flags: u32,
    /// Client's request counter, +1 per request, from 1. Offset 8.
    pub seq: u64,
    /// CLOCK_MONOTONIC at send, ns. Offset 16.
    pub sent_ns: u64,
}

impl SnapshotRequest {
    /// Encoded size in bytes.
    pub const SIZE: usize = 24;
}
