//! The eight-heading query field: one [`CellCost`] per map cell, in the IPC layout.
//!
//! Its storage only: costd computes it (`costd::Compiler`), plannerd reads it. It is
//! here, in the terrain model, because it is a per-cell layer over a
//! [`GridGeometry`] indexed by [`Heading`], and both the computing and the reading
//! side depend on this crate (the contract, `ipc-types`, is below the grid model).

use crate::{GridGeometry, Heading};
use ipc_types::{CellCost, HeadingCost};

/// A rectangle of cells, `i0..i0+w` × `j0..j0+h`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CellRect {
    /// First column.
    pub i0: u32,
    /// First row.
    pub j0: u32,
    /// Columns.
    pub w: u32,
    /// Rows.
    pub h: u32,
}

impl CellRect {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.w as usize * self.h as usize
    }
    /// Whether the rectangle has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Whether cell (i, j) lies inside.
    pub fn contains(&self, i: u32, j: u32) -> bool {
        i >= self.i0 && j >= self.j0 && i - self.i0 < self.w && j - self.j0 < self.h
    }
}

/// The query field of a map: `cells[j·width + i].headings[h]`.
#[derive(Debug, Clone, PartialEq)]
pub struct QueryField {
    geometry: GridGeometry,
    cells: Vec<CellCost>,
}

impl QueryField {
    /// A field over `geometry` with every pair at its default (all zero).
    pub fn new(geometry: GridGeometry) -> Self {
        Self {
            cells: vec![CellCost::default(); geometry.len()],
            geometry,
        }
    }

    /// A field from existing cells; `None` if the count does not match the geometry.
    pub fn from_cells(geometry: GridGeometry, cells: Vec<CellCost>) -> Option<Self> {
        (cells.len() == geometry.len()).then_some(Self { geometry, cells })
    }

    /// Grid geometry.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// All cells, row-major.
    pub fn cells(&self) -> &[CellCost] {
        &self.cells
    }

    /// All cells, mutable (for the compiler and for applying received updates).
    pub fn cells_mut(&mut self) -> &mut [CellCost] {
        &mut self.cells
    }

    /// The query result of (cell index, heading).
    #[inline]
    pub fn get(&self, cell: usize, h: Heading) -> &HeadingCost {
        &self.cells[cell].headings[h.index()]
    }

    /// K of (cell index, heading), `None` when inadmissible.
    #[inline]
    pub fn k(&self, cell: usize, h: Heading) -> Option<f32> {
        let q = self.get(cell, h);
        q.admissible().then_some(q.k)
    }

    /// Whether two fields are bit-identical (same reasons, flags and f32 bits).
    pub fn bit_equal(&self, other: &QueryField) -> bool {
        self.geometry == other.geometry
            && self.cells.len() == other.cells.len()
            && self
                .cells
                .iter()
                .zip(&other.cells)
                .all(|(a, b)| a.bit_eq(b))
    }
}
