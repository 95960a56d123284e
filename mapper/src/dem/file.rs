//! Reading a DEM file: the only file I/O of [`crate::dem`]. GeoTIFF by its magic
//! bytes, otherwise an ESRI ASCII grid; for a grid that states no CRS, a `.prj`
//! (ESRI/OGC WKT) beside it gives it one. Every error names the file.

use super::ascii::parse_ascii_grid;
use super::geotiff::parse_geotiff;
use super::grid::{DemCrs, DemGrid};
use super::DemError;
use crate::survey::units::{units_from_wkt, LengthUnit, UnitsFound};
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

/// Largest `.prj` read, bytes.
const MAX_PRJ_BYTES: u64 = 64 * 1024;

/// Why a DEM file could not be used. The message names the file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", file.display())]
pub struct DemFileError {
    /// The file.
    pub file: PathBuf,
    /// What went wrong.
    pub kind: DemError,
}

fn err(file: &Path, kind: DemError) -> DemFileError {
    DemFileError {
        file: file.to_path_buf(),
        kind,
    }
}

/// Reads and parses `path` (and its `.prj`, if the grid states no CRS).
pub fn read_dem(path: &Path) -> Result<DemGrid, DemFileError> {
    let meta = std::fs::metadata(path).map_err(|e| err(path, DemError::Io(e)))?;
    if !meta.is_file() {
        return Err(err(path, DemError::Grid("not a regular file".into())));
    }
    let mut f = std::fs::File::open(path).map_err(|e| err(path, DemError::Io(e)))?;
    let mut magic = [0u8; 4];
    let n = f.read(&mut magic).map_err(|e| err(path, DemError::Io(e)))?;
    let f = std::fs::File::open(path).map_err(|e| err(path, DemError::Io(e)))?;
    let tiff = n == 4 && matches!(&magic, b"II*\0" | b"MM\0*" | b"II+\0" | b"MM\0+");
    let mut grid = if tiff {
        parse_geotiff(BufReader::new(f))
    } else {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        if matches!(ext.as_deref(), Some("tif" | "tiff")) {
            return Err(err(
                path,
                DemError::Tiff("not a TIFF file (no TIFF signature)".into()),
            ));
        }
        parse_ascii_grid(BufReader::new(f))
    }
    .map_err(|e| err(path, e))?;
    if grid.crs == DemCrs::Unstated {
        let prj = path.with_extension("prj");
        if let Some(crs) = read_prj(&prj)? {
            grid.crs = crs;
        }
    }
    Ok(grid)
}

/// The CRS of a `.prj` file, if there is one.
fn read_prj(prj: &Path) -> Result<Option<DemCrs>, DemFileError> {
    let Ok(meta) = std::fs::metadata(prj) else {
        return Ok(None);
    };
    if !meta.is_file() || meta.len() > MAX_PRJ_BYTES {
        return Err(err(
            prj,
            DemError::Crs(format!(
                "not a regular file of at most {MAX_PRJ_BYTES} bytes"
            )),
        ));
    }
    let bytes = std::fs::read(prj).map_err(|e| err(prj, DemError::Io(e)))?;
    match units_from_wkt(&String::from_utf8_lossy(&bytes)) {
        UnitsFound::Units(units) => Ok(Some(DemCrs::Projected {
            units,
            source: format!("{} WKT", prj.display()),
        })),
        UnitsFound::Geographic => Ok(Some(DemCrs::Geographic {
            name: format!("{} WKT", prj.display()),
            vertical: LengthUnit::metre(),
        })),
        UnitsFound::Undetermined(why) => Err(err(
            prj,
            DemError::Crs(format!("the CRS's units cannot be determined: {why}")),
        )),
    }
}
