//! [`FieldStore`]: a field a mirror can be built from whole fields and rectangles of
//! costd's cells ([`crate::daemon::FieldMirror`]).

use super::compact::CompactField;
use super::view::{AttitudeLimits, CostView};
use ipc_types::CellCost;
use terrain::GridGeometry;
use terrain::QueryField;

/// A rectangle of a cost update: `w` cells wide from column `i0`, row `j0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RectWrite {
    /// First column.
    pub i0: u32,
    /// First row.
    pub j0: u32,
    /// Width in cells (≥ 1).
    pub w: u32,
}

/// A store of a query field that a mirror keeps equal to costd's.
pub trait FieldStore: CostView + Sized {
    /// What building the store needs besides the cells (e.g. attitude limits).
    type Config: Clone + std::fmt::Debug;

    /// The store of a whole field (`cells` row-major); `None` when the lengths
    /// disagree.
    fn from_full(
        geometry: GridGeometry,
        cells: Vec<CellCost>,
        config: &Self::Config,
    ) -> Option<Self>;

    /// The store of a whole field borrowed from a received sample.
    fn from_full_slice(
        geometry: GridGeometry,
        cells: &[CellCost],
        config: &Self::Config,
    ) -> Option<Self>;

    /// Writes a validated rectangle of cells and appends the indices of the cells
    /// whose stored values changed (in rectangle order).
    fn write_rect(&mut self, rect: RectWrite, cells: &[CellCost], changed: &mut Vec<u32>);
}

/// Cell index of the `k`-th cell of a rectangle in a grid `width` wide.
#[inline]
fn rect_index(rect: RectWrite, width: usize, k: usize) -> usize {
    let rw = rect.w.max(1) as usize;
    (rect.j0 as usize + k / rw) * width + rect.i0 as usize + k % rw
}

impl FieldStore for QueryField {
    type Config = ();

    fn from_full(geometry: GridGeometry, cells: Vec<CellCost>, _: &()) -> Option<Self> {
        QueryField::from_cells(geometry, cells)
    }

    fn from_full_slice(geometry: GridGeometry, cells: &[CellCost], _: &()) -> Option<Self> {
        QueryField::from_cells(geometry, cells.to_vec())
    }

    fn write_rect(&mut self, rect: RectWrite, cells: &[CellCost], changed: &mut Vec<u32>) {
        let width = self.geometry().width as usize;
        let dst = self.cells_mut();
        for (k, c) in cells.iter().enumerate() {
            let idx = rect_index(rect, width, k);
            if let Some(slot) = dst.get_mut(idx) {
                if !slot.bit_eq(c) {
                    *slot = *c;
                    changed.push(idx as u32);
                }
            }
        }
    }
}

impl FieldStore for CompactField {
    type Config = AttitudeLimits;

    fn from_full(
        geometry: GridGeometry,
        cells: Vec<CellCost>,
        limits: &AttitudeLimits,
    ) -> Option<Self> {
        CompactField::from_cells(geometry, &cells, *limits)
    }

    fn from_full_slice(
        geometry: GridGeometry,
        cells: &[CellCost],
        limits: &AttitudeLimits,
    ) -> Option<Self> {
        CompactField::from_cells(geometry, cells, *limits)
    }

    fn write_rect(&mut self, rect: RectWrite, cells: &[CellCost], changed: &mut Vec<u32>) {
        let width = self.geometry().width as usize;
        for (k, c) in cells.iter().enumerate() {
            let idx = rect_index(rect, width, k);
            if self.set(idx, c) {
                changed.push(idx as u32);
            }
        }
    }
}
