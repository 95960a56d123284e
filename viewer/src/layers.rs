//! Map layers and the cost field as `foxglove.Grid` messages (pure: no I/O).
//!
//! A grid's pose is the map grid's lower-left corner (`origin_x_m`, `origin_y_m`,
//! z = 0) in the `map` frame, cells are `resolution_m` squares, rows run +y and
//! columns +x exactly as the contract stores them (docs/ipc.md §3), so cell data
//! is written in the contract's row-major order without reordering. Values are
//! little-endian; unobserved or not-yet-computed cells are NaN (float layers) so
//! Foxglove leaves them uncoloured.

use crate::msg::Quaternion;
use crate::msg::{Grid, NumericType, PackedElementField, Pose, Timestamp, Vector2, Vector3};
use terrain::{GridGeometry, Heading, TerrainMap};

/// The frame every message of the view is in: the map frame of the contract
/// (x east, y north, metres).
pub const FRAME: &str = "map";

/// A map layer the view publishes (docs/design.md §2 names them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapLayer {
    /// Lower support elevation z_support, m (FLOAT32, NaN unobserved).
    SupportElevation,
    /// Surface catalogue id (UINT8, 0 = none / unobserved).
    Surface,
    /// Surface-ID confidence γ ∈ [0, 1] (FLOAT32, 0 when unobserved).
    Confidence,
    /// Stamped obstruction (UINT8: 1 obstruction, 0 free), as costd stamps it.
    Obstruction,
}

impl MapLayer {
    /// Every layer, in publishing order.
    pub const ALL: [MapLayer; 4] = [
        MapLayer::SupportElevation,
        MapLayer::Surface,
        MapLayer::Confidence,
        MapLayer::Obstruction,
    ];

    /// The layer's topic.
    pub fn topic(self) -> &'static str {
        match self {
            MapLayer::SupportElevation => "/vctp/map/support_elevation",
            MapLayer::Surface => "/vctp/map/surface",
            MapLayer::Confidence => "/vctp/map/confidence",
            MapLayer::Obstruction => "/vctp/map/obstruction",
        }
    }

    /// The name of the grid's field (Foxglove's "color field").
    pub fn field(self) -> &'static str {
        match self {
            MapLayer::SupportElevation => "z_support_m",
            MapLayer::Surface => "surface",
            MapLayer::Confidence => "confidence",
            MapLayer::Obstruction => "obstruction",
        }
    }

    fn kind(self) -> NumericType {
        match self {
            MapLayer::SupportElevation | MapLayer::Confidence => NumericType::Float32,
            MapLayer::Surface | MapLayer::Obstruction => NumericType::Uint8,
        }
    }
}

/// Topic of the cost grid (K of one heading bin).
pub const COST_TOPIC: &str = "/vctp/cost/k";

/// A grid over `g` with one cell of `fields` (offsets packed in order) per map cell.
fn grid(g: &GridGeometry, stamp: Timestamp, fields: &[(&str, NumericType)], data: Vec<u8>) -> Grid {
    let mut offset = 0;
    let fields = fields
        .iter()
        .map(|&(name, kind)| {
            let f = PackedElementField {
                name: name.to_string(),
                offset,
                kind,
            };
            offset += kind.size();
            f
        })
        .collect();
    let res = f64::from(g.resolution_m);
    Grid {
        timestamp: stamp,
        frame_id: FRAME.to_string(),
        pose: Pose {
            position: Vector3 {
                x: g.origin_x_m,
                y: g.origin_y_m,
                z: 0.0,
            },
            orientation: Quaternion::IDENTITY,
        },
        column_count: g.width,
        cell_size: Vector2 { x: res, y: res },
        row_stride: offset * g.width,
        cell_stride: offset,
        fields,
        data,
    }
}

