//! A parsed DEM → a terrain map (docs/design.md §12.1). Pure.
//!
//! **[decision, ours]** Resampling: each map cell takes the bilinear blend of the
//! (up to) four posts around its centre, in the DEM's own raster coordinates (for
//! a geographic DEM, after the inverse UTM projection of the centre). A cell is
//! unobserved if a post with non-zero weight is NODATA (a centre exactly on a post
//! takes that post alone), or if its centre lies outside the DEM's area (the post
//! rectangle grown by half a spacing; between it and the outer posts the nearest
//! edge posts are used, clamped). Observed cells are `GEOMETRY_OBSERVED` (a DEM is a measurement), with
//! `z_upper = z_support` (no spread is known), and no surface (no class raster):
//! surface 0, γ 0. The map's height confidence — the share of map cells whose
//! height a post measures rather than interpolates, min(1, r² / (sx · sy)) for
//! map resolution r and post spacing sx × sy in metres — is reported, not stored
//! per cell (a cell's γ is its surface's confidence).

use super::grid::DemGrid;
use super::project::{Ellipsoid, TransverseMercator, UtmZone};
use super::{DemCrs, DemError};
use crate::crop::Crop;
use crate::survey::units::LengthUnit;
use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
use terrain::grid::GridGeometry;
use terrain::{Increment, MapParams, TerrainMap};

/// Units to read a DEM in instead of its stated CRS (`--units`).
#[derive(Debug, Clone, PartialEq)]
pub enum DemUnits {
    /// Projected coordinates and heights in this unit.
    Length(LengthUnit),
    /// Longitude/latitude in degrees (WGS 84), heights in metres.
    Degrees,
}

impl DemUnits {
    /// The unit of a `--units` flag: `m`, `ft`, `us-ft` or `deg`.
    pub fn from_flag(s: &str) -> Result<Self, String> {
        match s {
            "deg" | "degree" | "degrees" => Ok(Self::Degrees),
            _ => LengthUnit::from_flag(s)
                .map(Self::Length)
                .map_err(|_| format!("unknown unit `{s}` (m, ft, us-ft or deg)")),
        }
    }
}

/// How a DEM becomes a map.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DemOptions {
    /// Map resolution, m; default: the post spacing in metres (3 significant
    /// digits, within the map's 0.01–10 m), or with `resample_fine` the
    /// [`auto_resolution`].
    pub resolution_m: Option<f64>,
    /// Without `resolution_m`, resample finer than the posts ([`auto_resolution`]:
    /// 1 m, coarser only to stay within [`AUTO_CELL_BUDGET`] cells), as
    /// `vctp map from-dem` does by default.
    pub resample_fine: bool,
    /// Only this rectangle of map metres.
    pub crop: Option<Crop>,
    /// Overrides the file's CRS.
    pub units: Option<DemUnits>,
    /// Map ID (0: [`DEM_MAP_ID`]).
    pub map_id: u64,
}

/// Map ID of DEM maps unless given ("VCTPDEM\0").
pub const DEM_MAP_ID: u64 = 0x5643_5450_4445_4d00;

/// What the import did.
#[derive(Debug, Clone, PartialEq)]
pub struct DemInfo {
    /// File format.
    pub format: String,
    /// Posts (columns, rows).
    pub posts: (u32, u32),
    /// NODATA posts.
    pub nodata_posts: usize,
    /// The CRS the file states (or `--units`).
    pub crs: String,
    /// The map frame.
    pub frame: String,
    /// Unit of x and y in the file (`degree` for geographic).
    pub units_horizontal: String,
    /// Unit of z.
    pub units_vertical: String,
    /// Post spacing in metres (x, y) (at the grid centre for a geographic DEM).
    pub spacing_m: (f64, f64),
    /// The map resolution, m.
    pub resolution_m: f64,
    /// Share of cells a post measures: min(1, r² / (sx · sy)).
    pub height_confidence: f64,
    /// The DEM's area in map metres (x min, y min, x max, y max).
    pub bounds_m: [f64; 4],
    /// Cells with a height.
    pub cells_observed: usize,
    /// Cells unobserved for a NODATA post.
    pub cells_nodata: usize,
    /// Cells whose centre is outside the DEM's area.
    pub cells_outside: usize,
    /// Remarks (a clamped resolution, an override).
    pub notes: Vec<String>,
}

