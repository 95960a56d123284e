//! The layered terrain map (docs/design.md §2) and the application of increments.

use crate::grid::{BilinearStencil, GridGeometry};
use crate::stamping;
use crate::MapError;
use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};

pub use crate::catalogue::MAX_SURFACE_ID;

/// Largest accepted elevation magnitude of a cell, m (far beyond any terrain;
/// larger values are corrupt data and would break the plane fits in f32).
pub const MAX_ELEVATION_M: f32 = 1.0e5;

/// Parameters of the map model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapParams {
    /// A cell is an obstruction when its upper/lower span, or the support step to an
    /// 8-neighbour, exceeds this, m (Sec. III-E: 0.30 m).
    pub obstruction_step_m: f32,
    /// A finite value change larger than this marks a cell changed (Sec. III-C: 1e-4).
    pub change_tolerance: f32,
}

impl Default for MapParams {
    fn default() -> Self {
        Self {
            obstruction_step_m: 0.30,
            change_tolerance: 1e-4,
        }
    }
}

/// A bilinear height sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sample {
    /// Outside the bilinear domain (the rectangle spanned by the outermost cell centres).
    Outside,
    /// At least one of the four surrounding cells has no observed geometry.
    Unobserved,
    /// Interpolated support height, m.
    Observed(f32),
}

/// What an increment changed: exact, sorted, duplicate-free cell index lists.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChangeSet {
    /// The increment started a new map: every cell is to be treated as changed.
    pub reset: bool,
    /// Cells whose stored values or flags changed (1e-4 / flag rule).
    pub cells: Vec<u32>,
    /// Cells whose stamped obstruction state flipped (changed cells or their neighbours).
    pub obstruction: Vec<u32>,
}

impl ChangeSet {
    /// Whether nothing changed.
    pub fn is_empty(&self) -> bool {
        !self.reset && self.cells.is_empty() && self.obstruction.is_empty()
    }

    /// Union of `cells` and `obstruction`, sorted and duplicate-free: every cell a
    /// vehicle query may read differently now.
    pub fn dirty(&self) -> Vec<u32> {
        let mut v = Vec::with_capacity(self.cells.len() + self.obstruction.len());
        v.extend_from_slice(&self.cells);
        v.extend_from_slice(&self.obstruction);
        v.sort_unstable();
        v.dedup();
        v
    }
}

/// The persistent 2.5D terrain map: per-cell layers in row-major order.
///
/// Unobserved values are stored normalised (NaN heights, surface 0, confidence 0),
/// so an unobserved cell is never read as 0 m or as a low-cost surface.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainMap {
    geometry: GridGeometry,
    map_id: u64,
    params: MapParams,
    z_support: Vec<f32>,
    z_upper: Vec<f32>,
    confidence: Vec<f32>,
    surface: Vec<u8>,
    flags: Vec<u8>,
    obstruction: Vec<bool>,
}

impl TerrainMap {
    /// An all-unobserved map.
    pub fn new(geometry: GridGeometry, map_id: u64, params: MapParams) -> Result<Self, MapError> {
        geometry.validate()?;
        let n = geometry.len();
        Ok(Self {
            geometry,
            map_id,
            params,
            z_support: vec![f32::NAN; n],
            z_upper: vec![f32::NAN; n],
            confidence: vec![0.0; n],
            surface: vec![0; n],
            flags: vec![0; n],
            obstruction: vec![false; n],
        })
    }

    /// Grid geometry.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }
    /// Map identity.
    pub fn map_id(&self) -> u64 {
        self.map_id
    }
    /// Map parameters.
    pub fn params(&self) -> &MapParams {
        &self.params
    }
    /// Support elevation layer, m (NaN where unobserved).
    pub fn z_support(&self) -> &[f32] {
        &self.z_support
    }
    /// Upper elevation layer, m (NaN where unobserved).
    pub fn z_upper(&self) -> &[f32] {
        &self.z_upper
    }
    /// Surface confidence layer γ (0 where unobserved).
    pub fn confidence(&self) -> &[f32] {
        &self.confidence
    }
    /// Surface ID layer (0 where unobserved).
    pub fn surface(&self) -> &[u8] {
        &self.surface
    }
    /// Input flag layer ([`cell_flags`]).
    pub fn flags(&self) -> &[u8] {
        &self.flags
    }
    /// Stamped obstruction layer.
    pub fn obstruction(&self) -> &[bool] {
        &self.obstruction
    }

    /// Whether cell `index` has observed geometry.
    #[inline]
    pub fn geometry_observed(&self, index: usize) -> bool {
        self.flags[index] & cell_flags::GEOMETRY_OBSERVED != 0
    }

