//! The `vctp/map/snapshot` response describing the published map.

use ipc_types::{increment_flags, MapIncrementHeader};
use terrain::TerrainMap;

/// Header of a map snapshot: the whole grid as one `NEW_MAP` patch, `seq` = the
/// newest published `seq` (`map_seq`) and its `stamp_ns`; `sent_ns` = 0. With
/// `map_seq == 0` (nothing published yet) the "no map yet" header (empty grid).
pub fn map_snapshot_header(
    map: Option<&TerrainMap>,
    map_seq: u64,
    stamp_ns: u64,
) -> MapIncrementHeader {
    match map {
        Some(map) if map_seq > 0 => {
            let mut h = map.header_template();
            h.flags = increment_flags::NEW_MAP;
            h.seq = map_seq;
            h.stamp_ns = stamp_ns;
            h.sent_ns = 0;
            h.patch_i0 = 0;
            h.patch_j0 = 0;
            h.patch_w = h.width;
            h.patch_h = h.height;
            h
        }
        _ => MapIncrementHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            ..Default::default()
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain::{GridGeometry, MapParams};

    #[test]
    fn snapshot_covers_the_grid_and_checks() {
        let g = GridGeometry::new(1.0, 2.0, 0.2, 5, 3).unwrap();
        let map = TerrainMap::new(g, 7, MapParams::default()).unwrap();
        let h = map_snapshot_header(Some(&map), 4, 99);
        assert_eq!(
            (h.patch_w, h.patch_h, h.seq, h.map_id, h.stamp_ns),
            (5, 3, 4, 7, 99)
        );
        assert_eq!(ipc_types::check::check_increment(&h, 15), Ok(()));
        let empty = map_snapshot_header(Some(&map), 0, 0);
        assert_eq!((empty.seq, empty.width, empty.patch_w), (0, 0, 0));
    }
}
