//! LAS 1.2–1.4 and LAZ survey files → fusion (docs/design.md §12).
//!
//! [`read`] is the I/O module (the `las` crate with LAZ support): it reads the
//! header, determines the CRS length units ([`units`], from the WKT or GeoTIFF
//! VLRs, or `--units`), derives the grid from the header bounds in metres, maps
//! each point's ASPRS class through the [`classes`] table and feeds the points to
//! [`crate::fusion::Fusion`] in bounded batches. [`units`] and [`classes`] are pure.

pub mod classes;
pub mod read;
pub mod units;

pub use classes::{ClassTable, ClassTableError, ClassUse, DEFAULT_CLASSES_TOML};
pub use read::{fuse_las, inspect_las, LasError, LasHeaderInfo, LasOptions, LasSummary};
pub use units::{CrsUnits, LengthUnit, UnitsFound};