    /// Whether cell `index` has an observed surface label.
    #[inline]
    pub fn surface_observed(&self, index: usize) -> bool {
        self.flags[index] & cell_flags::SURFACE_OBSERVED != 0
    }

    /// The stored state of cell `index` as a contract cell.
    pub fn cell(&self, index: usize) -> MapCell {
        MapCell {
            z_support_m: self.z_support[index],
            z_upper_m: self.z_upper[index],
            confidence: self.confidence[index],
            surface: self.surface[index],
            flags: self.flags[index],
            reserved: 0,
        }
    }

    /// The increment header that describes this map's geometry (patch empty).
    pub fn header_template(&self) -> MapIncrementHeader {
        MapIncrementHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            map_id: self.map_id,
            origin_x_m: self.geometry.origin_x_m,
            origin_y_m: self.geometry.origin_y_m,
            resolution_m: self.geometry.resolution_m,
            width: self.geometry.width,
            height: self.geometry.height,
            ..Default::default()
        }
    }

    /// Support height at the point given by `stencil` relative to cell (i, j)'s centre.
    #[inline]
    pub fn sample_stencil(&self, i: u32, j: u32, s: &BilinearStencil) -> Sample {
        let i0 = i64::from(i) + i64::from(s.di);
        let j0 = j64(j) + i64::from(s.dj);
        // The four centres (i0..=i0+1, j0..=j0+1) must exist; a zero fraction still
        // needs the neighbour to exist so the domain is the same for every stencil.
        if !(self.geometry.contains(i0, j0) && self.geometry.contains(i0 + 1, j0 + 1)) {
            return Sample::Outside;
        }
        let w = self.geometry.width as usize;
        let k = j0 as usize * w + i0 as usize;
        let (z00, z10, z01, z11) = (
            self.z_support[k],
            self.z_support[k + 1],
            self.z_support[k + w],
            self.z_support[k + w + 1],
        );
        let f = cell_flags::GEOMETRY_OBSERVED;
        if self.flags[k] & self.flags[k + 1] & self.flags[k + w] & self.flags[k + w + 1] & f == 0 {
            return Sample::Unobserved;
        }
        Sample::Observed(s.blend(z00, z10, z01, z11))
    }

    /// Support height at a map point (bilinear over the four surrounding centres).
    pub fn sample_support(&self, x_m: f64, y_m: f64) -> Sample {
        let r = f64::from(self.geometry.resolution_m);
        // Express the point relative to cell (0, 0)'s centre.
        let dx = x_m - (self.geometry.origin_x_m + 0.5 * r);
        let dy = y_m - (self.geometry.origin_y_m + 0.5 * r);
        if !(dx.is_finite() && dy.is_finite()) || dx.abs() > 1e12 || dy.abs() > 1e12 {
            return Sample::Outside;
        }
        let s = BilinearStencil::from_offset(dx, dy, self.geometry.resolution_m);
        self.sample_stencil(0, 0, &s)
    }

    /// Validates and applies an increment atomically (nothing is written if any cell
    /// is invalid) and returns the exact set of changed cells.
    pub fn apply(
        &mut self,
        header: &MapIncrementHeader,
        cells: &[MapCell],
    ) -> Result<ChangeSet, MapError> {
        if header.flags & !increment_flags::ALL != 0 {
            return Err(MapError::UnknownFlags(header.flags));
        }
        let geometry = GridGeometry::of_increment(header);
        let reset = header.flags & increment_flags::NEW_MAP != 0;
        if reset {
            geometry.validate()?;
        } else if geometry != self.geometry || header.map_id != self.map_id {
            return Err(MapError::GeometryMismatch {
                expected: format!("map {} {}", self.map_id, self.geometry.describe()),
                found: format!("map {} {}", header.map_id, geometry.describe()),
            });
        }
        validate_patch(&geometry, header, cells)?;
        if reset {
            *self = TerrainMap::new(geometry, header.map_id, self.params)?;
        }
        let mut changes = ChangeSet {
            reset,
            ..ChangeSet::default()
        };
        let w = header.patch_w as usize;
        for (k, cell) in cells.iter().enumerate() {
            let i = header.patch_i0 + (k % w) as u32;
            let j = header.patch_j0 + (k / w) as u32;
            let index = self.geometry.index(i, j);
            let new = normalise(cell);
            if self.differs(index, &new) {
                self.z_support[index] = new.z_support_m;
                self.z_upper[index] = new.z_upper_m;
                self.confidence[index] = new.confidence;
                self.surface[index] = new.surface;
                self.flags[index] = new.flags;
                changes.cells.push(index as u32);
            }
        }
        changes.cells.sort_unstable();
        changes.obstruction = if reset {
            stamping::restamp_all(self)
        } else {
            stamping::restamp_around(self, &changes.cells)
        };
        Ok(changes)
    }

    fn differs(&self, index: usize, new: &MapCell) -> bool {
        let tol = self.params.change_tolerance;
        let value_differs = |a: f32, b: f32| match (a.is_nan(), b.is_nan()) {
            (true, true) => false,
            (false, false) => (a - b).abs() > tol,
            _ => true,
        };
        self.flags[index] != new.flags
            || self.surface[index] != new.surface
            || value_differs(self.z_support[index], new.z_support_m)
            || value_differs(self.z_upper[index], new.z_upper_m)
            || value_differs(self.confidence[index], new.confidence)
    }

    pub(crate) fn set_obstruction(&mut self, index: usize, value: bool) {
        self.obstruction[index] = value;
    }
}

