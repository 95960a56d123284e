//! `vctp map from-dem FILE.tif|.asc --out REC.mcap`: a gridded elevation model
//! (GeoTIFF or ESRI ASCII grid, `mapper::dem`, docs/design.md §12.1) resampled onto
//! a map and written as a normal recording of one `NEW_MAP` increment, like
//! `vctp map from-las`.

use crate::common::refuse_overwriting_inputs;
use crate::map_output::write_new_map;
use clap::Args as ClapArgs;
use mapper::crop::Crop;
use mapper::dem::{build_map, read_dem, DemOptions, DemUnits};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;
use terrain::config_files::load_catalogue;

/// Arguments of `vctp map from-dem`.
#[derive(ClapArgs)]
pub struct Args {
    /// The DEM: a GeoTIFF (.tif) or an ESRI ASCII grid (.asc, with an optional .prj
    /// beside it).
    pub file: PathBuf,
    /// The MCAP recording to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Map resolution, m (default: 1 m, or the DEM's post spacing if finer; coarser
    /// only where 1 m cells would exceed 4 Mi cells; within the map's 0.01–10 m).
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(0.01, 10.0, "m"))]
    pub resolution: Option<f64>,
    /// Only this rectangle of map metres: X0,Y0,W,H (lower-left corner, size; for a
    /// geographic DEM in its UTM zone's metres).
    #[arg(long, allow_hyphen_values = true, value_parser = Crop::parse)]
    pub crop: Option<Crop>,
    /// Units of the DEM's coordinates and heights, overriding its CRS: m, ft, us-ft,
    /// or deg (WGS 84 longitude/latitude, heights in metres). Required when the file
    /// states no CRS.
    #[arg(long, value_parser = DemUnits::from_flag)]
    pub units: Option<DemUnits>,
    /// Surface catalogue TOML for the summary (default: built-in).
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// What `vctp map from-dem` reports.
#[derive(Debug, Serialize)]
struct Report {
    file: String,
    out: String,
    format: String,
    posts: [u32; 2],
    nodata_posts: usize,
    crs: String,
    frame: String,
    units_horizontal: String,
    units_vertical: String,
    spacing_m: [f64; 2],
    resolution_m: f64,
    height_confidence: f64,
    dem_bounds_m: [f64; 4],
    cells_observed: usize,
    cells_nodata: usize,
    cells_outside: usize,
    notes: Vec<String>,
    z_min_m: Option<f32>,
    z_max_m: Option<f32>,
    map: crate::map_info::MapSummary,
    seconds: f64,
}

/// Runs `vctp map from-dem`.
pub fn run(args: &Args) -> Result<(), crate::CommandError> {
    let prj = args.file.with_extension("prj");
    refuse_overwriting_inputs(
        "--out",
        &args.out,
        &[
            args.file.as_path(),
            prj.as_path(),
            args.surfaces.as_deref().unwrap_or(Path::new("")),
        ],
    )?;
    let cat = load_catalogue(args.surfaces.as_deref())?;
    let t0 = Instant::now();
    let dem = read_dem(&args.file)?;
    let options = DemOptions {
        resolution_m: args.resolution,
        resample_fine: true,
        crop: args.crop,
        units: args.units.clone(),
        ..DemOptions::default()
    };
    let built = build_map(&dem, &options).map_err(|kind| mapper::dem::DemFileError {
        file: args.file.clone(),
        kind,
    })?;
    drop(dem);
    let seconds = t0.elapsed().as_secs_f64();
    let info = built.info;
    let written = write_new_map(&args.out, built.increment, &built.map, &cat)?;
    let report = Report {
        file: args.file.display().to_string(),
        out: args.out.display().to_string(),
        format: info.format,
        posts: [info.posts.0, info.posts.1],
        nodata_posts: info.nodata_posts,
        crs: info.crs,
        frame: info.frame,
        units_horizontal: info.units_horizontal,
        units_vertical: info.units_vertical,
        spacing_m: [info.spacing_m.0, info.spacing_m.1],
        resolution_m: info.resolution_m,
        height_confidence: info.height_confidence,
        dem_bounds_m: info.bounds_m,
        cells_observed: info.cells_observed,
        cells_nodata: info.cells_nodata,
        cells_outside: info.cells_outside,
        notes: info.notes,
        z_min_m: written.z_min_m,
        z_max_m: written.z_max_m,
        map: written.summary,
        seconds,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", to_text(&report));
    }
    Ok(())
}

fn to_text(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "read         {} ({}, {} × {} posts, {} NODATA)",
        r.file, r.format, r.posts[0], r.posts[1], r.nodata_posts
    );
    let _ = writeln!(
        s,
        "crs          {}; x/y in {}, z in {}",
        r.crs, r.units_horizontal, r.units_vertical
    );
    let _ = writeln!(s, "frame        {}", r.frame);
    let _ = writeln!(
        s,
        "posts        {:.2} × {:.2} m apart; DEM area x {:.1}..{:.1}, y {:.1}..{:.1} m",
        r.spacing_m[0],
        r.spacing_m[1],
        r.dem_bounds_m[0],
        r.dem_bounds_m[2],
        r.dem_bounds_m[1],
        r.dem_bounds_m[3]
    );
    for n in &r.notes {
        let _ = writeln!(s, "             note: {n}");
    }
    let _ = writeln!(s, "{}", r.map.geometry.grid_line(1));
    if let (Some(lo), Some(hi)) = (r.z_min_m, r.z_max_m) {
        let _ = writeln!(s, "heights      {lo:.2} .. {hi:.2} m");
    }
    let _ = writeln!(
        s,
        "cells        {} observed ({:.1} %), {} unobserved at NODATA, {} outside the DEM; \
         height confidence {:.3} (share of cells a post measures)",
        r.cells_observed,
        100.0 * r.map.geometry_coverage,
        r.cells_nodata,
        r.cells_outside,
        r.height_confidence
    );
    let _ = writeln!(
        s,
        "obstructions {} cells stamped (support steps above the map's 0.30 m)",
        r.map.obstruction_cells
    );
    let _ = writeln!(s, "time         {:.3} s", r.seconds);
    let _ = writeln!(s, "wrote        {}", r.out);
    s
}
