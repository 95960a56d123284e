//! `vctp map from-las FILE --out REC.mcap`: a LAS/LAZ survey file fused into a map
//! (`mapper::survey`, `mapper::fusion`, docs/design.md §12) and written as a normal
//! recording of one `NEW_MAP` increment, which plays through the replayer and plans
//! with `vctp plan`.

use crate::common::{refuse_overwriting_inputs, MetresOrAuto};
use crate::map_output::write_new_map;
use crate::CommandError;
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};
use mapper::fusion::{FusionParams, StartFill, SurfaceParams};
use mapper::survey::{fuse_las, ClassTable, LasOptions, LengthUnit};
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;
use terrain::config_files::{load_catalogue, load_vehicle, MAX_CONFIG_BYTES};

/// Inputs with at least this many points get a progress bar (on a terminal).
const PROGRESS_MIN_POINTS: u64 = 2_000_000;

/// Arguments of `vctp map from-las`.
#[derive(ClapArgs)]
pub struct Args {
    /// The LAS (1.2–1.4) or LAZ file.
    pub file: PathBuf,
    /// The MCAP recording to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Grid resolution, m, or `auto`: the mean return spacing of the tile (about one
    /// return per cell), rounded to 0.1 m within [0.2, 2] m (docs/design.md §12.2).
    #[arg(long, default_value = "0.2", value_parser = MetresOrAuto::parser(0.01, 10.0))]
    pub resolution: MetresOrAuto,
    /// ASPRS class table TOML (default: the built-in config/las_classes.toml).
    #[arg(long)]
    pub classes: Option<PathBuf>,
    /// Surface catalogue the class table's surface names refer to (default: built-in).
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
    /// Length units of x, y and z, overriding the file's CRS: m, ft or us-ft
    /// (required when the file's units cannot be determined).
    #[arg(long, value_parser = LengthUnit::from_flag)]
    pub units: Option<LengthUnit>,
    /// Only points inside this rectangle of map metres (after the unit conversion):
    /// X0,Y0,W,H (lower-left corner, size); the grid is the rectangle. Without it
    /// the grid covers the kept points' own extent.
    #[arg(long, allow_hyphen_values = true, value_parser = mapper::crop::Crop::parse)]
    pub crop: Option<mapper::crop::Crop>,
    /// Map a tile whose z looks like height above ground (height-normalised),
    /// which is refused otherwise.
    #[arg(long)]
    pub allow_normalised: bool,
    /// Fewest returns for a cell to count as observed. Default 1: survey tiles are
    /// sparse (airborne lidar gives 1–10 returns per 0.2 m cell), unlike a scan.
    #[arg(long, default_value_t = 1, value_parser = ipc_types::bounds::bounded_u32(1, 1_000_000, "returns"))]
    pub min_points: u32,
    /// Fill the unobserved cells of a 3 m start patch at `X,Y` (map metres) with a
    /// gated local plane, flagged inferred (off by default).
    #[arg(long, allow_hyphen_values = true)]
    pub start_fill: Option<String>,
    /// Support model: `surface` (a TIN of ground returns read at cell centres, cells
    /// between returns inferred, returns above the body band not obstructing;
    /// docs/design.md §12.2) or `cell` (each cell's own returns only, as before).
    #[arg(long, default_value = "surface", value_parser = ["surface", "cell"])]
    pub support: String,
    /// Longest TIN edge interpolated across, m, or `auto`: three mean return
    /// spacings and at least three cells (a gap wider than it stays unobserved).
    #[arg(long, default_value = "auto", value_parser = MetresOrAuto::parser(0.0, 100.0))]
    pub fill_edge: MetresOrAuto,
    /// Vehicle TOML whose body height sets the body band: returns more than body
    /// height + 0.3 m above the support do not obstruct (default: the built-in
    /// vehicle, 2.3 m).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Body band, m, overriding the vehicle's.
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(0.05, 1000.0, "m"))]
    pub body_band: Option<f64>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// What `vctp map from-las` reports.
