//! Reading a LAS/LAZ file into fusion: the only file I/O of [`crate::survey`].
//! Every error names the file.
//!
//! A read is two passes over the points, each streamed in bounded batches by
//! [`stream_points`] (memory: one batch, whatever the file's size): the first
//! measures the kept points' own extent and their lowest returns (the grid, and
//! the height-normalisation check of [`super::checks`]), the second fuses them.

use super::checks::{self, LowStats};
use super::classes::{ClassTable, ClassUse};
use super::units::{units_from_geokeys, units_from_wkt, CrsUnits, LengthUnit, UnitsFound};
use crate::crop::Crop;
use crate::fusion::{Fusion, FusionError, FusionParams, Point};
use std::path::{Path, PathBuf};
use terrain::grid::GridGeometry;

/// How a LAS file is turned into a map.
#[derive(Debug, Clone)]
pub struct LasOptions {
    /// Grid resolution, m. Default 0.2 (the paper's cells).
    pub resolution_m: f32,
    /// Choose the resolution from the measured point density instead
    /// ([`auto_resolution_m`], `--resolution auto`).
    pub resolution_auto: bool,
    /// With the support-surface model: choose its longest TIN edge from the
    /// measured point density ([`auto_fill_edge_m`], `--fill-edge auto`) instead of
    /// `fusion.surface.max_edge_m`.
    pub fill_edge_auto: bool,
    /// Units to use instead of the file's CRS units (`--units`); required when the
    /// file's units cannot be determined or contradict its coordinates.
    pub units: Option<LengthUnit>,
    /// Only points inside this rectangle (map metres, after the unit
    /// conversion); the grid is the rectangle (`--crop`).
    pub crop: Option<Crop>,
    /// Map a tile whose z looks height-normalised (`--allow-normalised`).
    pub allow_normalised: bool,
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
            resolution_auto: false,
            fill_edge_auto: false,
            units: None,
            crop: None,
            allow_normalised: false,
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
    /// A header number the `las`/`laz` crates would trust is impossible (point
    /// records ending beyond 2⁶⁴ bytes, a LAZ chunk table larger than the file).
    #[error("not a readable LAS/LAZ file: {0}")]
    Header(String),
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
    /// The CRS is geographic (degrees) and the coordinates agree.
    #[error(
        "the CRS is geographic (degrees), not a projected metric frame; reproject the file first"
    )]
    Geographic,
    /// The CRS contradicts the coordinates (see [`checks`]).
    #[error("{0}")]
    CrsContradiction(String),
    /// z looks like height above ground (see [`checks::normalised`]).
    #[error("{0}")]
    Normalised(String),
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
    /// No point is left to map, or the kept points need too large a grid.
    #[error("{0}")]
    Extent(String),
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
    /// Points outside `--crop` (dropped).
    pub dropped_crop: u64,
    /// Points outside the grid (dropped; 0 unless the header and the points
    /// disagree between the passes).
    pub dropped_outside: u64,
    /// Points with non-finite or out-of-range coordinates (dropped).
    pub dropped_invalid: u64,
    /// Points per classification code (code, count), ascending by code.
    pub per_class: Vec<(u8, u64)>,
    /// The kept points' extent in metres (min x, min y, max x, max y), if any.
    pub extent_m: Option<[f64; 4]>,
    /// Remarks: a tile mapped with `--allow-normalised`, …
    pub notes: Vec<String>,
    /// Kept returns per m² over the 10 m blocks holding at least three of them.
    pub density_per_m2: Option<f64>,
    /// Returns above the body band (support-surface model): wires, canopy, bridges.
    pub overhead: u64,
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
    // Header numbers that las/laz trust (point extent, LAZ chunk table size).
    if let Ok(mut f) = std::fs::File::open(path) {
        let len = f.metadata().map_or(0, |m| m.len());
        super::precheck::check(&mut f, len).map_err(|e| err(path, LasErrorKind::Header(e)))?;
    }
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
    let b = h.bounds();
    let raw = [b.min.x, b.min.y, b.max.x, b.max.y];
    let found = file_units(h);
    let (units, source, note) = match (units, found) {
        (Some(u), Ok((f, src))) => {
            let mut note =
                (!(f.horizontal.same_length(u) && f.vertical.same_length(u))).then(|| {
                    format!(
                        "the file's {src} says horizontal {}, vertical {}",
                        f.horizontal, f.vertical
                    )
                });
            if let Some(c) = checks::projected_contradiction(&raw, &f.horizontal) {
                note = Some(c);
            }
            (flag_units(u), "--units".to_string(), note)
        }
        (Some(u), Err(LasErrorKind::Geographic)) => {
            let note = checks::geographic_contradiction(&raw).unwrap_or_else(|| {
                "the file's CRS is geographic (degrees); --units reads the numbers as lengths"
                    .into()
            });
            (flag_units(u), "--units".to_string(), Some(note))
        }
        (Some(u), Err(e)) => (flag_units(u), "--units".to_string(), Some(e.to_string())),
        (None, Ok((f, src))) => {
            if let Some(c) = checks::projected_contradiction(&raw, &f.horizontal) {
                return Err(err(path, LasErrorKind::CrsContradiction(c)));
            }
            (f, src, None)
        }
        (None, Err(LasErrorKind::Geographic)) => {
            return Err(err(
                path,
                match checks::geographic_contradiction(&raw) {
                    Some(c) => LasErrorKind::CrsContradiction(c),
                    None => LasErrorKind::Geographic,
                },
            ))
        }
        (None, Err(e)) => return Err(err(path, e)),
    };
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
    let r = decimal(resolution_m)?;
    let ox = (bounds_m[0] / r).floor() * r;
    let oy = (bounds_m[1] / r).floor() * r;
    let (ox, oy) = ((ox * 1e6).round() / 1e6, (oy * 1e6).round() / 1e6);
    let cells = |span: f64| ((span / r).floor() + 1.0).max(1.0);
    let (w, h) = (cells(bounds_m[3] - ox), cells(bounds_m[4] - oy));
    checked_grid(
        ox,
        oy,
        resolution_m,
        w,
        h,
        bounds_m[3] - bounds_m[0],
        bounds_m[4] - bounds_m[1],
    )
}

