//! Reading a LAS/LAZ file into fusion: the only file I/O of [`crate::survey`].
//! Every error names the file.

use super::classes::{ClassTable, ClassUse};
use super::units::{units_from_geokeys, units_from_wkt, CrsUnits, LengthUnit, UnitsFound};
use crate::fusion::{Fusion, FusionError, FusionParams, Point};
use std::path::{Path, PathBuf};
use terrain::grid::GridGeometry;

/// How a LAS file is turned into a map.
#[derive(Debug, Clone)]
pub struct LasOptions {
    /// Grid resolution, m. Default 0.2 (the paper's cells).
    pub resolution_m: f32,
    /// Units to use instead of the file's CRS units (`--units`); required when the
    /// file's units cannot be determined.
    pub units: Option<LengthUnit>,
    /// Fusion parameters.
    pub fusion: FusionParams,
    /// Points per fusion batch (bounds the memory of a read). Default 1 Mi.
    pub batch_points: usize,
    /// Map ID of the produced map.
    pub map_id: u64,
}

impl Default for LasOptions {
    fn default() -> Self {
        Self {
            resolution_m: 0.2,
            units: None,
            fusion: FusionParams::default(),
            batch_points: 1 << 20,
            map_id: 0x5643_5450_4c41_5300, // "VCTPLAS\0"
        }
    }
}

/// Why a LAS file could not be used. The message names the file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", file.display())]
pub struct LasError {
    /// The input file.
    pub file: PathBuf,
    /// What went wrong.
    pub kind: LasErrorKind,
}

/// What went wrong with a LAS file.
#[derive(Debug, thiserror::Error)]
pub enum LasErrorKind {
    /// The header or VLRs could not be read, or the point format is unsupported
    /// (the `las` crate's message).
    #[error("not a readable LAS/LAZ file: {0}")]
    Open(las::Error),
    /// Reading point records failed.
    #[error("reading point {index} of {declared} failed: {cause}")]
    Read {
        /// 0-based index of the first point of the failed batch.
        index: u64,
        /// Points the header declares.
        declared: u64,
        /// The `las` crate's message.
        cause: las::Error,
    },
    /// The file ends before the header's point count.
    #[error(
        "truncated: the header declares {declared} points but the file ends within points {read}..{upto}"
    )]
    Truncated {
        /// Points the header declares.
        declared: u64,
        /// Points read completely before the end.
        read: u64,
        /// End of the batch the file ended in (exclusive).
        upto: u64,
    },
    /// The CRS units cannot be determined and `--units` was not given.
    #[error("the length units cannot be determined ({0}); pass --units m|ft|us-ft")]
    UnknownUnits(String),
    /// The CRS is geographic (degrees).
    #[error(
        "the CRS is geographic (degrees), not a projected metric frame; reproject the file first"
    )]
    Geographic,
    /// A scale factor or offset is not usable.
    #[error("header {axis} scale {scale} / offset {offset} is not finite and non-zero")]
    Transform {
        /// x, y or z.
        axis: &'static str,
        /// Scale factor.
        scale: f64,
        /// Offset.
        offset: f64,
    },
    /// The header bounds do not describe a map.
    #[error("header bounds {0}")]
    Bounds(String),
    /// The grid or fusion refused the set-up.
    #[error("{0}")]
    Fusion(FusionError),
}

/// What the header says, with the units in force.
#[derive(Debug, Clone, PartialEq)]
pub struct LasHeaderInfo {
    /// LAS version, e.g. "1.4".
    pub version: String,
    /// Point data format number.
    pub point_format: u8,
    /// LAZ-compressed.
    pub compressed: bool,
    /// Points declared.
    pub points_declared: u64,
    /// Units in force.
    pub units: CrsUnits,
    /// Where the units come from (`WKT`, `GeoTIFF keys`, `--units`).
    pub units_source: String,
    /// What the file itself says about units, if `--units` overrode it.
    pub file_units_note: Option<String>,
    /// Header bounds in metres: (min x, min y, min z, max x, max y, max z).
    pub bounds_m: [f64; 6],
}

/// Counts of a read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LasSummary {
    /// Points read from the file.
    pub points_read: u64,
    /// Points fused into cells.
    pub points_used: u64,
    /// Points dropped by their class (`use = "drop"`).
    pub dropped_class: u64,
    /// Withheld points (dropped).
    pub dropped_withheld: u64,
    /// Points outside the grid, i.e. outside the header bounds (dropped).
    pub dropped_outside: u64,
    /// Points with non-finite or out-of-range coordinates (dropped).
    pub dropped_invalid: u64,
    /// Points per classification code (code, count), ascending by code.
    pub per_class: Vec<(u8, u64)>,
}

