//! `vctp map info FILE.mcap`: what a recording contains, after validating it by
//! replaying every increment into a terrain map.

use clap::{Args, Subcommand};
use ipc_types::cell_flags;
use serde::Serialize;
use std::path::{Path, PathBuf};
use terrain::catalogue::vehicle_sinkage;
use terrain::config_files::{load_catalogue, load_vehicle};
use terrain::recording::{read_recording, validate, Recording, RecordingError};
use terrain::{SurfaceCatalogue, TerrainMap, VehicleParams};

/// Subcommands of `vctp map`.
#[derive(Subcommand)]
pub enum MapCommand {
    /// Print a recording's grid geometry, map ID, increments, time span, coverage,
    /// obstructions and surface histogram (after replaying it into a map).
    Info(InfoArgs),
    /// Fuse a LAS/LAZ survey file into a map recording (docs/design.md §12): CRS
    /// units honoured, ASPRS classes through a table, one NEW_MAP increment.
    FromLas(crate::map_from_las::Args),
    /// Resample a DEM (GeoTIFF or ESRI ASCII grid) onto a map recording
    /// (docs/design.md §12.1): CRS honoured, geographic grids projected to UTM, one
    /// NEW_MAP increment.
    FromDem(crate::map_from_dem::Args),
    /// Fuse a ROS 2 bag's point clouds (PointCloud2 + /tf) into a recording, one
    /// increment per scan.
    FromBag(crate::map_from_bag::Args),
}

/// Arguments of `vctp map info`.
#[derive(Args)]
pub struct InfoArgs {
    /// The MCAP recording.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Vehicle TOML file for the sinkage cost c per surface (default: the built-in
    /// Table II vehicle).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Surface catalogue TOML file (default: the built-in catalogue).
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
}

/// Runs a `vctp map` subcommand.
pub fn run(cmd: MapCommand) -> Result<(), crate::CommandError> {
    match cmd {
        MapCommand::Info(args) => info(&args)?,
        MapCommand::FromLas(args) => crate::map_from_las::run(&args)?,
        MapCommand::FromDem(args) => crate::map_from_dem::run(&args)?,
        MapCommand::FromBag(args) => crate::map_from_bag::run(args)?,
    }
    Ok(())
}

fn info(args: &InfoArgs) -> Result<(), crate::CommandError> {
    let vehicle = load_vehicle(args.vehicle.as_deref())?;
    let cat = load_catalogue(args.surfaces.as_deref())?;
    let summary = summarize_file(&args.file, &cat, &vehicle)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", summary.to_text());
    }
    Ok(())
}