fn decimal(resolution_m: f32) -> Result<f64, String> {
    let r = (f64::from(resolution_m) * 1e6).round() / 1e6;
    if !(r.is_finite() && r > 0.0) {
        return Err(format!("resolution {resolution_m} m is not positive"));
    }
    Ok(r)
}

fn checked_grid(
    ox: f64,
    oy: f64,
    resolution_m: f32,
    w: f64,
    h: f64,
    span_x: f64,
    span_y: f64,
) -> Result<GridGeometry, String> {
    let limit = terrain::grid::MAX_CELLS as f64;
    if w * h > limit {
        return Err(format!(
            "the area {span_x:.1} × {span_y:.1} m needs {w} × {h} cells at {resolution_m} m, more \
             than the {limit}-cell limit (use a coarser --resolution, or --crop X0,Y0,W,H)"
        ));
    }
    GridGeometry::new(ox, oy, resolution_m, w as u32, h as u32).map_err(|e| e.to_string())
}

/// The grid of a crop rectangle: its corner, ⌈W / r⌉ × ⌈H / r⌉ cells.
pub fn grid_for_crop(crop: &Crop, resolution_m: f32) -> Result<GridGeometry, String> {
    let r = decimal(resolution_m)?;
    let cells = |span: f64| ((span / r) - 1e-9).ceil().max(1.0);
    checked_grid(
        crop.x0,
        crop.y0,
        resolution_m,
        cells(crop.w),
        cells(crop.h),
        crop.w,
        crop.h,
    )
}

/// Which points of a file a pass keeps.
#[derive(Debug, Clone, Copy)]
pub struct Keep<'a> {
    /// What each class does (`drop` classes are left out).
    pub classes: &'a ClassTable,
    /// Only points inside (map metres).
    pub crop: Option<Crop>,
}

/// Counts of one pass over a file's points.
#[derive(Debug, Clone, PartialEq)]
pub struct PassCounts {
    /// Points read.
    pub points_read: u64,
    /// Points streamed to the caller.
    pub points_kept: u64,
    /// Withheld points.
    pub dropped_withheld: u64,
    /// Points of `drop` classes.
    pub dropped_class: u64,
    /// Points outside the crop.
    pub dropped_crop: u64,
    /// Points per classification code.
    pub per_class: Box<[u64; 256]>,
}

/// What [`stream_points`] hands each batch to: the points (map metres) and their
/// classification codes, index for index.
pub type BatchSink<'a> = dyn FnMut(&[Point], &[u8]) -> Result<(), LasError> + 'a;

