//! LAS 1.2–1.4 and LAZ survey files → fusion (docs/design.md §12).
//!
//! [`read`] is the I/O module (the `las` crate with LAZ support): it reads the
//! header, determines the CRS length units ([`units`], from the WKT or GeoTIFF
//! VLRs, or `--units`), checks them against the coordinates ([`checks`]), streams
//! the kept points twice ([`read::stream_points`]: once for their extent and the
//! height-normalisation check, once into [`crate::fusion::Fusion`]), mapping each
//! point's ASPRS class through the [`classes`] table. [`units`], [`checks`] and
//! [`classes`] are pure.

pub mod checks;
pub mod classes;
mod laz_layers;
mod precheck;
pub mod read;
pub mod units;

pub use classes::{ClassTable, ClassTableError, ClassUse, DEFAULT_CLASSES_TOML};
pub use read::{
    auto_fill_edge_m, auto_resolution_m, fuse_las, inspect_las, stream_points, Keep, LasError,
    LasHeaderInfo, LasOptions, LasSummary, PassCounts,
};
pub use units::{CrsUnits, LengthUnit, UnitsFound};