#[derive(Debug, Serialize)]
struct Report {
    file: String,
    out: String,
    las_version: String,
    point_format: u8,
    compressed: bool,
    units_horizontal: String,
    units_vertical: String,
    units_source: String,
    units_note: Option<String>,
    points_declared: u64,
    points_read: u64,
    points_used: u64,
    dropped_class: u64,
    dropped_withheld: u64,
    dropped_crop: u64,
    dropped_outside: u64,
    dropped_invalid: u64,
    per_class: Vec<ClassCount>,
    header_bounds_m: [f64; 6],
    points_extent_m: Option<[f64; 4]>,
    crop: Option<[f64; 4]>,
    notes: Vec<String>,
    /// Kept returns per m² of the covered area.
    density_per_m2: Option<f64>,
    /// `surface` or `cell`.
    support_model: String,
    /// Longest TIN edge used, m (surface model).
    fill_edge_m: Option<f64>,
    /// Body band used, m (surface model).
    body_band_m: Option<f64>,
    /// Returns above the body band (wires, canopy), not obstructing.
    overhead_returns: u64,
    /// What to change, if anything, for a map the planner can judge.
    advice: Option<String>,
    z_min_m: Option<f32>,
    z_max_m: Option<f32>,
    map: crate::map_info::MapSummary,
    seconds: f64,
    points_per_s: f64,
}

#[derive(Debug, Serialize)]
struct ClassCount {
    code: u8,
    name: String,
    points: u64,
}

fn parse_xy(s: &str) -> Result<(f64, f64), CommandError> {
    let bad = |source| CommandError::StartFill {
        value: s.to_string(),
        source,
    };
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| bad(Some(e)))?;
    let [x, y] = v[..] else {
        return Err(bad(None));
    };
    ipc_types::bounds::coord_m("--start-fill", x)?;
    ipc_types::bounds::coord_m("--start-fill", y)?;
    Ok((x, y))
}

