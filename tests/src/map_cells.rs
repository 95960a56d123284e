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

/// Writes a one-increment recording of a hand-built map: `cell(x_m, y_m)` gives the
/// cell at each cell centre of `geometry`; surface catalogue 21 (the built-in one);
/// `info` names the scenario's start and goal.
pub fn write_map(
    path: &std::path::Path,
    geometry: terrain::GridGeometry,
    cell: impl Fn(f64, f64) -> MapCell,
    info: terrain::ScenarioInfo,
) -> Result<(), Box<dyn std::error::Error>> {
    let map = TerrainMap::new(geometry, 21, terrain::MapParams::default())?;
    let cells: Vec<_> = (0..geometry.len())
        .map(|k| {
            let (i, j) = geometry.cell_of(k);
            let (x, y) = geometry.cell_center(i, j);
            cell(x, y)
        })
        .collect();
    terrain::recording::write_recording(
        path,
        &terrain::recording::Recording {
            increments: vec![whole_map(&map, cells, 1_000_000)],
            scenario: Some(info),
        },
    )?;
    Ok(())
}
