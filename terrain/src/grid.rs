//! Grid geometry (docs/design.md §2): origin = lower-left corner, square cells, row-major storage.

use crate::MapError;

/// Geometry of a map grid. Cell (i, j) has its centre at
/// origin + ((i + 0.5)·res, (j + 0.5)·res); index = j·width + i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    /// x of the lower-left corner, m.
    pub origin_x_m: f64,
    /// y of the lower-left corner, m.
    pub origin_y_m: f64,
    /// Cell edge, m.
    pub resolution_m: f32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

/// Largest grid accepted (cells), so untrusted headers cannot demand unbounded memory
/// (the contract's limit, `ipc_types::check::MAX_GRID_CELLS`).
pub const MAX_CELLS: usize = ipc_types::check::MAX_GRID_CELLS;

/// Bilinear interpolation of a point given relative to a cell centre: the lower-left
/// of the four surrounding centres is (i + di, j + dj); tx, ty ∈ [0, 1) are the
/// fractions towards the next centre. Constant for a fixed offset, so it can be
/// precomputed once per heading and sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BilinearStencil {
    /// Column offset of the lower-left centre.
    pub di: i32,
    /// Row offset of the lower-left centre.
    pub dj: i32,
    /// Fraction along x.
    pub tx: f32,
    /// Fraction along y.
    pub ty: f32,
}

impl BilinearStencil {
    /// The stencil of a point at (dx_m, dy_m) from any cell centre of a grid of `resolution_m`.
    pub fn from_offset(dx_m: f64, dy_m: f64, resolution_m: f32) -> Self {
        let fx = dx_m / f64::from(resolution_m);
        let fy = dy_m / f64::from(resolution_m);
        // Snap values within 1e-6 cells of a centre line, so that e.g. 0.96/0.2 = 4.8
        // does not become 4.79999 → floor 4 with tx≈1 in one heading and 5 with
        // tx≈0 in another: either is correct, the snapped one is deterministic.
        let snap = |f: f64| {
            let r = f.round();
            if (f - r).abs() < 1e-6 {
                r
            } else {
                f
            }
        };
        let (fx, fy) = (snap(fx), snap(fy));
        let (ix, iy) = (fx.floor(), fy.floor());
        Self {
            di: ix as i32,
            dj: iy as i32,
            tx: (fx - ix) as f32,
            ty: (fy - iy) as f32,
        }
    }

    /// Bilinear blend of the four corner values (z00 at (di,dj), z10 at (di+1,dj), …).
    #[inline]
    pub fn blend(&self, z00: f32, z10: f32, z01: f32, z11: f32) -> f32 {
        let (tx, ty) = (self.tx, self.ty);
        let a = z00 + tx * (z10 - z00);
        let b = z01 + tx * (z11 - z01);
        a + ty * (b - a)
    }
}

/// A contract header that describes a grid (increments, cost updates and their
/// snapshots all carry origin, resolution and size).
pub trait GridHeader {
    /// `(origin_x_m, origin_y_m, resolution_m, width, height)`.
    fn grid(&self) -> (f64, f64, f32, u32, u32);
}

macro_rules! grid_header {
    ($($t:ty),*) => {$(
        impl GridHeader for $t {
            fn grid(&self) -> (f64, f64, f32, u32, u32) {
                (self.origin_x_m, self.origin_y_m, self.resolution_m, self.width, self.height)
            }
        }
    )*};
}

grid_header!(ipc_types::MapIncrementHeader, ipc_types::CostUpdateHeader);

impl GridGeometry {
    /// The grid `h` describes, as it stands (the header checks of
    /// `ipc_types::check`, or [`GridGeometry::new`], validate it).
    pub fn of_header(h: &impl GridHeader) -> Self {
        let (origin_x_m, origin_y_m, resolution_m, width, height) = h.grid();
        Self {
            origin_x_m,
            origin_y_m,
            resolution_m,
            width,
            height,
        }
    }