fn err(file: &Path, kind: LasErrorKind) -> LasError {
    LasError {
        file: file.to_path_buf(),
        kind,
    }
}

fn geokeys_of(header: &las::Header) -> Option<Vec<(u16, u16)>> {
    let crs = header.get_geotiff_crs().ok().flatten()?;
    Some(
        crs.entries
            .iter()
            .filter_map(|e| match e.data {
                las::crs::GeoTiffData::U16(v) => Some((e.id, v)),
                _ => None,
            })
            .collect(),
    )
}

/// The units a header's CRS records give: WKT first (authoritative in LAS 1.4),
/// then GeoTIFF keys. `Err` carries why they are undetermined.
fn file_units(header: &las::Header) -> Result<(CrsUnits, String), LasErrorKind> {
    let mut why = Vec::new();
    if let Some(bytes) = header.get_wkt_crs_bytes() {
        match units_from_wkt(&String::from_utf8_lossy(bytes)) {
            UnitsFound::Units(u) => return Ok((u, "WKT".into())),
            UnitsFound::Geographic => return Err(LasErrorKind::Geographic),
            UnitsFound::Undetermined(w) => why.push(format!("WKT: {w}")),
        }
    }
    if let Some(keys) = geokeys_of(header) {
        match units_from_geokeys(&keys) {
            UnitsFound::Units(u) => return Ok((u, "GeoTIFF keys".into())),
            UnitsFound::Geographic => return Err(LasErrorKind::Geographic),
            UnitsFound::Undetermined(w) => why.push(format!("GeoTIFF: {w}")),
        }
    }
    if why.is_empty() {
        why.push("the file has no CRS VLR".into());
    }
    Err(LasErrorKind::UnknownUnits(why.join("; ")))
}

fn open(path: &Path) -> Result<las::Reader, LasError> {
    las::Reader::from_path(path).map_err(|e| err(path, LasErrorKind::Open(e)))
}

/// Reads the header of `path` and settles the units (`units` overrides the file's).
pub fn inspect_las(path: &Path, units: Option<&LengthUnit>) -> Result<LasHeaderInfo, LasError> {
    let reader = open(path)?;
    header_info(path, reader.header(), units)
}

fn header_info(
    path: &Path,
    h: &las::Header,
    units: Option<&LengthUnit>,
) -> Result<LasHeaderInfo, LasError> {
    let t = h.transforms();
    for (axis, tr) in [("x", t.x), ("y", t.y), ("z", t.z)] {
        if !(tr.scale.is_finite() && tr.offset.is_finite() && tr.scale != 0.0) {
            return Err(err(
                path,
                LasErrorKind::Transform {
                    axis,
                    scale: tr.scale,
                    offset: tr.offset,
                },
            ));
        }
    }
    let found = file_units(h);
    let (units, source, note) = match (units, found) {
        (Some(u), Ok((f, src))) => {
            let note = (!(f.horizontal.same_length(u) && f.vertical.same_length(u))).then(|| {
                format!(
                    "the file's {src} says horizontal {}, vertical {}",
                    f.horizontal, f.vertical
                )
            });
            (flag_units(u), "--units".to_string(), note)
        }
        (Some(u), Err(e)) => (flag_units(u), "--units".to_string(), Some(e.to_string())),
        (None, Ok((f, src))) => (f, src, None),
        (None, Err(e)) => return Err(err(path, e)),
    };
    let b = h.bounds();
    let (hs, vs) = (units.horizontal.metres, units.vertical.metres);
    let bounds_m = [
        b.min.x * hs,
        b.min.y * hs,
        b.min.z * vs,
        b.max.x * hs,
        b.max.y * hs,
        b.max.z * vs,
    ];
    if bounds_m.iter().any(|v| !v.is_finite()) || (0..3).any(|k| bounds_m[k] > bounds_m[k + 3]) {
        return Err(err(
            path,
            LasErrorKind::Bounds(format!(
                "min ({}, {}, {}) max ({}, {}, {}) are not finite and ordered",
                b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z
            )),
        ));
    }
    let v = h.version();
    Ok(LasHeaderInfo {
        version: format!("{}.{}", v.major, v.minor),
        point_format: h.point_format().to_u8().unwrap_or(u8::MAX),
        compressed: h.point_format().is_compressed,
        points_declared: h.number_of_points(),
        units,
        units_source: source,
        file_units_note: note,
        bounds_m,
    })
}

fn flag_units(u: &LengthUnit) -> CrsUnits {
    CrsUnits {
        horizontal: u.clone(),
        vertical: u.clone(),
        vertical_declared: true,
    }
}

