//! Gridded elevation models (DEMs) → a map (docs/design.md §12.1).
//!
//! [`ascii`] (ESRI ASCII grids) and [`geotiff`] (GeoTIFF, the `tiff` crate) parse
//! from readers into a [`DemGrid`]; [`file`] is the only file I/O (format by
//! signature, a `.prj` beside a grid that states no CRS); [`project`] is the UTM
//! projection of geographic grids; [`build`] resamples a grid onto a
//! `terrain::TerrainMap` and its one `NEW_MAP` increment. All but [`file`] are
//! pure.

pub mod ascii;
pub mod build;
pub mod file;
pub mod geotiff;
pub mod grid;
pub mod project;

pub use build::{build_map, DemInfo, DemMap, DemOptions, DemUnits, DEM_MAP_ID};
pub use file::{read_dem, DemFileError};
pub use grid::{DemCrs, DemGrid, MAX_POSTS};

/// Largest height magnitude accepted, in the file's unit (beyond it a value is an
/// undeclared NODATA or corrupt).
pub const MAX_HEIGHT: f64 = 1.0e5;

/// Why a DEM could not be used (the caller adds the file, [`DemFileError`]).
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// The ESRI ASCII grid is malformed.
    #[error("ESRI ASCII grid: {0}")]
    Ascii(String),
    /// The GeoTIFF is malformed or unsupported (the `tiff` crate's message).
    #[error("GeoTIFF: {0}")]
    Tiff(String),
    /// The CRS is missing, unsupported or contradicts the coordinates.
    #[error("{0}")]
    Crs(String),
    /// The map grid cannot be made (resolution, crop, cell limit).
    #[error("{0}")]
    Grid(String),
    /// Reading failed.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
}