/// The layer `layer` of `map` as a grid.
pub fn map_layer_grid(map: &TerrainMap, layer: MapLayer, stamp: Timestamp) -> Grid {
    let n = map.geometry().len();
    let mut data = Vec::with_capacity(n * layer.kind().size() as usize);
    match layer {
        MapLayer::SupportElevation => {
            for &z in map.z_support() {
                data.extend_from_slice(&z.to_le_bytes());
            }
        }
        MapLayer::Confidence => {
            for &c in map.confidence() {
                data.extend_from_slice(&c.to_le_bytes());
            }
        }
        MapLayer::Surface => data.extend_from_slice(map.surface()),
        MapLayer::Obstruction => data.extend(map.obstruction().iter().map(|&o| u8::from(o))),
    }
    grid(
        map.geometry(),
        stamp,
        &[(layer.field(), layer.kind())],
        data,
    )
}

/// The cost of one heading bin over the grid, as the view keeps it: per cell the
/// multiplier K (NaN where inadmissible or not yet computed) and the
/// inadmissibility reasons bitmask (docs/ipc.md §4.4; 0 = admissible).
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingLayer {
    /// The heading bin.
    pub heading: Heading,
    /// Grid of the field.
    pub geometry: GridGeometry,
    /// K per cell (row-major); NaN where inadmissible or unknown.
    pub k: Vec<f32>,
    /// Reasons per cell (row-major).
    pub reasons: Vec<u8>,
}

impl HeadingLayer {
    /// An all-unknown layer over `geometry`.
    pub fn new(heading: Heading, geometry: GridGeometry) -> Self {
        let n = geometry.len();
        Self {
            heading,
            geometry,
            k: vec![f32::NAN; n],
            reasons: vec![0; n],
        }
    }

    /// Copies heading `self.heading` of a rectangle of cells (`w` wide, row-major,
    /// at cell (i0, j0)) into the layer. The caller checked that the rectangle lies
    /// inside the grid and that `cells.len() == w · h` (`ipc_types::check`).
    pub fn apply_rect(&mut self, (i0, j0, w): (u32, u32, u32), cells: &[ipc_types::CellCost]) {
        let h = self.heading.index();
        let w = w.max(1) as usize;
        for (k, c) in cells.iter().enumerate() {
            let i = i0 as usize + k % w;
            let j = j0 as usize + k / w;
            let index = j * self.geometry.width as usize + i;
            let (Some(slot_k), Some(slot_r)) = (self.k.get_mut(index), self.reasons.get_mut(index))
            else {
                continue;
            };
            let hc = c.headings[h];
            *slot_r = hc.reasons;
            *slot_k = if hc.reasons == 0 && hc.k.is_finite() {
                hc.k
            } else {
                f32::NAN
            };
        }
    }