fn load_classes(
    path: Option<&Path>,
    cat: &terrain::SurfaceCatalogue,
) -> Result<ClassTable, CommandError> {
    let Some(path) = path else {
        return Ok(ClassTable::builtin(cat)?);
    };
    let unreadable = |source| CommandError::ClassTableRead {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(unreadable)?;
    if !meta.is_file() || meta.len() > MAX_CONFIG_BYTES {
        return Err(CommandError::ClassTableFile {
            path: path.to_path_buf(),
        });
    }
    let text = std::fs::read_to_string(path).map_err(unreadable)?;
    ClassTable::from_toml(&text, cat).map_err(|source| CommandError::ClassTableParse {
        path: path.to_path_buf(),
        source,
    })
}

/// Runs `vctp map from-las`.
pub fn run(args: &Args) -> Result<(), CommandError> {
    refuse_overwriting_inputs(
        "--out",
        &args.out,
        &[
            args.file.as_path(),
            args.classes.as_deref().unwrap_or(Path::new("")),
            args.surfaces.as_deref().unwrap_or(Path::new("")),
        ],
    )?;
    let cat = load_catalogue(args.surfaces.as_deref())?;
    let classes = load_classes(args.classes.as_deref(), &cat)?;
    let start_fill = args
        .start_fill
        .as_deref()
        .map(parse_xy)
        .transpose()?
        .map(|(x, y)| StartFill::at(x, y));
    let vehicle = load_vehicle(args.vehicle.as_deref())?;
    let surface = (args.support == "surface").then(|| SurfaceParams {
        max_edge_m: match args.fill_edge {
            MetresOrAuto::Metres(m) => m,
            MetresOrAuto::Auto => SurfaceParams::default().max_edge_m,
        },
        body_band_m: args.body_band.unwrap_or_else(|| vehicle.body_band_m()),
    });
    let options = LasOptions {
        resolution_m: match args.resolution {
            MetresOrAuto::Metres(m) => m as f32,
            MetresOrAuto::Auto => 0.2,
        },
        resolution_auto: args.resolution == MetresOrAuto::Auto,
        fill_edge_auto: args.fill_edge == MetresOrAuto::Auto,
        units: args.units.clone(),
        crop: args.crop,
        allow_normalised: args.allow_normalised,
        fusion: FusionParams {
            min_points: args.min_points,
            start_fill,
            surface,
            ..FusionParams::default()
        },
        ..LasOptions::default()
    };
    let t0 = Instant::now();
    let mut bar: Option<ProgressBar> = None;
    let mut progress = |done: u64, total: u64| {
        if total < PROGRESS_MIN_POINTS || !std::io::stderr().is_terminal() {
            return;
        }
        let b = bar.get_or_insert_with(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template(
                    "{spinner} fusing {pos}/{len} points [{bar:40}] {per_sec} eta {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        });
        b.set_position(done);
    };
    let (fusion, info, counts) = fuse_las(&args.file, &options, &classes, &mut progress)?;
    if let Some(b) = bar.take() {
        b.finish_and_clear();
    }
    let seconds = t0.elapsed().as_secs_f64();
    let written = write_new_map(&args.out, fusion.snapshot(0), fusion.map(), &cat)?;
    let report = Report {
        file: args.file.display().to_string(),
        out: args.out.display().to_string(),
        las_version: info.version.clone(),
        point_format: info.point_format,
        compressed: info.compressed,
        units_horizontal: info.units.horizontal.to_string(),
        units_vertical: info.units.vertical.to_string(),
        units_source: info.units_source.clone(),
        units_note: info.file_units_note.clone(),
        points_declared: info.points_declared,
        points_read: counts.points_read,
        points_used: counts.points_used,
        dropped_class: counts.dropped_class,
        dropped_withheld: counts.dropped_withheld,
        dropped_crop: counts.dropped_crop,
        dropped_outside: counts.dropped_outside,
        dropped_invalid: counts.dropped_invalid,
        per_class: counts
            .per_class
            .iter()
            .map(|&(code, points)| ClassCount {
                code,
                name: classes.name_of(code).unwrap_or("unlisted").to_string(),
                points,
            })
            .collect(),
        header_bounds_m: info.bounds_m,
        points_extent_m: counts.extent_m,
        crop: args.crop.map(|c| [c.x0, c.y0, c.w, c.h]),
        notes: counts.notes.clone(),
        density_per_m2: counts.density_per_m2,
        support_model: args.support.clone(),
        fill_edge_m: fusion.params().surface.map(|sp| sp.max_edge_m),
        body_band_m: fusion.params().surface.map(|sp| sp.body_band_m),
        overhead_returns: counts.overhead,
        advice: advice(&counts, fusion.geometry().resolution_m, &written.summary),
        z_min_m: written.z_min_m,
        z_max_m: written.z_max_m,
        map: written.summary,
        seconds,
        points_per_s: counts.points_read as f64 / seconds.max(1e-9),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", to_text(&report));
    }
    Ok(())
}

/// Advice from the measured density and the map made (docs/design.md §12.2).
fn advice(
    counts: &mapper::survey::LasSummary,
    resolution_m: f32,
    map: &crate::map_info::MapSummary,
) -> Option<String> {
    let d = counts.density_per_m2?;
    let per_cell = d * f64::from(resolution_m).powi(2);
    let auto = mapper::survey::auto_resolution_m(d);
    if per_cell < 0.5 && (auto - resolution_m).abs() > 1e-3 {
        Some(format!(
            "{d:.2} returns/m² is {per_cell:.2} per {resolution_m} m cell: {:.0} % of the cells with support are interpolated; --resolution auto would choose {auto} m",
            100.0 * map.inferred_share
        ))
    } else {
        None
    }
}

fn to_text(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "read         {} (LAS {}, point format {}{})",
        r.file,
        r.las_version,
        r.point_format,
        if r.compressed { ", LAZ" } else { "" }
    );
    let _ = writeln!(
        s,
        "units        horizontal {}, vertical {} (from {})",
        r.units_horizontal, r.units_vertical, r.units_source
    );
    if let Some(note) = &r.units_note {
        let _ = writeln!(s, "             note: {note}");
    }
    for note in &r.notes {
        let _ = writeln!(s, "             note: {note}");
    }
    let dropped = r.dropped_class
        + r.dropped_withheld
        + r.dropped_crop
        + r.dropped_outside
        + r.dropped_invalid;
    let _ = writeln!(
        s,
        "points       {} read, {} fused, {} dropped ({} by class, {} withheld, {} outside the crop, {} outside the grid, {} invalid)",
        r.points_read, r.points_used, dropped, r.dropped_class, r.dropped_withheld, r.dropped_crop, r.dropped_outside, r.dropped_invalid
    );
    let b = &r.header_bounds_m;
    let _ = writeln!(
        s,
        "extent       header x {:.2}..{:.2}, y {:.2}..{:.2} m ({:.1} × {:.1} m)",
        b[0],
        b[3],
        b[1],
        b[4],
        b[3] - b[0],
        b[4] - b[1]
    );
    if let Some(e) = &r.points_extent_m {
        let _ = writeln!(
            s,
            "             points x {:.2}..{:.2}, y {:.2}..{:.2} m ({:.1} × {:.1} m){}",
            e[0],
            e[2],
            e[1],
            e[3],
            e[2] - e[0],
            e[3] - e[1],
            match &r.crop {
                Some(c) => format!(
                    "; grid = --crop {} × {} m at ({}, {})",
                    c[2], c[3], c[0], c[1]
                ),
                None => "; the grid covers the points".into(),
            }
        );
    }
    let classes: Vec<String> = r
        .per_class
        .iter()
        .map(|c| format!("{} {} ({})", c.points, c.name, c.code))
        .collect();
    let _ = writeln!(s, "classes      {}", classes.join(", "));
    let m = &r.map;
    let _ = writeln!(s, "{}", m.geometry.grid_line(2));
    if let (Some(lo), Some(hi)) = (r.z_min_m, r.z_max_m) {
        let _ = writeln!(
            s,
            "heights      {lo:.2} .. {hi:.2} m (lowest support .. highest return that can touch the vehicle)"
        );
    }
    let _ = writeln!(
        s,
        "cells        {} of {} observed ({:.1} %), {} with a surface, {} inferred",
        m.geometry_observed_cells,
        m.total_cells,
        100.0 * m.geometry_coverage,
        m.surface_observed_cells,
        m.inferred_cells
    );
    let surfaces: Vec<String> = m
        .surfaces
        .iter()
        .map(|b| format!("{} {} ({})", b.cells, b.name, b.id))
        .collect();
    let _ = writeln!(
        s,
        "surfaces     {}",
        if surfaces.is_empty() {
            "none".into()
        } else {
            surfaces.join(", ")
        }
    );
    let _ = writeln!(
        s,
        "obstructions {} cells stamped ({} flagged by obstruction classes)",
        m.obstruction_cells, m.flagged_obstruction_cells
    );
    let _ = writeln!(
        s,
        "time         {:.3} s ({:.0} points/s)",
        r.seconds, r.points_per_s
    );
    if let Some(d) = r.density_per_m2 {
        let _ = writeln!(s, "density      {d:.2} returns/m² over the covered area");
    }
    if let (Some(edge), Some(band)) = (r.fill_edge_m, r.body_band_m) {
        let _ = writeln!(
            s,
            "support      surface model: TIN edges up to {edge:.2} m, body band {band:.2} m, {} returns above it (overhead, not obstructing)",
            r.overhead_returns
        );
    }
    if let Some(a) = &r.advice {
        let _ = writeln!(s, "advice       {a}");
    }
    let _ = writeln!(s, "wrote        {}", r.out);
    s
}
