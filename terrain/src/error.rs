//! Typed errors of the map model.

/// Why a map operation was refused. Every variant names what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// Grid geometry that cannot describe a map.
    #[error("invalid grid geometry: {0}")]
    InvalidGeometry(String),
    /// An increment's geometry differs from the map it is applied to.
    #[error("increment geometry {found} does not match the map's {expected}")]
    GeometryMismatch {
        /// The map's geometry.
        expected: String,
        /// The increment's geometry.
        found: String,
    },
    /// An increment patch reaches outside the grid.
    #[error("patch at ({i0},{j0}) of {w}×{h} cells lies outside the {width}×{height} grid")]
    PatchOutsideGrid {
        /// Patch first column.
        i0: u32,
        /// Patch first row.
        j0: u32,
        /// Patch width.
        w: u32,
        /// Patch height.
        h: u32,
        /// Grid width.
        width: u32,
        /// Grid height.
        height: u32,
    },
    /// The payload carries a different number of cells than the patch needs.
    #[error("patch needs {need} cells, payload has {found}")]
    CellCount {
        /// Cells needed.
        need: usize,
        /// Cells present.
        found: usize,
    },
    /// A cell value is invalid (NaN/inf where a finite value is required,
    /// confidence outside [0, 1], unknown flag bits, …).
    #[error("cell ({i},{j}) field {field}: {problem}")]
    InvalidCell {
        /// Cell column.
        i: u32,
        /// Cell row.
        j: u32,
        /// The offending field.
        field: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// Unknown bits in the increment header flags.
    #[error("increment flags {0:#x} have bits undefined in protocol v1")]
    UnknownFlags(u32),
}