    /// The layer as a grid with fields `k` (FLOAT32) and `reasons` (UINT8).
    pub fn grid(&self, stamp: Timestamp) -> Grid {
        let mut data = Vec::with_capacity(self.k.len() * 5);
        for (k, r) in self.k.iter().zip(&self.reasons) {
            data.extend_from_slice(&k.to_le_bytes());
            data.push(*r);
        }
        grid(
            &self.geometry,
            stamp,
            &[("k", NumericType::Float32), ("reasons", NumericType::Uint8)],
            data,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::{check::assert_valid, GRID_JSON};
    use ipc_types::{
        cell_flags, increment_flags, CellCost, HeadingCost, MapCell, MapIncrementHeader,
    };
    use terrain::MapParams;

    fn map() -> TerrainMap {
        let g = GridGeometry::new(10.0, -2.0, 0.5, 3, 2).unwrap_or_else(|e| panic!("{e}"));
        let mut m = TerrainMap::new(g, 7, MapParams::default()).unwrap_or_else(|e| panic!("{e}"));
        let h = MapIncrementHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            flags: increment_flags::NEW_MAP,
            seq: 1,
            map_id: 7,
            origin_x_m: 10.0,
            origin_y_m: -2.0,
            resolution_m: 0.5,
            width: 3,
            height: 2,
            patch_w: 3,
            patch_h: 2,
            ..MapIncrementHeader::default()
        };
        let observed = |z: f32, surface: u8| MapCell {
            z_support_m: z,
            z_upper_m: z,
            confidence: 0.5,
            surface,
            flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
            reserved: 0,
        };
        let mut cells = vec![observed(1.0, 3); 6];
        cells[1] = MapCell::default(); // (1, 0) unobserved
        cells[5].flags |= cell_flags::OBSTRUCTION; // (2, 1)
        cells[5].surface = 5;
        m.apply(&h, &cells).unwrap_or_else(|e| panic!("{e}"));
        m
    }

    fn f32_at(g: &Grid, cell: usize, offset: u32) -> f32 {
        let at = cell * g.cell_stride as usize + offset as usize;
        let mut b = [0u8; 4];
        b.copy_from_slice(&g.data[at..at + 4]);
        f32::from_le_bytes(b)
    }

    #[test]
    fn map_layers_keep_the_contract_geometry_and_cell_order() {
        let m = map();
        let stamp = Timestamp::from_ns(5);
        let z = map_layer_grid(&m, MapLayer::SupportElevation, stamp);
        assert_eq!((z.column_count, z.cell_stride, z.row_stride), (3, 4, 12));
        assert_eq!(z.data.len(), 6 * 4);
        assert_eq!((z.pose.position.x, z.pose.position.y), (10.0, -2.0));
        assert_eq!(z.cell_size, Vector2 { x: 0.5, y: 0.5 });
        assert_eq!(f32_at(&z, 0, 0), 1.0);
        assert!(
            f32_at(&z, 1, 0).is_nan(),
            "unobserved support is NaN, never 0 m"
        );
        let s = map_layer_grid(&m, MapLayer::Surface, stamp);
        assert_eq!(s.data, vec![3, 0, 3, 3, 3, 5]);
        let o = map_layer_grid(&m, MapLayer::Obstruction, stamp);
        assert_eq!(o.data, vec![0, 0, 0, 0, 0, 1]);
        let c = map_layer_grid(&m, MapLayer::Confidence, stamp);
        assert_eq!(f32_at(&c, 1, 0), 0.0);
        assert_eq!(f32_at(&c, 2, 0), 0.5);
        for layer in MapLayer::ALL {
            assert_valid(GRID_JSON, &map_layer_grid(&m, layer, stamp));
        }
    }

    #[test]
    fn the_heading_layer_takes_one_bin_and_blanks_inadmissible_pairs() {
        let g = GridGeometry::new(0.0, 0.0, 1.0, 3, 2).unwrap_or_else(|e| panic!("{e}"));
        let mut layer = HeadingLayer::new(Heading::new(2), g);
        let cell = |k: f32, reasons: u8| {
            let mut c = CellCost::default();
            for (h, hc) in c.headings.iter_mut().enumerate() {
                *hc = HeadingCost {
                    k: if h == 2 { k } else { 99.0 },
                    reasons: if h == 2 { reasons } else { 0 },
                    ..HeadingCost::default()
                };
            }
            c
        };
        // A 2 × 1 rectangle at (1, 1): cells 4 and 5.
        layer.apply_rect((1, 1, 2), &[cell(1.5, 0), cell(f32::INFINITY, 0b1_0000)]);
        assert!(layer.k[0].is_nan(), "not computed yet");
        assert_eq!(layer.k[4], 1.5);
        assert!(layer.k[5].is_nan());
        assert_eq!(layer.reasons[5], 0b1_0000);
        let grid = layer.grid(Timestamp::default());
        assert_eq!((grid.cell_stride, grid.row_stride), (5, 15));
        assert_eq!(grid.fields[1].offset, 4);
        assert_eq!(f32_at(&grid, 4, 0), 1.5);
        assert_eq!(grid.data[5 * 5 + 4], 0b1_0000);
        assert_valid(GRID_JSON, &grid);
    }
}
