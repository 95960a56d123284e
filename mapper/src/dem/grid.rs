//! A parsed elevation grid: posts, their georeference and the CRS the file states.

use crate::survey::units::{CrsUnits, LengthUnit};

/// Most posts a DEM may have (64 MiB of f32 heights): checked from the header
/// before anything is allocated.
pub const MAX_POSTS: u64 = 16 * 1024 * 1024;

/// What a DEM file says about its coordinate reference system.
#[derive(Debug, Clone, PartialEq)]
pub enum DemCrs {
    /// Projected: x, y in `units.horizontal`, z in `units.vertical`.
    Projected {
        /// Length units.
        units: CrsUnits,
        /// Where they come from (e.g. `GeoTIFF keys: EPSG 32613`, `.prj WKT`).
        source: String,
    },
    /// Geographic: x = longitude, y = latitude in degrees; z in `vertical`.
    Geographic {
        /// The geographic CRS as stated (e.g. `EPSG 4326`).
        name: String,
        /// Unit of z (metre unless the file says otherwise).
        vertical: LengthUnit,
    },
    /// The file states no CRS (an ESRI ASCII grid without a `.prj`).
    Unstated,
}

/// A grid of height posts, north-up: post (c, r) — column c eastwards, row r
/// southwards from the northern row — sits at
/// (`x_first` + c·`dx`, `y_first` − r·`dy`) in the file's coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct DemGrid {
    /// Columns.
    pub ncols: u32,
    /// Rows.
    pub nrows: u32,
    /// x (easting or longitude) of the north-western post's centre.
    pub x_first: f64,
    /// y (northing or latitude) of the north-western post's centre.
    pub y_first: f64,
    /// Post spacing along x, > 0.
    pub dx: f64,
    /// Post spacing along y, > 0 (rows run south).
    pub dy: f64,
    /// Heights, row-major from the northern row, in the file's vertical unit;
    /// NaN where the file has NODATA.
    pub z: Vec<f32>,
    /// The NODATA value the file declares, if any.
    pub nodata: Option<f64>,
    /// The CRS as the file states it.
    pub crs: DemCrs,
    /// The file format (`ESRI ASCII grid`, `GeoTIFF int16, tiled`, …).
    pub format: String,
}

impl DemGrid {
    /// Height of post (c, r) (NaN if NODATA or outside).
    pub fn post(&self, c: u32, r: u32) -> f32 {
        if c >= self.ncols || r >= self.nrows {
            return f32::NAN;
        }
        self.z[r as usize * self.ncols as usize + c as usize]
    }

    /// Posts holding NODATA.
    pub fn nodata_posts(&self) -> usize {
        self.z.iter().filter(|v| v.is_nan()).count()
    }

    /// The area the posts stand for, in file coordinates: (x min, y min, x max, y
    /// max) of the cells centred on the posts.
    pub fn area_bounds(&self) -> [f64; 4] {
        let (w, h) = (f64::from(self.ncols), f64::from(self.nrows));
        [
            self.x_first - 0.5 * self.dx,
            self.y_first - (h - 0.5) * self.dy,
            self.x_first + (w - 0.5) * self.dx,
            self.y_first + 0.5 * self.dy,
        ]
    }
}

/// Checks the size stated by a header before anything is allocated.
pub(crate) fn check_size(ncols: u64, nrows: u64) -> Result<(), String> {
    if ncols == 0 || nrows == 0 {
        return Err(format!("the grid is empty ({ncols} × {nrows} posts)"));
    }
    if ncols.saturating_mul(nrows) > MAX_POSTS {
        return Err(format!(
            "{ncols} × {nrows} posts is more than the {MAX_POSTS}-post limit"
        ));
    }
    Ok(())
}

/// Checks a georeference: finite, positive spacing.
pub(crate) fn check_georef(x: f64, y: f64, dx: f64, dy: f64) -> Result<(), String> {
    if !(x.is_finite() && y.is_finite()) {
        return Err(format!("the corner ({x}, {y}) is not finite"));
    }
    if !(dx.is_finite() && dy.is_finite() && dx > 0.0 && dy > 0.0) {
        return Err(format!(
            "the post spacing {dx} × {dy} is not finite and positive"
        ));
    }
    Ok(())
}
