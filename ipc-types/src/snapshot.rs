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

/// Whether a `vctp/map/snapshot` response means "no map yet" (docs/ipc.md §4.8):
/// `seq == 0` with an empty payload, whatever `flags` and the geometry fields
/// hold. Test it **before** validating the header (its geometry is all 0).
pub fn is_no_map_yet(header: &crate::MapIncrementHeader, payload_len: usize) -> bool {
    header.seq == 0 && payload_len == 0
}

/// Whether a `vctp/cost/snapshot` response means "no field yet" (docs/ipc.md
/// §4.8): `map_seq == 0` with an empty payload, whatever `flags`, `seq` and the
/// geometry fields hold. Test it before validating the header.
pub fn is_no_field_yet(header: &crate::CostUpdateHeader, payload_len: usize) -> bool {
    header.map_seq == 0 && payload_len == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{cost_flags, increment_flags, CostUpdateHeader, MapIncrementHeader};

    #[test]
    fn no_map_yet_is_seq_zero_with_an_empty_payload_whatever_the_flags() {
        let reference = MapIncrementHeader {
            schema_version: crate::PROTOCOL_VERSION,
            ..Default::default()
        };
        assert!(is_no_map_yet(&reference, 0));
        // A server that sets NEW_MAP here (not conforming) is still understood.
        let flagged = MapIncrementHeader {
            flags: increment_flags::NEW_MAP,
            ..reference
        };
        assert!(is_no_map_yet(&flagged, 0));
        assert!(!is_no_map_yet(&reference, 1), "cells: not an empty answer");
        let map = MapIncrementHeader { seq: 3, ..flagged };
        assert!(!is_no_map_yet(&map, 0));
        // The answer is not a valid grid: recognise it before validating.
        assert!(crate::check::check_increment(&reference, 0).is_err());
    }

    #[test]
    fn no_field_yet_is_map_seq_zero_with_an_empty_payload() {
        let reference = CostUpdateHeader {
            schema_version: crate::PROTOCOL_VERSION,
            flags: cost_flags::SNAPSHOT,
            seq: 4, // costd's newest cost_seq, possibly > 0
            ..Default::default()
        };
        assert!(is_no_field_yet(&reference, 0));
        assert!(!is_no_field_yet(&reference, 1));
        let field = CostUpdateHeader {
            map_seq: 1,
            ..reference
        };
        assert!(!is_no_field_yet(&field, 0));
        assert!(crate::check::check_cost_update(&reference, 0).is_err());
    }
}
