//! Map fixtures shared by the tests that build a map by hand: flat observed ground
//! of one surface, a wall cell on it, and the `NEW_MAP` increment of a whole grid.

use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
use terrain::{Increment, TerrainMap};

/// Flat ground at z = 0, geometry and surface `surface` observed (confidence 1).
pub fn ground(surface: u8) -> MapCell {
    MapCell {
        z_support_m: 0.0,
        z_upper_m: 0.0,
        confidence: 1.0,
        surface,
        flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
        reserved: 0,
    }
}

/// `ground` with a 1.5 m obstruction standing on it (source evidence).
pub fn wall(ground: MapCell) -> MapCell {
    MapCell {
        z_upper_m: 1.5,
        flags: ground.flags | cell_flags::OBSTRUCTION,
        ..ground
    }
}

/// The `NEW_MAP` increment (seq 1) carrying every cell of `map`'s grid, row-major.
pub fn whole_map(map: &TerrainMap, cells: Vec<MapCell>, stamp_ns: u64) -> Increment {
    let g = map.geometry();
    let header = MapIncrementHeader {
        flags: increment_flags::NEW_MAP,
        seq: 1,
        stamp_ns,
        patch_w: g.width,
        patch_h: g.height,
        ..map.header_template()
    };
    Increment { header, cells }
}
