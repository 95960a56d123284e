//! Shared helpers of the VCTP fuzz targets (`fuzz_targets/`): a small terrain map to
//! apply decoded increments to, and the memory cap the harness puts on new grids.

use ipc_types::{increment_flags, MapIncrementHeader};
use terrain::{GridGeometry, Increment, MapParams, TerrainMap};

/// Largest grid, cells, that the harness lets a `NEW_MAP` increment allocate.
///
/// The library itself accepts up to `terrain::grid::MAX_CELLS` (4 Mi cells, about
/// 70 MB of map and 1.2 GB of cost field): bounded, but too slow and too close to libFuzzer's RSS limit to
/// allocate on every input. Larger `NEW_MAP` grids are still decoded, just not
/// applied.
pub const FUZZ_MAX_CELLS: u64 = 1 << 16;

/// Map identity of [`small_map`].
pub const SMALL_MAP_ID: u64 = 7;

/// Geometry of [`small_map`]: 16 × 12 cells of 0.2 m at (−1.6, −1.2) m.
pub fn small_geometry() -> GridGeometry {
    GridGeometry {
        origin_x_m: -1.6,
        origin_y_m: -1.2,
        resolution_m: 0.2,
        width: 16,
        height: 12,
    }
}

/// A fresh, unobserved 16 × 12 map, or `None` if the map model rejects it (it never
/// does; the harness just avoids unwrap).
pub fn small_map() -> Option<TerrainMap> {
    TerrainMap::new(small_geometry(), SMALL_MAP_ID, MapParams::default()).ok()
}

/// Whether applying `header` may allocate a grid above [`FUZZ_MAX_CELLS`].
pub fn too_big(header: &MapIncrementHeader) -> bool {
    header.flags & increment_flags::NEW_MAP != 0
        && u64::from(header.width) * u64::from(header.height) > FUZZ_MAX_CELLS
}

/// `header` moved onto [`small_map`]'s grid (same map, no `NEW_MAP`), so that the
/// patch and value checks run instead of the geometry-mismatch check.
pub fn onto_small_map(header: &MapIncrementHeader) -> MapIncrementHeader {
    let g = small_geometry();
    MapIncrementHeader {
        flags: header.flags & !increment_flags::NEW_MAP,
        map_id: SMALL_MAP_ID,
        origin_x_m: g.origin_x_m,
        origin_y_m: g.origin_y_m,
        resolution_m: g.resolution_m,
        width: g.width,
        height: g.height,
        ..*header
    }
}

/// Applies `inc` to `map` and checks the result: every reported index is inside the
/// grid and sorted, a cell outside the reported change set is bit-identical to
/// before, and a rejected increment writes nothing (atomicity). Returns whether the
/// increment was accepted.
pub fn apply_checked(map: &mut TerrainMap, inc: &Increment) -> bool {
    let before: Vec<_> = (0..map.geometry().len()).map(|k| map.cell(k)).collect();
    let before_geometry = *map.geometry();
    match map.apply(&inc.header, &inc.cells) {
        Ok(changes) => {
            let n = map.geometry().len();
            assert!(changes.cells.iter().all(|&k| (k as usize) < n));
            assert!(changes.cells.windows(2).all(|w| w[0] < w[1]));
            assert!(changes.obstruction.iter().all(|&k| (k as usize) < n));
            if !changes.reset {
                assert_eq!(*map.geometry(), before_geometry);
                for (k, old) in before.iter().enumerate() {
                    if changes.cells.binary_search(&(k as u32)).is_err() {
                        assert!(same_cell(old, &map.cell(k)), "unreported change at {k}");
                    }
                }
            }
            true
        }
        Err(_) => {
            assert_eq!(*map.geometry(), before_geometry);
            for (k, old) in before.iter().enumerate() {
                assert!(same_cell(old, &map.cell(k)), "rejected increment wrote {k}");
            }
            false
        }
    }
}

/// Bitwise cell equality (NaN-safe), via the wire encoding.
fn same_cell(a: &ipc_types::MapCell, b: &ipc_types::MapCell) -> bool {
    let (mut ea, mut eb) = (Vec::new(), Vec::new());
    a.encode_into(&mut ea);
    b.encode_into(&mut eb);
    ea == eb
}