/// The map of a DEM: its one `NEW_MAP` increment and the map it makes.
#[derive(Debug, Clone)]
pub struct DemMap {
    /// The map after applying `increment`.
    pub map: TerrainMap,
    /// The whole grid as one `NEW_MAP` increment, seq 1, stamp 0.
    pub increment: Increment,
    /// What was done.
    pub info: DemInfo,
}

/// How file coordinates relate to map metres.
enum Frame {
    /// Map = file × metres per unit.
    Projected { h: f64 },
    /// Map = UTM of (lon, lat).
    Utm {
        zone: UtmZone,
        tm: TransverseMercator,
    },
}

impl Frame {
    /// File coordinates of a map point.
    fn to_file(&self, x: f64, y: f64) -> (f64, f64) {
        match self {
            Frame::Projected { h } => (x / h, y / h),
            Frame::Utm { tm, .. } => tm.inverse(x, y),
        }
    }
    fn to_map(&self, fx: f64, fy: f64) -> (f64, f64) {
        match self {
            Frame::Projected { h } => (fx * h, fy * h),
            Frame::Utm { tm, .. } => tm.forward(fx, fy),
        }
    }
}

fn looks_like_degrees(b: &[f64; 4]) -> bool {
    b[0] >= -180.0 && b[2] <= 180.0 && b[1] >= -90.0 && b[3] <= 90.0
}

/// The resolution a spacing rounds to: 3 significant digits (10 m stays 10 m,
/// 10 US ft = 3.048 m gives 3.05 m).
pub fn default_resolution(spacing_m: f64) -> f64 {
    if !(spacing_m.is_finite() && spacing_m > 0.0) {
        return 1.0;
    }
    let p = 10f64.powi(spacing_m.log10().floor() as i32 - 2);
    (spacing_m / p).round() * p
}

/// The cells a default DEM map may hold (a 2 × 2 km area at 1 m): finer cells
/// than that are asked for with `--resolution` (and `--crop`).
pub const AUTO_CELL_BUDGET: f64 = 4.0 * 1024.0 * 1024.0;

/// The default resolution of a DEM map over `area_m2` whose posts give `posts_m`
/// (docs/design.md §12.1): 1 m, or the posts' spacing if finer — at 1 m a post-to-
/// post height change is spread over many cells, so the neighbour-step rule (a
/// threshold on cell differences, §2) sees the bilinear surface, not the DEM's
/// own roughness between posts — or, where 1 m cells would exceed
/// [`AUTO_CELL_BUDGET`], the finest resolution (3 significant digits, rounded up)
/// that keeps within it, never coarser than the posts.
pub fn auto_resolution(posts_m: f64, area_m2: f64) -> f64 {
    let fine = posts_m.min(1.0);
    if !(area_m2.is_finite() && area_m2 > 0.0) || area_m2 / (fine * fine) <= AUTO_CELL_BUDGET {
        return fine;
    }
    let r = (area_m2 / AUTO_CELL_BUDGET).sqrt();
    let p = 10f64.powi(r.log10().floor() as i32 - 2);
    ((r / p).ceil() * p).min(posts_m)
}