/// Grid geometry of the final map.
#[derive(Debug, Serialize, PartialEq)]
pub struct GeometrySummary {
    /// Lower-left corner x, m.
    pub origin_x_m: f64,
    /// Lower-left corner y, m.
    pub origin_y_m: f64,
    /// Cell edge, m.
    pub resolution_m: f32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl GeometrySummary {
    /// The import reports' `grid` line: cells, resolution, extent (with `decimals`
    /// decimals) and origin.
    pub(crate) fn grid_line(&self, decimals: usize) -> String {
        format!(
            "grid         {} × {} cells @ {} m ({:.*} × {:.*} m), origin ({:.3}, {:.3}) m",
            self.width,
            self.height,
            self.resolution_m,
            decimals,
            f64::from(self.width) * f64::from(self.resolution_m),
            decimals,
            f64::from(self.height) * f64::from(self.resolution_m),
            self.origin_x_m,
            self.origin_y_m
        )
    }
}

/// One surface histogram bin.
#[derive(Debug, Serialize, PartialEq)]
pub struct SurfaceBin {
    /// Surface ID.
    pub id: u8,
    /// Catalogue name, or `unknown` if not catalogued.
    pub name: String,
    /// Cells with this observed surface (inferred cells excluded).
    pub cells: usize,
    /// Sinkage cost c of the surface for the vehicle (load-share-weighted over its
    /// contacts, Eq. 3); `None` if not catalogued.
    pub c: Option<f64>,
}

/// What `vctp map info` reports.
#[derive(Debug, Serialize, PartialEq)]
pub struct MapSummary {
    /// The file.
    pub file: String,
    /// Map identity (of the final map).
    pub map_id: u64,
    /// Grid geometry (of the final map).
    pub geometry: GeometrySummary,
    /// Number of increments.
    pub increments: usize,
    /// Cells written over all increments.
    pub cells_written: usize,
    /// First increment stamp, ns.
    pub first_stamp_ns: u64,
    /// Last increment stamp, ns.
    pub last_stamp_ns: u64,
    /// Last − first stamp, s.
    pub duration_s: f64,
    /// Cells of the grid.
    pub total_cells: usize,
    /// Cells with observed geometry, not inferred.
    pub geometry_observed_cells: usize,
    /// Cells with an observed surface, not inferred.
    pub surface_observed_cells: usize,
    /// Cells flagged inferred (excluded from coverage).
    pub inferred_cells: usize,
    /// `geometry_observed_cells / total_cells`.
    pub geometry_coverage: f64,
    /// `surface_observed_cells / total_cells`.
    pub surface_coverage: f64,
    /// Share of the cells with support (observed or inferred) whose support is
    /// inferred (interpolated between returns or a filled start patch).
    pub inferred_share: f64,
    /// Lowest and highest support height over the cells with support, m.
    pub support_range_m: Option<(f32, f32)>,
    /// Cells stamped as obstructions by the map model.
    pub obstruction_cells: usize,
    /// Cells the source flagged as obstructions.
    pub flagged_obstruction_cells: usize,
    /// Observed-surface histogram (inferred excluded), by ID, non-empty bins only.
    pub surfaces: Vec<SurfaceBin>,
    /// Scenario metadata, if any: family, variant, start (x, y, ψ°), goal (x, y).
    pub scenario: Option<String>,
}

/// Reads, validates and summarises a recording; errors name the file and increment.
pub fn summarize_file(
    path: &Path,
    cat: &SurfaceCatalogue,
    vehicle: &VehicleParams,
) -> Result<MapSummary, RecordingError> {
    let rec = read_recording(path)?;
    let map = validate(&rec).map_err(|e| e.in_file(path))?;
    Ok(summarize(
        &path.display().to_string(),
        &rec,
        &map,
        cat,
        vehicle,
    ))
}

/// Summarises a validated recording and its final map.
pub fn summarize(
    file: &str,
    rec: &Recording,
    map: &TerrainMap,
    cat: &SurfaceCatalogue,
    vehicle: &VehicleParams,
) -> MapSummary {
    let g = *map.geometry();
    let total_cells = g.len();
    let stamps = rec.increments.iter().map(|i| i.header.stamp_ns);
    let first_stamp_ns = stamps.clone().min().unwrap_or(0);
    let last_stamp_ns = stamps.max().unwrap_or(0);
    let mut geometry_observed_cells = 0;
    let mut surface_observed_cells = 0;
    let mut inferred_cells = 0;
    let mut flagged_obstruction_cells = 0;
    let mut histogram = [0usize; 256];
    let mut support_range_m: Option<(f32, f32)> = None;
    for (k, &flags) in map.flags().iter().enumerate() {
        if flags & cell_flags::GEOMETRY_OBSERVED != 0 {
            let z = map.z_support()[k];
            support_range_m =
                Some(support_range_m.map_or((z, z), |(lo, hi)| (lo.min(z), hi.max(z))));
        }
        if flags & cell_flags::OBSTRUCTION != 0 {
            flagged_obstruction_cells += 1;
        }
        if flags & cell_flags::INFERRED != 0 {
            inferred_cells += 1;
            continue;
        }
        if flags & cell_flags::GEOMETRY_OBSERVED != 0 {
            geometry_observed_cells += 1;
        }
        if flags & cell_flags::SURFACE_OBSERVED != 0 {
            surface_observed_cells += 1;
            histogram[map.surface()[k] as usize] += 1;
        }
    }
    let surfaces = histogram
        .iter()
        .enumerate()
        .filter(|(_, &n)| n > 0)
        .map(|(id, &cells)| {
            let surface = cat.get(id as u8);
            SurfaceBin {
                id: id as u8,
                name: surface.map_or_else(|| "unknown".to_string(), |s| s.name.clone()),
                cells,
                c: surface.map(|s| vehicle_sinkage(s, vehicle).c),
            }
        })
        .collect();
    let fraction = |n: usize| n as f64 / total_cells.max(1) as f64;
    MapSummary {
        file: file.to_string(),
        map_id: map.map_id(),
        geometry: GeometrySummary {
            origin_x_m: g.origin_x_m,
            origin_y_m: g.origin_y_m,
            resolution_m: g.resolution_m,
            width: g.width,
            height: g.height,
        },
        increments: rec.increments.len(),
        cells_written: rec.increments.iter().map(|i| i.cells.len()).sum(),
        first_stamp_ns,
        last_stamp_ns,
        duration_s: (last_stamp_ns - first_stamp_ns) as f64 * 1e-9,
        total_cells,
        geometry_observed_cells,
        surface_observed_cells,
        inferred_cells,
        geometry_coverage: fraction(geometry_observed_cells),
        surface_coverage: fraction(surface_observed_cells),
        inferred_share: inferred_cells as f64
            / (inferred_cells + geometry_observed_cells).max(1) as f64,
        support_range_m,
        obstruction_cells: map.obstruction().iter().filter(|&&o| o).count(),
        flagged_obstruction_cells,
        surfaces,
        scenario: rec.scenario.as_ref().map(|s| {
            format!(
                "{} variant {}: start ({}, {}) m, ψ {}°; goal ({}, {}) m",
                // File content: control characters (ANSI escapes, newlines) escaped.
                s.family.escape_debug(),
                s.variant,
                s.start_x_m,
                s.start_y_m,
                s.start_psi_deg,
                s.goal_x_m,
                s.goal_y_m
            )
        }),
    }
}

impl MapSummary {
    /// The human-readable report.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let g = &self.geometry;
        let pct = |x: f64| 100.0 * x;
        let mut s = String::new();
        let _ = writeln!(s, "file:         {}", self.file);
        let _ = writeln!(s, "map id:       {} ({:#x})", self.map_id, self.map_id);
        let _ = writeln!(
            s,
            "grid:         {} × {} cells @ {} m, origin ({}, {}) m, extent {:.2} × {:.2} m",
            g.width,
            g.height,
            g.resolution_m,
            g.origin_x_m,
            g.origin_y_m,
            f64::from(g.width) * f64::from(g.resolution_m),
            f64::from(g.height) * f64::from(g.resolution_m)
        );
        let _ = writeln!(
            s,
            "increments:   {} ({} cells written)",
            self.increments, self.cells_written
        );
        let _ = writeln!(
            s,
            "time span:    {} .. {} ns ({:.3} s)",
            self.first_stamp_ns, self.last_stamp_ns, self.duration_s
        );
        let _ = writeln!(
            s,
            "scenario:     {}",
            self.scenario.as_deref().unwrap_or("none")
        );
        let _ = writeln!(
            s,
            "coverage:     geometry {}/{} cells ({:.1} %), surface {}/{} cells ({:.1} %); {} inferred cells excluded",
            self.geometry_observed_cells,
            self.total_cells,
            pct(self.geometry_coverage),
            self.surface_observed_cells,
            self.total_cells,
            pct(self.surface_coverage),
            self.inferred_cells
        );
        if let Some((lo, hi)) = self.support_range_m {
            let _ = writeln!(
                s,
                "support:      heights {lo:.2} .. {hi:.2} m; {:.1} % of the cells with support inferred (interpolated, not measured)",
                pct(self.inferred_share)
            );
        }
        let _ = writeln!(
            s,
            "obstructions: {} cells stamped ({} flagged by the source)",
            self.obstruction_cells, self.flagged_obstruction_cells
        );
        let _ = writeln!(
            s,
            "surfaces (observed, inferred excluded; c = sinkage cost for the vehicle):"
        );
        if self.surfaces.is_empty() {
            let _ = writeln!(s, "  none");
        }
        for b in &self.surfaces {
            let share = b.cells as f64 / self.surface_observed_cells.max(1) as f64;
            let c =
                b.c.map_or_else(|| "c -".to_string(), |c| format!("c {c:.3}"));
            let _ = writeln!(
                s,
                "  {:>3} {:<20} {:>9} cells {:>6.1} %  {}",
                b.id,
                b.name,
                b.cells,
                pct(share),
                c
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use ipc_types::{increment_flags, MapCell, MapIncrementHeader};
    use terrain::Increment;

    fn rec() -> Recording {
        let header = |flags, stamp_ns, i0, w, h| MapIncrementHeader {
            schema_version: 1,
            flags,
            seq: 1,
            stamp_ns,
            map_id: 9,
            resolution_m: 0.5,
            width: 4,
            height: 2,
            patch_i0: i0,
            patch_w: w,
            patch_h: h,
            ..Default::default()
        };
        let ground = |surface: u8, flags: u8| MapCell {
            z_support_m: 0.0,
            z_upper_m: f32::NAN,
            confidence: 0.9,
            surface,
            flags,
            reserved: 0,
        };
        let g = cell_flags::GEOMETRY_OBSERVED;
        let gs = g | cell_flags::SURFACE_OBSERVED;
        let mut first = vec![MapCell::UNOBSERVED; 8];
        first[0] = ground(5, gs | cell_flags::INFERRED);
        first[1] = ground(5, gs);
        first[2] = ground(0, g);
        // A 1 m step at cell 3 → stamped obstruction (and its neighbours).
        first[3] = MapCell {
            z_support_m: 1.0,
            ..ground(1, gs)
        };
        first[4] = ground(200, gs);
        let second = vec![ground(1, gs)];
        Recording {
            increments: vec![
                Increment {
                    header: header(increment_flags::NEW_MAP, 1_000, 0, 4, 2),
                    cells: first,
                },
                Increment {
                    header: header(0, 2_501_000, 1, 1, 1),
                    cells: second,
                },
            ],
            scenario: None,
        }
    }

    #[test]
    fn summary_counts_coverage_obstructions_and_surfaces() {
        let rec = rec();
        let map = validate(&rec).unwrap();
        let s = summarize(
            "x.mcap",
            &rec,
            &map,
            &SurfaceCatalogue::builtin(),
            &VehicleParams::default(),
        );
        assert_eq!(
            (s.map_id, s.increments, s.cells_written, s.total_cells),
            (9, 2, 9, 8)
        );
        assert_eq!((s.first_stamp_ns, s.last_stamp_ns), (1_000, 2_501_000));
        assert!((s.duration_s - 0.0025).abs() < 1e-12);
        // Cells 1 (now pavement), 2, 3, 4 observed; cell 0 is inferred.
        assert_eq!(
            (
                s.geometry_observed_cells,
                s.surface_observed_cells,
                s.inferred_cells
            ),
            (4, 3, 1)
        );
        assert!((s.geometry_coverage - 0.5).abs() < 1e-12);
        let bins: Vec<_> = s
            .surfaces
            .iter()
            .map(|b| (b.id, b.name.as_str(), b.cells))
            .collect();
        assert_eq!(bins, vec![(1, "pavement", 2), (200, "unknown", 1)]);
        let costs: Vec<_> = s.surfaces.iter().map(|b| b.c).collect();
        assert_eq!(costs, vec![Some(0.0), None]);
        assert!(s.obstruction_cells >= 1);
        assert_eq!(s.flagged_obstruction_cells, 0);
        let text = s.to_text();
        assert!(
            text.contains("4 × 2 cells @ 0.5 m")
                && text.contains("pavement")
                && text.contains("c 0.000")
                && text.contains("c -"),
            "{text}"
        );
    }
}
