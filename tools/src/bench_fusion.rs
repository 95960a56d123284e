//! `vctp bench fusion`: point-cloud fusion throughput (docs/design.md §12) on
//! synthetic OS1-128-like scans (128 rings × 1024 azimuths = 131 072 returns per
//! scan, 10 Hz would be 1.31 M points/s) from a sensor driving across a
//! 100 × 100 m grid at 0.2 m; a median and the points/s over all scans.

use super::bench::{median_ms, Machine};
use anyhow::Result;
use clap::Args as ClapArgs;
use mapper::fusion::{Fusion, FusionParams, Point, PointLabel, PublishDeadband, SurfaceParams};
use serde::Serialize;
use std::time::Instant;
use terrain::scenario::{surface_ids, SplitMix64};
use terrain::GridGeometry;

/// Returns per second of an Ouster OS1-128 at 10 Hz (128 × 1024 × 10).
pub(crate) const OS1_128_POINTS_PER_S: f64 = 1_310_720.0;

/// Arguments of `vctp bench fusion`.
#[derive(ClapArgs)]
pub struct Args {
    /// Print only the JSON line.
    #[arg(long)]
    pub json: bool,
    /// Scans to fuse (each 131 072 returns).
    #[arg(long, default_value_t = 40, value_parser = ipc_types::bounds::bounded_usize(1, 10_000, "scans"))]
    pub scans: usize,
    /// Through the real live mapper process instead (`vctp mapper --points`, fed on
    /// `vctp/sensor/points`): scan → increment latency and lock-step points/s.
    #[arg(long)]
    pub live: bool,
    /// Support model: `surface` (what the live mapper runs: the TIN support
    /// surface, docs/design.md §12.2, and the live publish deadband) or `cell`
    /// (per-cell support, exact publishing).
    #[arg(long, default_value = "surface", value_parser = ["surface", "cell"])]
    pub support: String,
}

#[derive(Serialize)]
struct Report {
    bench: &'static str,
    machine: Machine,
    threads: usize,
    support: String,
    grid: String,
    scans: usize,
    points_per_scan: usize,
    scan_ms_median: f64,
    scan_ms_max: f64,
    points_per_s: f64,
    target_points_per_s: f64,
    fraction_of_target: f64,
    cells_changed_per_scan_median: f64,
    increment_cells_per_scan_median: f64,
}

/// One synthetic scan from a sensor at (sx, sy), 1.8 m above a gently sloped ground
/// with a 2 m wall ring 25 m out: downward rays hit the ground (labelled by side),
/// upward rays the wall (obstruction evidence).
pub(crate) fn scan(sx: f64, sy: f64, rng: &mut SplitMix64) -> Vec<Point> {
    let ground = |x: f64, y: f64| 0.02 * x + 0.01 * y;
    let h = 1.8;
    let mut out = Vec::with_capacity(128 * 1024);
    for ring in 0..128 {
        let el = (-22.5 + 45.0 * f64::from(ring) / 127.0).to_radians();
        for az in 0..1024 {
            let a = std::f64::consts::TAU * f64::from(az) / 1024.0;
            let (c, s) = (a.cos(), a.sin());
            let noise = rng.uniform(-0.01, 0.01);
            let p = if el < -0.02 {
                let r = (h / (-el).tan()).min(45.0);
                let (x, y) = (sx + r * c, sy + r * s);
                let label = if x < 50.0 {
                    surface_ids::GRASS
                } else {
                    surface_ids::DIRT
                };
                Point::labelled(x, y, ground(x, y) + noise, PointLabel::Surface(label))
            } else {
                let r = 25.0;
                let (x, y) = (sx + r * c, sy + r * s);
                let z = (ground(sx, sy) + h + r * el.tan()).min(ground(x, y) + 2.0);
                Point::labelled(x, y, z + noise, PointLabel::Obstruction)
            };
            out.push(p);
        }
    }
    out
}

/// Runs `vctp bench fusion`.
pub(crate) fn run(args: &Args) -> Result<()> {
    if args.live {
        return super::bench_fusion_live::run(args.scans, args.json);
    }
    let g = GridGeometry::new(0.0, 0.0, 0.2, 500, 500)?;
    let mut params = FusionParams::default();
    if args.support == "surface" {
        params.surface = Some(SurfaceParams::default());
        params.publish_deadband = PublishDeadband::LIVE;
    }
    let mut fusion = Fusion::new(g, 1, params)?;
    let mut rng = SplitMix64::new(42);
    // The sensor drives along y = 50 from x = 30 at 1 m per scan.
    let scans: Vec<Vec<Point>> = (0..args.scans)
        .map(|k| scan(30.0 + (k % 40) as f64, 50.0, &mut rng))
        .collect();
    let per_scan = scans.first().map_or(0, Vec::len);
    let (mut times, mut changed, mut patch) = (Vec::new(), Vec::new(), Vec::new());
    let t_all = Instant::now();
    for (k, pts) in scans.iter().enumerate() {
        let t = Instant::now();
        let out = fusion.add_batch(pts, k as u64 * 100_000_000)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
        changed.push(out.changes.cells.len() as f64);
        patch.push(out.increment.map_or(0.0, |i| i.cells.len() as f64));
    }
    let total_s = t_all.elapsed().as_secs_f64();
    let points_per_s = (per_scan * args.scans) as f64 / total_s.max(1e-9);
    let report = Report {
        bench: "fusion",
        machine: Machine::detect(),
        threads: rayon::current_num_threads(),
        support: args.support.clone(),
        grid: format!("{}×{} cells @ {} m", g.width, g.height, g.resolution_m),
        scans: args.scans,
        points_per_scan: per_scan,
        scan_ms_max: times.iter().copied().fold(0.0, f64::max),
        scan_ms_median: median_ms(times),
        points_per_s,
        target_points_per_s: OS1_128_POINTS_PER_S,
        fraction_of_target: points_per_s / OS1_128_POINTS_PER_S,
        cells_changed_per_scan_median: ipc_types::stats::percentile(&changed, 0.5),
        increment_cells_per_scan_median: ipc_types::stats::percentile(&patch, 0.5),
    };
    if !args.json {
        println!(
            "fusion benchmark ({} threads, {} support, {})",
            report.threads, report.support, report.machine.cpu
        );
        println!(
            "  {} scans × {} returns onto {}",
            report.scans, report.points_per_scan, report.grid
        );
        println!(
            "  scan: median {:.2} ms, max {:.2} ms; {:.0} changed cells, {:.0}-cell increment (medians)",
            report.scan_ms_median,
            report.scan_ms_max,
            report.cells_changed_per_scan_median,
            report.increment_cells_per_scan_median
        );
        println!(
            "  throughput {:.2} M points/s = {:.2} × an OS1-128 at 10 Hz (1.31 M points/s)",
            report.points_per_s / 1e6,
            report.fraction_of_target
        );
    }
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
