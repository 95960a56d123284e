//! Shared terrain-building helpers of the scenario families: a full-grid cell canvas,
//! smooth height profiles and the sequencing of patches into increments.

use crate::grid::GridGeometry;
use crate::increment::Increment;
use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};

/// Time between consecutive increments of a scenario, ns (100 ms).
pub(crate) const INCREMENT_PERIOD_NS: u64 = 100_000_000;

/// Surface IDs of the shipped catalogue (`config/surfaces.toml`).
pub mod surface_ids {
    /// Pavement (rigid).
    pub const PAVEMENT: u8 = 1;
    /// Gravel.
    pub const GRAVEL: u8 = 2;
    /// Dirt (sandy loam).
    pub const DIRT: u8 = 3;
    /// Grass.
    pub const GRASS: u8 = 4;
    /// Dry sand.
    pub const DRY_SAND: u8 = 5;
    /// Mud (clayey soil).
    pub const MUD: u8 = 6;
    /// Snow.
    pub const SNOW: u8 = 7;
    /// Compacted two-track (the wheel strips of the contact-placement family).
    pub const COMPACTED: u8 = 8;
}

/// A fully observed simulated ground cell (confidence 1, span 0).
pub(crate) fn ground_cell(z_m: f64, surface: u8) -> MapCell {
    let z = z_m as f32;
    MapCell {
        z_support_m: z,
        z_upper_m: z,
        confidence: 1.0,
        surface,
        flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
        reserved: 0,
    }
}

/// A rectangle of cells: columns `i0..i0 + w`, rows `j0..j0 + h`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rect {
    pub(crate) i0: u32,
    pub(crate) j0: u32,
    pub(crate) w: u32,
    pub(crate) h: u32,
}

impl Rect {
    /// The cells whose centres lie in `[x0, x1) × [y0, y1)` (map metres), clipped to
    /// the grid; may be empty.
    pub(crate) fn covering_m(g: &GridGeometry, x0: f64, x1: f64, y0: f64, y1: f64) -> Self {
        let r = f64::from(g.resolution_m);
        // Centre of column i is origin + (i + 0.5)·r: i ≥ (x − origin)/r − 0.5.
        let first = |v: f64, origin: f64, n: u32| {
            ((v - origin) / r - 0.5 - 1e-9)
                .ceil()
                .clamp(0.0, f64::from(n)) as u32
        };
        let (i0, i1) = (
            first(x0, g.origin_x_m, g.width),
            first(x1, g.origin_x_m, g.width),
        );
        let (j0, j1) = (
            first(y0, g.origin_y_m, g.height),
            first(y1, g.origin_y_m, g.height),
        );
        Self {
            i0,
            j0,
            w: i1.saturating_sub(i0),
            h: j1.saturating_sub(j0),
        }
    }

    /// Whether the rectangle holds no cell.
    pub(crate) fn is_empty(&self) -> bool {
        self.w == 0 || self.h == 0
    }
}

/// The cells of a whole grid, row-major, all unobserved until painted.
#[derive(Debug, Clone)]
pub(crate) struct Canvas {
    geometry: GridGeometry,
    cells: Vec<MapCell>,
}

impl Canvas {
    /// An all-unobserved canvas.
    pub(crate) fn new(geometry: GridGeometry) -> Self {
        Self {
            geometry,
            cells: vec![MapCell::UNOBSERVED; geometry.len()],
        }
    }

    /// The canvas geometry.
    pub(crate) fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Sets every cell to `f(x_m, y_m)` evaluated at its centre.
    pub(crate) fn paint(&mut self, f: impl Fn(f64, f64) -> MapCell) {
        let g = self.geometry;
        for j in 0..g.height {
            for i in 0..g.width {
                let (x, y) = g.cell_center(i, j);
                self.cells[g.index(i, j)] = f(x, y);
            }
        }
    }

    /// Applies `f` to every cell of `rect`, given the cell and its centre.
    pub(crate) fn modify(&mut self, rect: Rect, f: impl Fn(&mut MapCell, f64, f64)) {
        let g = self.geometry;
        for j in rect.j0..rect.j0 + rect.h {
            for i in rect.i0..rect.i0 + rect.w {
                let (x, y) = g.cell_center(i, j);
                f(&mut self.cells[g.index(i, j)], x, y);
            }
        }
    }