/// The grid covering header bounds (metres) at `resolution_m`: origin on a multiple
/// of the resolution at or below the minimum, the maximum inside.
pub fn grid_for_bounds(bounds_m: &[f64; 6], resolution_m: f32) -> Result<GridGeometry, String> {
    // The decimal resolution (0.2, not the f32's 0.2000000030), so the origin is a
    // round multiple of it.
    let r = (f64::from(resolution_m) * 1e6).round() / 1e6;
    if !(r.is_finite() && r > 0.0) {
        return Err(format!("resolution {resolution_m} m is not positive"));
    }
    let ox = (bounds_m[0] / r).floor() * r;
    let oy = (bounds_m[1] / r).floor() * r;
    let (ox, oy) = ((ox * 1e6).round() / 1e6, (oy * 1e6).round() / 1e6);
    let cells = |span: f64| ((span / r).floor() + 1.0).max(1.0);
    let (w, h) = (cells(bounds_m[3] - ox), cells(bounds_m[4] - oy));
    let limit = terrain::grid::MAX_CELLS as f64;
    if w * h > limit {
        return Err(format!(
            "the bounds {:.1} × {:.1} m need {w} × {h} cells at {resolution_m} m, more than the \
             {limit}-cell limit (use a coarser --resolution)",
            bounds_m[3] - bounds_m[0],
            bounds_m[4] - bounds_m[1]
        ));
    }
    GridGeometry::new(ox, oy, resolution_m, w as u32, h as u32).map_err(|e| e.to_string())
}

/// Reads `path` into a fusion over the grid of its header bounds. `progress` is
/// called with (points read, points declared) after each batch.
pub fn fuse_las(
    path: &Path,
    options: &LasOptions,
    classes: &ClassTable,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(Fusion, LasHeaderInfo, LasSummary), LasError> {
    let _span = tracing::info_span!("fuse_las", file = %path.display()).entered();
    let mut reader = open(path)?;
    let info = header_info(path, reader.header(), options.units.as_ref())?;
    let geometry = grid_for_bounds(&info.bounds_m, options.resolution_m)
        .map_err(|e| err(path, LasErrorKind::Bounds(e)))?;
    let mut fusion = Fusion::new(geometry, options.map_id, options.fusion)
        .map_err(|e| err(path, LasErrorKind::Fusion(e)))?;
    let declared = info.points_declared;
    let (hs, vs) = (info.units.horizontal.metres, info.units.vertical.metres);
    let mut summary = LasSummary::default();
    let mut per_class = [0u64; 256];
    let mut data = las::PointDataBuilder::new()
        .for_header(reader.header())
        .build();
    let mut batch: Vec<Point> = Vec::new();
    let batch_points = options.batch_points.max(1) as u64;
    while summary.points_read < declared {
        let want = batch_points.min(declared - summary.points_read);
        let n = match reader.fill_points(want, &mut data) {
            Ok(n) => n,
            Err(las::Error::Io(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                return Err(err(
                    path,
                    LasErrorKind::Truncated {
                        declared,
                        read: summary.points_read,
                        upto: summary.points_read + want,
                    },
                ))
            }
            Err(cause) => {
                return Err(err(
                    path,
                    LasErrorKind::Read {
                        index: summary.points_read,
                        declared,
                        cause,
                    },
                ))
            }
        };
        if n == 0 {
            return Err(err(
                path,
                LasErrorKind::Truncated {
                    declared,
                    read: summary.points_read,
                    upto: summary.points_read + want,
                },
            ));
        }
        batch.clear();
        for (k, p) in data.points().enumerate() {
            let p = p.map_err(|cause| {
                err(
                    path,
                    LasErrorKind::Read {
                        index: summary.points_read + k as u64,
                        declared,
                        cause,
                    },
                )
            })?;
            let code = u8::from(p.classification);
            per_class[usize::from(code)] += 1;
            if p.is_withheld {
                summary.dropped_withheld += 1;
                continue;
            }
            match classes.use_of(code) {
                ClassUse::Drop => summary.dropped_class += 1,
                ClassUse::Label(label) => {
                    batch.push(Point::labelled(p.x * hs, p.y * hs, p.z * vs, label));
                }
            }
        }
        summary.points_read += n;
        let out = fusion
            .add_batch(&batch, 0)
            .map_err(|e| err(path, LasErrorKind::Fusion(e)))?;
        summary.points_used += out.stats.used as u64;
        summary.dropped_outside += out.stats.outside as u64;
        summary.dropped_invalid += out.stats.invalid as u64;
        progress(summary.points_read, declared);
    }
    summary.per_class = per_class
        .iter()
        .enumerate()
        .filter(|(_, &c)| c > 0)
        .map(|(k, &c)| (k as u8, c))
        .collect();
    Ok((fusion, info, summary))
}
