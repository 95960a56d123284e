//! `vctp bench …`: the performance benchmarks of docs/design.md §10 (medians, a human table
//! and one machine-readable JSON line). Each benchmark is a subcommand of
//! [`BenchCmd`]; this file holds the field benchmark.

use anyhow::Result;
use clap::{Args, Subcommand};
use costd::{Compiler, Method};
use ipc_types::{MapCell, MapIncrementHeader};
use mapper::scenario::{self, Family};
use mapper::{MapParams, SurfaceCatalogue, TerrainMap, VehicleParams};
use serde::Serialize;
use std::time::Instant;

/// Benchmarks of `vctp bench`.
#[derive(Subcommand)]
pub enum BenchCmd {
    /// Query-field compilation: full field on the 200 × 120 sim map and selective
    /// update after a 2 × 2 m changed patch (bars: ≤ 15 ms, ≤ 1 ms and ≤ 1/20 of full).
    Field(FieldArgs),
    /// Planning: full plan on the 40 × 24 m sim map and D* Lite repair after a
    /// 2 × 2 m change versus a fresh A* (bars: ≤ 100 ms, ≤ 1/10 of A*).
    Plan(super::bench_plan::Args),
    /// Point-cloud fusion: synthetic OS1-128 scans (131 072 returns) onto a 100 × 100 m
    /// grid; points/s against the 1.31 M points/s of an OS1-128 at 10 Hz.
    Fusion(super::bench_fusion::Args),
}

/// Runs a `vctp bench` subcommand.
pub fn run(cmd: BenchCmd) -> Result<()> {
    match cmd {
        BenchCmd::Field(args) => field(&args),
        BenchCmd::Plan(args) => super::bench_plan::run(&args),
        BenchCmd::Fusion(args) => super::bench_fusion::run(&args),
    }
}

/// Arguments of `vctp bench field`.
#[derive(Args)]
pub struct FieldArgs {
    /// Print only the JSON line.
    #[arg(long)]
    pub json: bool,
    /// Scenario family whose variant 0 provides the map.
    #[arg(long, default_value = "cross-slope")]
    pub family: String,
    /// Method (Table I).
    #[arg(long, default_value = "vctp")]
    pub method: Method,
    /// Policy (built-in name or TOML path).
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Repetitions per figure (the median is reported).
    #[arg(long, default_value_t = 31, value_parser = ipc_types::bounds::bounded_usize(1, 10_000, "repetitions"))]
    pub reps: usize,
}

/// Machine description for benchmark reports.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// Available parallelism (nproc).
    pub nproc: usize,
    /// CPU model from /proc/cpuinfo.
    pub cpu: String,
}

impl Machine {
    /// This machine.
    pub fn detect() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| {
                t.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|s| s.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        Self {
            nproc: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu,
        }
    }
}

/// Median of durations in ms (nearest rank, `ipc_types::stats`: the lower
/// middle value of an even count).
pub fn median_ms(v: Vec<f64>) -> f64 {
    ipc_types::stats::percentile(&v, 0.5)
}

#[derive(Serialize)]
struct FieldReport {
    bench: &'static str,
    machine: Machine,
    map: String,
    cells: usize,
    method: String,
    policy: String,
    threads: usize,
    reps: usize,
    full_ms: f64,
    full_ms_min: f64,
    selective_ms: f64,
    selective_ms_min: f64,
    selective_over_full: f64,
    recomputed_fraction: f64,
    recomputed_pairs: u64,
    selective_equals_full: bool,
    bar_full_ms: f64,
    bar_selective_ms: f64,
    bar_selective_over_full: f64,
    pass: bool,
}

/// Worker threads of the (global) pool: `RAYON_NUM_THREADS` or all cores.
fn worker_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| Machine::detect().nproc)
}

