//! Map builders shared by the costd integration tests.
#![allow(dead_code, clippy::unwrap_used)]

use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader, PROTOCOL_VERSION};
use terrain::{MapParams, TerrainMap};

/// Grid resolution of the test maps, m.
pub(crate) const RES: f32 = 0.2;

/// An observed cell at height `z` with surface `sid` (0 = unlabelled) and confidence `gamma`.
pub(crate) fn cell(z: f32, sid: u8, gamma: f32) -> MapCell {
    let mut flags = cell_flags::GEOMETRY_OBSERVED;
    if sid != 0 {
        flags |= cell_flags::SURFACE_OBSERVED;
    }
    MapCell {
        z_support_m: z,
        z_upper_m: z,
        confidence: if sid != 0 { gamma } else { 0.0 },
        surface: sid,
        flags,
        reserved: 0,
    }
}

/// A header for a `w × h` map with the patch `(i0, j0, pw, ph)`.
pub(crate) fn header(
    w: u32,
    h: u32,
    patch: (u32, u32, u32, u32),
    new_map: bool,
) -> MapIncrementHeader {
    MapIncrementHeader {
        schema_version: PROTOCOL_VERSION,
        flags: if new_map { increment_flags::NEW_MAP } else { 0 },
        map_id: 7,
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        resolution_m: RES,
        width: w,
        height: h,
        patch_i0: patch.0,
        patch_j0: patch.1,
        patch_w: patch.2,
        patch_h: patch.3,
        ..Default::default()
    }
}

/// A `w × h` map whose cell (i, j) is `f(i, j)`.
pub(crate) fn map_from(w: u32, h: u32, f: impl Fn(u32, u32) -> MapCell) -> TerrainMap {
    let mut cells = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        for i in 0..w {
            cells.push(f(i, j));
        }
    }
    let hd = header(w, h, (0, 0, w, h), true);
    let mut map = TerrainMap::new(
        terrain::GridGeometry::new(0.0, 0.0, RES, w, h).unwrap(),
        7,
        MapParams::default(),
    )
    .unwrap();
    map.apply(&hd, &cells).unwrap();
    map
}

/// Centre of cell (i, j), m.
pub(crate) fn centre(i: u32, j: u32) -> (f64, f64) {
    (
        (f64::from(i) + 0.5) * f64::from(RES),
        (f64::from(j) + 0.5) * f64::from(RES),
    )
}