    /// The cells of `rect`, row-major within the rectangle.
    pub(crate) fn patch(&self, rect: Rect) -> Vec<MapCell> {
        let g = self.geometry;
        let mut out = Vec::with_capacity(rect.w as usize * rect.h as usize);
        for j in rect.j0..rect.j0 + rect.h {
            let start = g.index(rect.i0, j);
            out.extend_from_slice(&self.cells[start..start + rect.w as usize]);
        }
        out
    }
}

/// Numbers patches into increments: `seq` from 1, `stamp_ns` 100 ms apart, the first
/// one flagged [`increment_flags::NEW_MAP`].
#[derive(Debug)]
pub(crate) struct Sequencer {
    template: MapIncrementHeader,
    out: Vec<Increment>,
}

impl Sequencer {
    /// A sequencer for map `map_id` on `geometry`.
    pub(crate) fn new(geometry: &GridGeometry, map_id: u64) -> Self {
        Self {
            template: MapIncrementHeader {
                schema_version: ipc_types::PROTOCOL_VERSION,
                map_id,
                origin_x_m: geometry.origin_x_m,
                origin_y_m: geometry.origin_y_m,
                resolution_m: geometry.resolution_m,
                width: geometry.width,
                height: geometry.height,
                ..MapIncrementHeader::default()
            },
            out: Vec::new(),
        }
    }

    /// Appends the increment carrying `rect` of `canvas` (skipped if `rect` is empty).
    pub(crate) fn push(&mut self, canvas: &Canvas, rect: Rect) {
        if rect.is_empty() {
            return;
        }
        let seq = self.out.len() as u64 + 1;
        let header = MapIncrementHeader {
            flags: if seq == 1 {
                increment_flags::NEW_MAP
            } else {
                0
            },
            seq,
            stamp_ns: seq * INCREMENT_PERIOD_NS,
            patch_i0: rect.i0,
            patch_j0: rect.j0,
            patch_w: rect.w,
            patch_h: rect.h,
            ..self.template
        };
        self.out.push(Increment {
            header,
            cells: canvas.patch(rect),
        });
    }

    /// Appends the whole canvas as `bands` increments of consecutive rows.
    pub(crate) fn push_row_bands(&mut self, canvas: &Canvas, bands: u32) {
        let g = *canvas.geometry();
        let bands = bands.clamp(1, g.height);
        let mut j0 = 0;
        for b in 0..bands {
            let j1 = g.height * (b + 1) / bands;
            self.push(
                canvas,
                Rect {
                    i0: 0,
                    j0,
                    w: g.width,
                    h: j1 - j0,
                },
            );
            j0 = j1;
        }
    }

    /// The increments in order.
    pub(crate) fn finish(self) -> Vec<Increment> {
        self.out
    }
}

/// A C¹ ramp: 0 for `v ≤ v0`, slope 1 for `v ≥ v0 + blend_m`, and the integral of
/// the cubic smoothstep 3u² − 2u³ in between, so a profile built from ramps has no slope kinks.
pub(crate) fn soft_ramp(v: f64, v0: f64, blend_m: f64) -> f64 {
    let u = (v - v0) / blend_m;
    if u <= 0.0 {
        0.0
    } else if u >= 1.0 {
        blend_m * (u - 0.5)
    } else {
        blend_m * (u * u * u - 0.5 * u * u * u * u)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn soft_ramp_is_continuous_with_unit_slope() {
        let b = 1.5;
        let eps = 1e-6;
        for v0 in [0.0, 2.0] {
            for v in [v0, v0 + b] {
                let jump = soft_ramp(v + eps, v0, b) - soft_ramp(v - eps, v0, b);
                assert!(jump.abs() < 1e-5, "jump {jump} at {v}");
            }
            let slope = (soft_ramp(v0 + b + 1.0, v0, b) - soft_ramp(v0 + b + 0.5, v0, b)) / 0.5;
            assert!((slope - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn covering_rect_selects_centres() {
        let g = GridGeometry::new(0.0, 0.0, 0.2, 200, 120).unwrap();
        let r = Rect::covering_m(&g, 1.0, 2.0, 0.0, 24.0);
        // Centres 1.1, 1.3, ..., 1.9 → columns 5..=9.
        assert_eq!((r.i0, r.w, r.j0, r.h), (5, 5, 0, 120));
        assert!(Rect::covering_m(&g, 50.0, 60.0, 0.0, 1.0).is_empty());
    }
}