fn field(args: &FieldArgs) -> Result<()> {
    let threads = worker_threads();
    let family: Family = args.family.parse()?;
    let sc = scenario::generate(family, 0)?;
    let g = scenario::geometry();
    let mut map = TerrainMap::new(g, family.map_id(0), MapParams::default())?;
    for inc in &sc.increments {
        map.apply(&inc.header, &inc.cells)?;
    }
    let policy = super::common::load_policy(&args.policy)?;
    let mut compiler = Compiler::new(
        &VehicleParams::default(),
        &policy,
        args.method,
        &SurfaceCatalogue::builtin(),
        g.resolution_m,
    )?;
    let reps = args.reps.max(1);
    // Full rebuild.
    let mut field = compiler.full(&map)?;
    let mut full = Vec::with_capacity(reps);
    for _ in 0..reps {
        let t = Instant::now();
        compiler.rebuild(&map, &mut field)?;
        full.push(t.elapsed().as_secs_f64() * 1e3);
    }
    // Selective update of a 2 × 2 m patch at the map centre, alternating between a
    // raised and the original version so that every update changes the map.
    let (pw, ph) = (
        (2.0 / g.resolution_m).round() as u32,
        (2.0 / g.resolution_m).round() as u32,
    );
    let (i0, j0) = (g.width / 2 - pw / 2, g.height / 2 - ph / 2);
    let original: Vec<MapCell> = (j0..j0 + ph)
        .flat_map(|j| (i0..i0 + pw).map(move |i| (i, j)))
        .map(|(i, j)| map.cell(g.index(i, j)))
        .collect();
    let raised: Vec<MapCell> = original
        .iter()
        .map(|c| MapCell {
            z_support_m: c.z_support_m + 0.12,
            z_upper_m: c.z_upper_m + 0.12,
            ..*c
        })
        .collect();
    let header = MapIncrementHeader {
        patch_i0: i0,
        patch_j0: j0,
        patch_w: pw,
        patch_h: ph,
        ..map.header_template()
    };
    let mut selective = Vec::with_capacity(reps);
    let (mut pairs, mut fraction) = (0u64, 0.0f64);
    for k in 0..reps + 1 {
        let cells = if k % 2 == 0 { &raised } else { &original };
        let changes = map.apply(&header, cells)?;
        let t = Instant::now();
        let stats = compiler.update(&map, &changes, &mut field)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        if k > 0 {
            selective.push(ms); // the first update warms the scratch buffers
        }
        pairs = stats.recomputed_pairs;
        fraction = stats.fraction();
    }
    let equal = field.bit_equal(&compiler.full(&map)?);
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let (full_ms_min, selective_ms_min) = (min(&full), min(&selective));
    let full_ms = median_ms(full);
    let selective_ms = median_ms(selective);
    let ratio = selective_ms / full_ms;
    let (bar_full, bar_sel, bar_ratio) = (15.0, 1.0, 1.0 / 20.0);
    let report = FieldReport {
        bench: "field",
        machine: Machine::detect(),
        map: format!("{} variant 0 ({}×{} cells)", family, g.width, g.height),
        cells: g.len(),
        method: args.method.to_string(),
        policy: policy.name.clone(),
        threads,
        reps,
        full_ms,
        full_ms_min,
        selective_ms,
        selective_ms_min,
        selective_over_full: ratio,
        recomputed_fraction: fraction,
        recomputed_pairs: pairs,
        selective_equals_full: equal,
        bar_full_ms: bar_full,
        bar_selective_ms: bar_sel,
        bar_selective_over_full: bar_ratio,
        pass: equal && full_ms <= bar_full && selective_ms <= bar_sel && ratio <= bar_ratio,
    };
    if !args.json {
        let ok = |b: bool| if b { "ok" } else { "MISSED" };
        println!(
            "field benchmark: {}, method {}, policy {}, {} threads, median of {} ({} × {})",
            report.map,
            report.method,
            report.policy,
            threads,
            reps,
            report.machine.nproc,
            report.machine.cpu
        );
        println!(
            "{:<34} {:>10} {:>10} {:>10}  status",
            "figure", "median", "min", "bar"
        );
        println!(
            "{:<34} {:>7.3} ms {:>7.3} ms {:>7.1} ms  {}",
            "full field (8 headings)",
            full_ms,
            full_ms_min,
            bar_full,
            ok(full_ms <= bar_full)
        );
        println!(
            "{:<34} {:>7.3} ms {:>7.3} ms {:>7.1} ms  {}",
            "selective update, 2 × 2 m patch",
            selective_ms,
            selective_ms_min,
            bar_sel,
            ok(selective_ms <= bar_sel)
        );
        println!(
            "{:<34} {:>10.4} {:>10} {:>10.4}  {}",
            "selective / full",
            ratio,
            "",
            bar_ratio,
            ok(ratio <= bar_ratio)
        );
        println!(
            "{:<34} {:>10.4} ({} pairs)",
            "recomputed fraction", fraction, pairs
        );
        println!(
            "{:<34} {:>10}",
            "selective == full (bit-identical)",
            if equal { "yes" } else { "NO" }
        );
    }
    println!("{}", serde_json::to_string(&report)?);
    if !equal {
        anyhow::bail!("selective update differs from the full rebuild");
    }
    Ok(())
}