#[inline]
fn j64(j: u32) -> i64 {
    i64::from(j)
}

/// Stores unobserved values in one canonical form.
fn normalise(c: &MapCell) -> MapCell {
    let mut out = *c;
    out.reserved = 0;
    if c.flags & cell_flags::GEOMETRY_OBSERVED == 0 {
        out.z_support_m = f32::NAN;
        out.z_upper_m = f32::NAN;
    }
    if c.flags & cell_flags::SURFACE_OBSERVED == 0 {
        out.surface = 0;
        out.confidence = 0.0;
    }
    out
}

fn validate_patch(
    g: &GridGeometry,
    h: &MapIncrementHeader,
    cells: &[MapCell],
) -> Result<(), MapError> {
    let fits =
        |start: u32, len: u32, size: u32| u64::from(start) + u64::from(len) <= u64::from(size);
    if !fits(h.patch_i0, h.patch_w, g.width) || !fits(h.patch_j0, h.patch_h, g.height) {
        return Err(MapError::PatchOutsideGrid {
            i0: h.patch_i0,
            j0: h.patch_j0,
            w: h.patch_w,
            h: h.patch_h,
            width: g.width,
            height: g.height,
        });
    }
    let need = h.patch_w as usize * h.patch_h as usize;
    if cells.len() != need {
        return Err(MapError::CellCount {
            need,
            found: cells.len(),
        });
    }
    let w = h.patch_w.max(1) as usize;
    for (k, c) in cells.iter().enumerate() {
        let i = h.patch_i0 + (k % w) as u32;
        let j = h.patch_j0 + (k / w) as u32;
        let bad = |field: &'static str, problem: String| MapError::InvalidCell {
            i,
            j,
            field,
            problem,
        };
        if c.flags & !cell_flags::ALL != 0 {
            return Err(bad(
                "flags",
                format!("{:#x} has bits undefined in protocol v1", c.flags),
            ));
        }
        if c.flags & cell_flags::GEOMETRY_OBSERVED != 0 {
            if !c.z_support_m.is_finite() {
                return Err(bad(
                    "z_support_m",
                    format!("{} is not finite but geometry is observed", c.z_support_m),
                ));
            }
            for (field, z) in [("z_support_m", c.z_support_m), ("z_upper_m", c.z_upper_m)] {
                if z.is_finite() && z.abs() > MAX_ELEVATION_M {
                    return Err(bad(
                        field,
                        format!("{z} m is beyond the ±{MAX_ELEVATION_M} m elevation range"),
                    ));
                }
            }
            if c.z_upper_m.is_infinite() {
                return Err(bad(
                    "z_upper_m",
                    format!("{} is infinite (use NaN for unobserved)", c.z_upper_m),
                ));
            }
            if c.z_upper_m.is_finite() && c.z_upper_m < c.z_support_m - 1e-3 {
                return Err(bad(
                    "z_upper_m",
                    format!("{} lies below z_support_m {}", c.z_upper_m, c.z_support_m),
                ));
            }
        }
        if c.flags & cell_flags::SURFACE_OBSERVED != 0 {
            if !(c.confidence.is_finite() && (0.0..=1.0).contains(&c.confidence)) {
                return Err(bad(
                    "confidence",
                    format!("{} is outside [0, 1]", c.confidence),
                ));
            }
            if c.surface > MAX_SURFACE_ID {
                return Err(bad(
                    "surface",
                    format!(
                        "ID {} is above the largest surface ID {MAX_SURFACE_ID}",
                        c.surface
                    ),
                ));
            }
            if c.surface == 0 {
                return Err(bad(
                    "surface",
                    "ID 0 (none) but the surface is flagged observed".into(),
                ));
            }
        }
    }
    Ok(())
}