/// Streams the kept points of `path` — not withheld, not of a `drop` class,
/// inside the crop — in map metres, with their classification codes, to `each`
/// in batches of at most `batch_points`; `progress` gets (points read, points
/// declared) after each batch. Each call is one complete pass over the file
/// (it opens the file anew), so passes can be repeated.
pub fn stream_points(
    path: &Path,
    info: &LasHeaderInfo,
    keep: Keep<'_>,
    batch_points: usize,
    progress: &mut dyn FnMut(u64, u64),
    each: &mut BatchSink<'_>,
) -> Result<PassCounts, LasError> {
    let mut reader = open(path)?;
    let declared = info.points_declared;
    let (hs, vs) = (info.units.horizontal.metres, info.units.vertical.metres);
    let mut c = PassCounts {
        points_read: 0,
        points_kept: 0,
        dropped_withheld: 0,
        dropped_class: 0,
        dropped_crop: 0,
        per_class: Box::new([0; 256]),
    };
    let mut data = las::PointDataBuilder::new()
        .for_header(reader.header())
        .build();
    let (mut batch, mut codes): (Vec<Point>, Vec<u8>) = (Vec::new(), Vec::new());
    let batch_points = batch_points.max(1) as u64;
    while c.points_read < declared {
        let want = batch_points.min(declared - c.points_read);
        let truncated = |read| {
            err(
                path,
                LasErrorKind::Truncated {
                    declared,
                    read,
                    upto: read + want,
                },
            )
        };
        let n = match reader.fill_points(want, &mut data) {
            Ok(0) => return Err(truncated(c.points_read)),
            Ok(n) => n,
            Err(las::Error::Io(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                return Err(truncated(c.points_read))
            }
            Err(cause) => {
                return Err(err(
                    path,
                    LasErrorKind::Read {
                        index: c.points_read,
                        declared,
                        cause,
                    },
                ))
            }
        };
        batch.clear();
        codes.clear();
        for (k, p) in data.points().enumerate() {
            let p = p.map_err(|cause| {
                err(
                    path,
                    LasErrorKind::Read {
                        index: c.points_read + k as u64,
                        declared,
                        cause,
                    },
                )
            })?;
            let code = u8::from(p.classification);
            c.per_class[usize::from(code)] += 1;
            if p.is_withheld {
                c.dropped_withheld += 1;
                continue;
            }
            let label = match keep.classes.use_of(code) {
                ClassUse::Drop => {
                    c.dropped_class += 1;
                    continue;
                }
                ClassUse::Label(label) => label,
            };
            let (x, y) = (p.x * hs, p.y * hs);
            if keep.crop.is_some_and(|r| !r.contains(x, y)) {
                c.dropped_crop += 1;
                continue;
            }
            batch.push(Point::labelled(x, y, p.z * vs, label));
            codes.push(code);
        }
        c.points_read += n;
        c.points_kept += batch.len() as u64;
        each(&batch, &codes)?;
        progress(c.points_read, declared);
    }
    Ok(c)
}

/// The grid resolution `--resolution auto` chooses for `density` returns per m²: the
/// mean return spacing 1/√density (about one return per cell), rounded to 0.1 m,
/// within [0.2, 2] m (docs/design.md §12.2).
pub fn auto_resolution_m(density_per_m2: f64) -> f32 {
    let spacing = 1.0 / density_per_m2.max(1e-6).sqrt();
    ((spacing * 10.0).round() / 10.0).clamp(0.2, 2.0) as f32
}

/// The longest TIN edge `--fill-edge auto` chooses: three mean return spacings,
/// and at least three cells, m (docs/design.md §12.2).
pub fn auto_fill_edge_m(density_per_m2: f64, resolution_m: f64) -> f64 {
    let spacing = 1.0 / density_per_m2.max(1e-6).sqrt();
    (3.0 * spacing).max(3.0 * resolution_m).min(100.0)
}

/// The progress of pass `pass` (0-based) of `passes` over a file of `declared`
/// points, as points read of all passes and points to read in all.
fn pass_progress<'a>(
    progress: &'a mut dyn FnMut(u64, u64),
    declared: u64,
    pass: u64,
    passes: u64,
) -> impl FnMut(u64, u64) + 'a {
    move |done, _| {
        progress(
            declared.saturating_mul(pass).saturating_add(done),
            declared.saturating_mul(passes),
        )
    }
}

/// Files of at most this many declared points (one batch, 2²⁰) are decompressed
/// once and their kept points held in memory (≈ 33 B each, ≤ 35 MB) for the second
/// and third pass; larger files are decompressed again per pass, so the reader's
/// memory stays bounded whatever the file's size (docs/reliability.md §5).
pub const CACHE_MAX_POINTS: u64 = 1 << 20;