    /// The geometry an increment header describes (not validated).
    pub fn of_increment(h: &ipc_types::MapIncrementHeader) -> Self {
        Self {
            origin_x_m: h.origin_x_m,
            origin_y_m: h.origin_y_m,
            resolution_m: h.resolution_m,
            width: h.width,
            height: h.height,
        }
    }

    /// A validated geometry.
    pub fn new(
        origin_x_m: f64,
        origin_y_m: f64,
        resolution_m: f32,
        width: u32,
        height: u32,
    ) -> Result<Self, MapError> {
        let g = Self {
            origin_x_m,
            origin_y_m,
            resolution_m,
            width,
            height,
        };
        g.validate()?;
        Ok(g)
    }

    /// Checks finiteness, a positive resolution and a bounded, non-empty size.
    pub fn validate(&self) -> Result<(), MapError> {
        let max = ipc_types::bounds::MAX_COORD_M;
        if !(self.origin_x_m.is_finite() && self.origin_y_m.is_finite())
            || self.origin_x_m.abs() > max
            || self.origin_y_m.abs() > max
        {
            return Err(MapError::InvalidGeometry(format!(
                "origin ({}, {}) m must be finite and within ±{max} m",
                self.origin_x_m, self.origin_y_m
            )));
        }
        let (lo, hi) = (
            ipc_types::check::MIN_RESOLUTION_M,
            ipc_types::check::MAX_RESOLUTION_M,
        );
        if !(self.resolution_m.is_finite() && (lo..=hi).contains(&self.resolution_m)) {
            return Err(MapError::InvalidGeometry(format!(
                "resolution_m {} must be in [{lo}, {hi}] m",
                self.resolution_m
            )));
        }
        if self.width == 0 || self.height == 0 {
            return Err(MapError::InvalidGeometry(format!(
                "grid {}×{} is empty",
                self.width, self.height
            )));
        }
        if (self.width as usize).saturating_mul(self.height as usize) > MAX_CELLS {
            return Err(MapError::InvalidGeometry(format!(
                "grid {}×{} exceeds the {MAX_CELLS}-cell limit",
                self.width, self.height
            )));
        }
        Ok(())
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Whether the grid has no cells (never true for a validated geometry).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row-major index of cell (i, j); callers ensure it is inside.
    #[inline]
    pub fn index(&self, i: u32, j: u32) -> usize {
        j as usize * self.width as usize + i as usize
    }

    /// (i, j) of a row-major index.
    #[inline]
    pub fn cell_of(&self, index: usize) -> (u32, u32) {
        let w = self.width as usize;
        ((index % w) as u32, (index / w) as u32)
    }

    /// The smallest box (i0, j0, i1, j1), inclusive, holding every cell of
    /// `cells` (row-major indices); `None` when there is none.
    pub fn bounding_box(
        &self,
        cells: impl IntoIterator<Item = u32>,
    ) -> Option<(u32, u32, u32, u32)> {
        cells.into_iter().fold(None, |bb, c| {
            let (i, j) = self.cell_of(c as usize);
            Some(match bb {
                None => (i, j, i, j),
                Some((i0, j0, i1, j1)) => (i0.min(i), j0.min(j), i1.max(i), j1.max(j)),
            })
        })
    }

    /// Whether signed cell coordinates are inside the grid.
    #[inline]
    pub fn contains(&self, i: i64, j: i64) -> bool {
        i >= 0 && j >= 0 && i < i64::from(self.width) && j < i64::from(self.height)
    }

    /// Centre of cell (i, j) in map coordinates, m.
    pub fn cell_center(&self, i: u32, j: u32) -> (f64, f64) {
        let r = f64::from(self.resolution_m);
        (
            self.origin_x_m + (f64::from(i) + 0.5) * r,
            self.origin_y_m + (f64::from(j) + 0.5) * r,
        )
    }

    /// The cell containing a map point, or `None` outside the grid.
    pub fn cell_at(&self, x_m: f64, y_m: f64) -> Option<(u32, u32)> {
        // The extent is half-open, [origin, origin + width·res): a point on the far
        // edge is outside. Compare in f32, the precision of the resolution, so that
        // e.g. x = 40 on a 200-cell 0.2 m grid is outside even though the f32
        // resolution widened to f64 (0.2000000030) would put it in the last cell.
        let (dx, dy) = (
            (x_m - self.origin_x_m) as f32,
            (y_m - self.origin_y_m) as f32,
        );
        if !(dx < self.width as f32 * self.resolution_m
            && dy < self.height as f32 * self.resolution_m)
        {
            return None;
        }
        let r = f64::from(self.resolution_m);
        let i = ((x_m - self.origin_x_m) / r).floor();
        let j = ((y_m - self.origin_y_m) / r).floor();
        if !(i.is_finite() && j.is_finite()) {
            return None;
        }
        let (i, j) = (i as i64, j as i64);
        self.contains(i, j).then_some((i as u32, j as u32))
    }

    /// Extent of the grid, m: (width·res, height·res).
    pub fn extent_m(&self) -> (f64, f64) {
        let r = f64::from(self.resolution_m);
        (f64::from(self.width) * r, f64::from(self.height) * r)
    }

    /// A short human description, used in error messages.
    pub fn describe(&self) -> String {
        format!(
            "{}×{} @ {} m, origin ({}, {})",
            self.width, self.height, self.resolution_m, self.origin_x_m, self.origin_y_m
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extent_is_half_open() {
        // 200 × 120 cells at 0.2 m: [0, 40) × [0, 24). The f32 resolution widened
        // to f64 is 0.2000000030, which would put x = 40 into the last column.
        let g = GridGeometry::new(0.0, 0.0, 0.2, 200, 120).unwrap();
        assert_eq!(g.cell_at(40.0, 10.0), None);
        assert_eq!(g.cell_at(10.0, 24.0), None);
        assert_eq!(g.cell_at(39.99, 23.99), Some((199, 119)));
        assert_eq!(g.cell_at(0.0, 0.0), Some((0, 0)));
        assert_eq!(g.cell_at(-0.001, 0.0), None);
        assert!(GridGeometry::new(1e300, 0.0, 0.2, 10, 10).is_err());
    }

    #[test]
    fn centres_and_indices() {
        let g = GridGeometry::new(-1.0, 2.0, 0.2, 10, 5).unwrap();
        assert_eq!(g.index(3, 2), 23);
        assert_eq!(g.cell_of(23), (3, 2));
        let (x, y) = g.cell_center(0, 0);
        assert!((x + 0.9).abs() < 1e-6 && (y - 2.1).abs() < 1e-6);
        assert_eq!(g.cell_at(x, y), Some((0, 0)));
        assert_eq!(g.cell_at(-1.01, 2.1), None);
        assert!(GridGeometry::new(0.0, 0.0, 0.0, 1, 1).is_err());
        assert!(GridGeometry::new(0.0, 0.0, 0.2, 0, 1).is_err());
        assert!(GridGeometry::new(f64::NAN, 0.0, 0.2, 1, 1).is_err());
        // Hostile resolutions and sizes (they would stall or exhaust costd).
        assert!(GridGeometry::new(0.0, 0.0, 1e-5, 1, 1).is_err());
        assert!(GridGeometry::new(0.0, 0.0, 11.0, 1, 1).is_err());
        assert!(GridGeometry::new(0.0, 0.0, 0.2, 8192, 8192).is_err());
        assert!(GridGeometry::new(0.0, 0.0, 0.01, 2048, 2048).is_ok());
    }

    #[test]
    fn stencil_snaps_to_centres() {
        let s = BilinearStencil::from_offset(0.96, -0.6, 0.2);
        assert_eq!((s.di, s.dj), (4, -3));
        assert!((s.tx - 0.8).abs() < 1e-6 && s.ty == 0.0);
        let s = BilinearStencil::from_offset(0.4, 0.0, 0.2);
        assert_eq!((s.di, s.tx), (2, 0.0));
    }
}