/// Builds the map of `dem`.
pub fn build_map(dem: &DemGrid, options: &DemOptions) -> Result<DemMap, DemError> {
    let area = dem.area_bounds();
    let mut notes = Vec::new();
    let (mut crs, mut geographic, mut hs, mut vs) = match &dem.crs {
        DemCrs::Projected { units, source } => (
            format!(
                "projected, {} / {} ({source})",
                units.horizontal.name, units.vertical.name
            ),
            false,
            units.horizontal.clone(),
            units.vertical.clone(),
        ),
        DemCrs::Geographic { name, vertical } => (
            format!("geographic, {name}"),
            true,
            LengthUnit::metre(),
            vertical.clone(),
        ),
        DemCrs::Unstated => (
            "not stated".to_string(),
            false,
            LengthUnit::metre(),
            LengthUnit::metre(),
        ),
    };
    match (&options.units, &dem.crs) {
        (Some(u), stated) => {
            if matches!(stated, DemCrs::Unstated) {
                crs = "not stated (--units)".into();
            } else {
                notes.push(format!("--units overrides the file's CRS ({crs})"));
            }
            match u {
                DemUnits::Degrees => {
                    geographic = true;
                    vs = LengthUnit::metre();
                }
                DemUnits::Length(l) => {
                    geographic = false;
                    hs = l.clone();
                    vs = l.clone();
                }
            }
        }
        (None, DemCrs::Unstated) => {
            let hint = if looks_like_degrees(&area) && dem.dx < 0.1 {
                " (its coordinates look like longitude/latitude degrees)"
            } else {
                ""
            };
            return Err(DemError::Crs(format!(
                "the file states no CRS{hint} and there is no .prj beside it; pass --units \
                 m|ft|us-ft for projected coordinates, or --units deg for WGS 84 \
                 longitude/latitude"
            )));
        }
        (None, DemCrs::Projected { .. }) => {
            if looks_like_degrees(&area) && dem.dx < 0.01 && dem.dy < 0.01 {
                return Err(DemError::Crs(format!(
                    "the file states a projected CRS ({crs}) but its area x {:.6}..{:.6}, y \
                     {:.6}..{:.6} with posts {} × {} apart looks like longitude/latitude \
                     degrees, not {}: the CRS record is likely wrong; pass --units deg (or \
                     --units m if these really are metres)",
                    area[0], area[2], area[1], area[3], dem.dx, dem.dy, hs.name
                )));
            }
        }
        (None, DemCrs::Geographic { .. }) => {}
    }
    if geographic && !(looks_like_degrees(&area) && area[1] >= -80.0 && area[3] <= 84.0) {
        return Err(DemError::Crs(format!(
            "the CRS is geographic (degrees) but the area x {:.3}..{:.3}, y {:.3}..{:.3} is \
             {}: the coordinates are likely projected (metres or feet) and the CRS record \
             wrong; pass --units m|ft|us-ft to read them as projected",
            area[0],
            area[2],
            area[1],
            area[3],
            if looks_like_degrees(&area) {
                "beyond UTM's 80° S – 84° N"
            } else {
                "far outside ±180° / ±90°"
            }
        )));
    }
    let frame = if geographic {
        let zone = UtmZone::containing(0.5 * (area[0] + area[2]), 0.5 * (area[1] + area[3]));
        Frame::Utm {
            zone,
            tm: zone.projection(Ellipsoid::WGS84),
        }
    } else {
        Frame::Projected { h: hs.metres }
    };
    let frame_name = match &frame {
        Frame::Projected { .. } => format!("the file's projected CRS in metres (× {})", hs.metres),
        Frame::Utm { zone, .. } => format!("{zone}, projected from longitude/latitude"),
    };
    // Map-metre bounds of the area: the projected boundary, sampled.
    let mut bounds_m = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    const EDGE: usize = 32;
    for k in 0..=EDGE {
        let t = k as f64 / EDGE as f64;
        let (x, y) = (
            area[0] + t * (area[2] - area[0]),
            area[1] + t * (area[3] - area[1]),
        );
        for (fx, fy) in [(x, area[1]), (x, area[3]), (area[0], y), (area[2], y)] {
            let (mx, my) = frame.to_map(fx, fy);
            bounds_m = [
                bounds_m[0].min(mx),
                bounds_m[1].min(my),
                bounds_m[2].max(mx),
                bounds_m[3].max(my),
            ];
        }
    }
    // Post spacing in metres at the centre.
    let (cc, cr) = (f64::from(dem.ncols / 2), f64::from(dem.nrows / 2));
    let post = |c: f64, r: f64| frame.to_map(dem.x_first + c * dem.dx, dem.y_first - r * dem.dy);
    let p0 = post(cc, cr);
    let (px, py) = (post(cc + 1.0, cr), post(cc, cr + 1.0));
    let spacing_m = (
        (px.0 - p0.0).hypot(px.1 - p0.1),
        (py.0 - p0.0).hypot(py.1 - p0.1),
    );
    let (lo, hi) = (
        f64::from(ipc_types::check::MIN_RESOLUTION_M),
        f64::from(ipc_types::check::MAX_RESOLUTION_M),
    );
    let area_m2 = match &options.crop {
        Some(c) => c.w * c.h,
        None => (bounds_m[2] - bounds_m[0]) * (bounds_m[3] - bounds_m[1]),
    };
    let r = match options.resolution_m {
        Some(r) => r,
        None => {
            let posts = default_resolution(spacing_m.0.min(spacing_m.1));
            let r = if options.resample_fine {
                auto_resolution(posts.clamp(lo, hi), area_m2)
            } else {
                posts.clamp(lo, hi)
            };
            if r < posts.min(hi) {
                notes.push(format!(
                    "resampled at {r} m, finer than the {:.1} × {:.1} m posts: the obstruction \
                     rule then sees the bilinear surface's slope, not post-to-post differences \
                     (--resolution overrides)",
                    spacing_m.0, spacing_m.1
                ));
            } else if posts > hi {
                notes.push(format!(
                    "the post spacing {:.1} × {:.1} m is coarser than the map's largest \
                     resolution: the map uses {hi} m cells and interpolates between posts",
                    spacing_m.0, spacing_m.1
                ));
            }
            r
        }
    };
    if !(r.is_finite() && (lo..=hi).contains(&r)) {
        return Err(DemError::Grid(format!(
            "resolution {r} m is outside the map's {lo}..{hi} m"
        )));
    }
    let (ox, oy, xmax, ymax) = match &options.crop {
        Some(c) => {
            if !c.overlaps(&bounds_m) {
                return Err(DemError::Grid(format!(
                    "--crop {c} does not overlap the DEM's area x {:.1}..{:.1}, y {:.1}..{:.1} m",
                    bounds_m[0], bounds_m[2], bounds_m[1], bounds_m[3]
                )));
            }
            (c.x0, c.y0, c.x0 + c.w, c.y0 + c.h)
        }
        // A projected DEM keeps its corner, so cells of the post spacing sit on the
        // posts; a projected-from-geographic one snaps to a multiple of r.
        None if geographic => (
            (bounds_m[0] / r).floor() * r,
            (bounds_m[1] / r).floor() * r,
            bounds_m[2],
            bounds_m[3],
        ),
        None => (bounds_m[0], bounds_m[1], bounds_m[2], bounds_m[3]),
    };
    let cells = |span: f64| ((span / r) - 1e-9).ceil().max(1.0);
    let (w, h) = (cells(xmax - ox), cells(ymax - oy));
    let limit = terrain::grid::MAX_CELLS as f64;
    if w * h > limit {
        let side_km = (limit.sqrt() * r) / 1000.0;
        let coarser = if r < hi {
            " or a coarser --resolution"
        } else {
            ""
        };
        return Err(DemError::Grid(format!(
            "the {} x {:.1}..{:.1}, y {:.1}..{:.1} m ({:.1} × {:.1} km) needs {w} × {h} cells \
             at {r} m, more than the {limit}-cell limit: pass --crop X0,Y0,W,H (at most ≈ \
             {side_km:.1} × {side_km:.1} km at {r} m){coarser}",
            if options.crop.is_some() {
                "crop"
            } else {
                "DEM's area"
            },
            ox,
            xmax,
            oy,
            ymax,
            (xmax - ox) / 1000.0,
            (ymax - oy) / 1000.0
        )));
    }
    let geometry = GridGeometry::new(ox, oy, r as f32, w as u32, h as u32)
        .map_err(|e| DemError::Grid(e.to_string()))?;
    let (mut observed, mut nodata, mut outside) = (0usize, 0usize, 0usize);
    let (nc, nr) = (dem.ncols, dem.nrows);
    let mut out = Vec::with_capacity(geometry.len());
    for j in 0..geometry.height {
        for i in 0..geometry.width {
            let (x, y) = geometry.cell_center(i, j);
            let (fx, fy) = frame.to_file(x, y);
            match sample(
                dem,
                (fx - dem.x_first) / dem.dx,
                (dem.y_first - fy) / dem.dy,
                nc,
                nr,
            ) {
                Sampled::Outside => {
                    outside += 1;
                    out.push(MapCell::UNOBSERVED);
                }
                Sampled::Nodata => {
                    nodata += 1;
                    out.push(MapCell::UNOBSERVED);
                }
                Sampled::Height(z) => {
                    observed += 1;
                    let z = (f64::from(z) * vs.metres) as f32;
                    out.push(MapCell {
                        z_support_m: z,
                        z_upper_m: z,
                        confidence: 0.0,
                        surface: 0,
                        flags: cell_flags::GEOMETRY_OBSERVED,
                        reserved: 0,
                    });
                }
            }
        }
    }
    let map_id = if options.map_id == 0 {
        DEM_MAP_ID
    } else {
        options.map_id
    };
    let mut map = TerrainMap::new(geometry, map_id, MapParams::default())
        .map_err(|e| DemError::Grid(e.to_string()))?;
    let header = MapIncrementHeader {
        flags: increment_flags::NEW_MAP,
        seq: 1,
        stamp_ns: 0,
        patch_i0: 0,
        patch_j0: 0,
        patch_w: geometry.width,
        patch_h: geometry.height,
        ..map.header_template()
    };
    map.apply(&header, &out)
        .map_err(|e| DemError::Grid(e.to_string()))?;
    let height_confidence = (r * r / (spacing_m.0 * spacing_m.1)).min(1.0);
    Ok(DemMap {
        map,
        increment: Increment { header, cells: out },
        info: DemInfo {
            format: dem.format.clone(),
            posts: (nc, nr),
            nodata_posts: dem.nodata_posts(),
            crs,
            frame: frame_name,
            units_horizontal: if geographic {
                "degree".into()
            } else {
                hs.to_string()
            },
            units_vertical: vs.to_string(),
            spacing_m,
            resolution_m: r,
            height_confidence,
            bounds_m,
            cells_observed: observed,
            cells_nodata: nodata,
            cells_outside: outside,
            notes,
        },
    })
}