/// Reads `path` into a fusion over the grid of its kept points' extent (or of
/// `options.crop`): a first pass measures the extent and checks the heights
/// ([`checks::normalised`]), a second fuses. `progress` is called with (points
/// read, points declared) after each batch of each pass.
pub fn fuse_las(
    path: &Path,
    options: &LasOptions,
    classes: &ClassTable,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(Fusion, LasHeaderInfo, LasSummary), LasError> {
    let _span = tracing::info_span!("fuse_las", file = %path.display()).entered();
    let info = inspect_las(path, options.units.as_ref())?;
    let keep = Keep {
        classes,
        crop: options.crop,
    };
    let declared = info.points_declared;
    // Pass 1: extent and lowest returns. Progress counts both passes. The kept
    // points are held for the later passes when the file is small enough (no
    // second and third decompression; the same batches, so the same map).
    let mut low = LowStats::default();
    let mut cache = (declared <= CACHE_MAX_POINTS).then(Vec::new);
    let first = stream_points(
        path,
        &info,
        keep,
        options.batch_points,
        &mut pass_progress(progress, declared, 0, 2),
        &mut |points, codes| {
            low.add(points, codes);
            if let Some(c) = cache.as_mut() {
                c.push((points.to_vec(), codes.to_vec()));
            }
            Ok(())
        },
    )?;
    let replay = |cache: &Option<Vec<(Vec<Point>, Vec<u8>)>>,
                  progress: &mut dyn FnMut(u64, u64),
                  each: &mut BatchSink<'_>| {
        match cache {
            Some(batches) => {
                for (points, codes) in batches {
                    each(points, codes)?;
                }
                progress(declared, declared);
                Ok(first.clone())
            }
            None => stream_points(path, &info, keep, options.batch_points, progress, each),
        }
    };
    let mut notes = Vec::new();
    let Some(extent) = low.extent() else {
        let why = match options.crop {
            Some(c) => format!(
                "no point to map inside --crop {c} ({} of {} points outside it, {} dropped by \
                 class, {} withheld); the header bounds are x {:.1}..{:.1}, y {:.1}..{:.1} m",
                first.dropped_crop,
                first.points_read,
                first.dropped_class,
                first.dropped_withheld,
                info.bounds_m[0],
                info.bounds_m[3],
                info.bounds_m[1],
                info.bounds_m[4]
            ),
            None => format!(
                "no point to map: of {} points, {} are dropped by class, {} withheld and the \
                 rest have no finite coordinates",
                first.points_read, first.dropped_class, first.dropped_withheld
            ),
        };
        return Err(err(path, LasErrorKind::Extent(why)));
    };
    if let Some(why) = checks::normalised(&low) {
        if !options.allow_normalised {
            return Err(err(path, LasErrorKind::Normalised(why)));
        }
        notes.push(format!("--allow-normalised: {why}"));
    }
    let density = low.density_per_m2();
    let resolution_m = match (options.resolution_auto, density) {
        (true, Some(d)) => auto_resolution_m(d),
        _ => options.resolution_m,
    };
    let mut params = options.fusion;
    if let (true, Some(sp), Some(d)) = (options.fill_edge_auto, params.surface.as_mut(), density) {
        sp.max_edge_m = auto_fill_edge_m(d, f64::from(resolution_m));
    }
    let geometry = match &options.crop {
        Some(c) => grid_for_crop(c, resolution_m),
        None => grid_for_bounds(
            &[extent[0], extent[1], 0.0, extent[2], extent[3], 0.0],
            resolution_m,
        ),
    }
    .map_err(|e| err(path, LasErrorKind::Extent(e)))?;
    let mut fusion = Fusion::new(geometry, options.map_id, params)
        .map_err(|e| err(path, LasErrorKind::Fusion(e)))?;
    let surface_model = params.surface.is_some();
    let passes: u64 = if surface_model { 3 } else { 2 };
    // Pass 2: fusion (the support-surface model: binning only, design §12.2).
    let mut summary = LasSummary {
        density_per_m2: density,
        ..LasSummary::default()
    };
    let second = replay(
        &cache,
        &mut pass_progress(progress, declared, 1, passes),
        &mut |points, _| {
            let stats = if surface_model {
                fusion.bin_pass(points)
            } else {
                fusion
                    .add_batch(points, 0)
                    .map_err(|e| err(path, LasErrorKind::Fusion(e)))?
                    .stats
            };
            summary.points_used += stats.used as u64;
            summary.dropped_outside += stats.outside as u64;
            summary.dropped_invalid += stats.invalid as u64;
            Ok(())
        },
    )?;
    // Pass 3 (support-surface model): the surface, then every return classified
    // against it (body band), then the map.
    if surface_model {
        fusion.build_surface();
        let mut overhead = 0u64;
        replay(
            &cache,
            &mut pass_progress(progress, declared, 2, 3),
            &mut |points, _| {
                overhead += fusion.classify_pass(points) as u64;
                Ok(())
            },
        )?;
        fusion
            .publish_all()
            .map_err(|e| err(path, LasErrorKind::Fusion(e)))?;
        summary.overhead = overhead;
    }
    summary.points_read = second.points_read;
    summary.dropped_class = second.dropped_class;
    summary.dropped_withheld = second.dropped_withheld;
    summary.dropped_crop = second.dropped_crop;
    summary.per_class = second
        .per_class
        .iter()
        .enumerate()
        .filter(|(_, &c)| c > 0)
        .map(|(k, &c)| (k as u8, c))
        .collect();
    summary.extent_m = Some(extent);
    summary.notes = notes;
    Ok((fusion, info, summary))
}