enum Sampled {
    Outside,
    Nodata,
    Height(f32),
}

/// Bilinear sample at fractional post coordinates (u columns east, v rows south).
fn sample(dem: &DemGrid, u: f64, v: f64, nc: u32, nr: u32) -> Sampled {
    const EPS: f64 = 1e-6;
    let snap = |t: f64| {
        if (t - t.round()).abs() < EPS {
            t.round()
        } else {
            t
        }
    };
    let (u, v) = (snap(u), snap(v));
    // The DEM's area reaches half a spacing past the outer posts: centres there
    // take the nearest edge posts (clamped); beyond it, outside.
    let (cmax, rmax) = (f64::from(nc - 1), f64::from(nr - 1));
    if !(u >= -0.5 && v >= -0.5 && u < cmax + 0.5 && v < rmax + 0.5) {
        return Sampled::Outside;
    }
    let (u, v) = (u.clamp(0.0, cmax), v.clamp(0.0, rmax));
    let c0 = (u.floor() as u32).min(nc.saturating_sub(2));
    let r0 = (v.floor() as u32).min(nr.saturating_sub(2));
    let (tx, ty) = (u - f64::from(c0), v - f64::from(r0));
    let mut z = 0.0f64;
    for (dc, dr, wgt) in [
        (0, 0, (1.0 - tx) * (1.0 - ty)),
        (1, 0, tx * (1.0 - ty)),
        (0, 1, (1.0 - tx) * ty),
        (1, 1, tx * ty),
    ] {
        if wgt == 0.0 {
            continue;
        }
        let p = dem.post(c0 + dc, r0 + dr);
        if p.is_nan() {
            return Sampled::Nodata;
        }
        z += wgt * f64::from(p);
    }
    Sampled::Height(z as f32)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::dem::ascii::parse_ascii_grid;
    use crate::survey::units::CrsUnits;

    fn metres(mut g: DemGrid) -> DemGrid {
        g.crs = DemCrs::Projected {
            units: CrsUnits {
                horizontal: LengthUnit::metre(),
                vertical: LengthUnit::metre(),
                vertical_declared: false,
            },
            source: "test".into(),
        };
        g
    }

    const GRID: &str = "ncols 4\nnrows 3\nxllcorner 1000\nyllcorner 2000\ncellsize 10\n\
                        NODATA_value -9999\n\
                        10 11 12 13\n\
                        20 21 -9999 23\n\
                        30 31 32 33\n";

    #[test]
    fn auto_resolutions() {
        // 10 m posts over 670 × 530 m: 1 m cells (355 k).
        assert_eq!(auto_resolution(10.0, 670.0 * 530.0), 1.0);
        // Posts finer than 1 m keep their spacing.
        assert_eq!(auto_resolution(0.5, 1e4), 0.5);
        // 10 × 10 km: 1 m would be 100 M cells; 4.89 m keeps within 4 Mi.
        let r = auto_resolution(10.0, 1e8);
        assert!((r - 4.89).abs() < 1e-9, "{r}");
        assert!(1e8 / (r * r) <= AUTO_CELL_BUDGET);
        // Never coarser than the posts (the cell limit then names --crop).
        assert_eq!(auto_resolution(3.0, 1e12), 3.0);
    }

    #[test]
    fn default_resolutions() {
        assert_eq!(default_resolution(10.0), 10.0);
        assert_eq!(default_resolution(3.0), 3.0);
        assert!((default_resolution(3.048) - 3.05).abs() < 1e-12);
        assert!((default_resolution(78.06) - 78.1).abs() < 1e-9);
        assert!((default_resolution(0.5) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn default_resolution_puts_cells_on_the_posts() {
        let dem = metres(parse_ascii_grid(GRID.as_bytes()).unwrap());
        let m = build_map(&dem, &DemOptions::default()).unwrap();
        let g = *m.map.geometry();
        assert_eq!(
            (g.origin_x_m, g.origin_y_m, g.resolution_m),
            (1000.0, 2000.0, 10.0)
        );
        assert_eq!((g.width, g.height), (4, 3));
        let z = |i, j| m.map.z_support()[g.index(i, j)];
        // Row 0 of the file is the north row (j = 2 of the map).
        assert_eq!(z(0, 2), 10.0);
        assert_eq!(z(3, 2), 13.0);
        assert_eq!(z(1, 1), 21.0);
        assert!(z(2, 1).is_nan(), "the NODATA post");
        assert_eq!(z(3, 0), 33.0);
        let k = g.index(0, 0);
        assert_eq!(m.map.z_upper()[k], m.map.z_support()[k]);
        assert!(m.map.geometry_observed(k) && !m.map.surface_observed(k));
        assert_eq!((m.info.cells_observed, m.info.cells_nodata), (11, 1));
        assert_eq!(m.info.height_confidence, 1.0);
        assert_eq!(m.increment.header.flags, increment_flags::NEW_MAP);
        assert_eq!(m.increment.cells.len(), 12);
    }

    #[test]
    fn finer_cells_interpolate_and_nodata_spreads_to_its_neighbours() {
        let dem = metres(parse_ascii_grid(GRID.as_bytes()).unwrap());
        let m = build_map(
            &dem,
            &DemOptions {
                resolution_m: Some(5.0),
                ..DemOptions::default()
            },
        )
        .unwrap();
        let g = *m.map.geometry();
        assert_eq!((g.width, g.height), (8, 6));
        let at = |x: f64, y: f64| {
            let (i, j) = g.cell_at(x, y).unwrap();
            m.map.z_support()[g.index(i, j)]
        };
        // Between posts (1005, 2025)=10, (1015, 2025)=11, (1005, 2015)=20, (1015, 2015)=21.
        assert!(
            (at(1007.5, 2022.5) - (0.5625 * 10.0 + 0.1875 * 11.0 + 0.1875 * 20.0 + 0.0625 * 21.0))
                .abs()
                < 1e-4
        );
        // Next to the NODATA post (1025, 2015): unobserved.
        assert!(at(1022.5, 2017.5).is_nan());
        // In the outer half spacing: the edge posts, clamped.
        assert_eq!(at(1002.5, 2002.5), 30.0);
        assert_eq!(at(1037.5, 2027.5), 13.0);
        assert_eq!(m.info.cells_outside, 0);
        assert!((m.info.height_confidence - 0.25).abs() < 1e-12);
        // A crop.
        let c = build_map(
            &dem,
            &DemOptions {
                crop: Some(Crop::parse("1010,2010,20,10").unwrap()),
                ..DemOptions::default()
            },
        )
        .unwrap();
        let g = *c.map.geometry();
        assert_eq!(
            (g.origin_x_m, g.origin_y_m, g.width, g.height),
            (1010.0, 2010.0, 2, 1)
        );
        let e = build_map(
            &dem,
            &DemOptions {
                crop: Some(Crop::parse("0,0,10,10").unwrap()),
                ..DemOptions::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("does not overlap"), "{e}");
    }

    #[test]
    fn feet_and_unstated_and_contradicting_crs() {
        let mut dem = parse_ascii_grid(GRID.as_bytes()).unwrap();
        let e = build_map(&dem, &DemOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("--units") && e.contains("no CRS"), "{e}");
        let ft = build_map(
            &dem,
            &DemOptions {
                units: Some(DemUnits::from_flag("ft").unwrap()),
                ..DemOptions::default()
            },
        )
        .unwrap();
        let g = *ft.map.geometry();
        assert!((g.origin_x_m - 304.8).abs() < 1e-9);
        assert_eq!(g.resolution_m, 3.05);
        // The north-west cell's centre is 1 mm from its post (3.05 vs 3.048 m cells).
        assert!((ft.map.z_support()[g.index(0, g.height - 1)] - 3.048).abs() < 1e-3);
        // A "geographic" grid at UTM-like coordinates.
        dem.crs = DemCrs::Geographic {
            name: "EPSG 4326".into(),
            vertical: LengthUnit::metre(),
        };
        dem.x_first = 317_289.0;
        let e = build_map(&dem, &DemOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("far outside") && e.contains("--units"), "{e}");
        // A "projected" grid in degrees.
        let deg =
            "ncols 2\nnrows 2\nxllcorner -97.5\nyllcorner 32.8\ncellsize 0.000833\n1 2\n3 4\n";
        let d = metres(parse_ascii_grid(deg.as_bytes()).unwrap());
        let e = build_map(&d, &DemOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("like longitude/latitude degrees"), "{e}");
    }

    #[test]
    fn a_geographic_grid_lands_in_utm() {
        // 3 arc-second posts around (-97.33, 32.75): 30 × 20 posts, z = row·100 + column.
        let s = 3.0 / 3600.0;
        let (nc, nr) = (30u32, 20u32);
        let z: Vec<f32> = (0..nr)
            .flat_map(|r| (0..nc).map(move |c| (r * 100 + c) as f32))
            .collect();
        let dem = DemGrid {
            ncols: nc,
            nrows: nr,
            x_first: -97.35,
            y_first: 32.76,
            dx: s,
            dy: s,
            z,
            nodata: None,
            crs: DemCrs::Geographic {
                name: "EPSG 4326".into(),
                vertical: LengthUnit::metre(),
            },
            format: "test".into(),
        };
        let m = build_map(&dem, &DemOptions::default()).unwrap();
        assert!(m.info.frame.contains("UTM zone 14N"), "{}", m.info.frame);
        // 3" of latitude ≈ 92.4 m; of longitude at 32.75° ≈ 78.0 m (× k ≈ 0.9997).
        let (sx, sy) = m.info.spacing_m;
        assert!(
            (77.5..78.5).contains(&sx) && (92.0..92.8).contains(&sy),
            "{sx} × {sy}"
        );
        assert_eq!(m.info.resolution_m, 10.0);
        assert!(!m.info.notes.is_empty());
        // A cell centre's height equals the bilinear blend at its longitude/latitude.
        let g = *m.map.geometry();
        let tm = UtmZone::containing(-97.3, 32.7).projection(Ellipsoid::WGS84);
        let (x, y) = tm.forward(-97.35 + 10.3 * s, 32.76 - 7.6 * s);
        let (i, j) = g.cell_at(x, y).unwrap();
        let (cx, cy) = g.cell_center(i, j);
        let (lon, lat) = tm.inverse(cx, cy);
        let (u, v) = ((lon + 97.35) / s, (32.76 - lat) / s);
        let expect = v * 100.0 + u; // z is linear in (u, v): bilinear is exact
        let got = m.map.z_support()[g.index(i, j)];
        assert!((f64::from(got) - expect).abs() < 1e-3, "{got} vs {expect}");
        assert!(m.info.cells_observed > 0 && m.info.cells_outside > 0);
    }
}
