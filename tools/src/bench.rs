//! `vctp bench …`: the performance benchmarks of docs/design.md §10 (medians, a human table
//! and one machine-readable JSON line). Each benchmark is a subcommand of
//! [`BenchCmd`]; this file holds the field benchmark.

use super::bench_field::{measure_run, RebuildRun};
use anyhow::Result;
use clap::{Args, Subcommand};
use costd::Method;
use serde::Serialize;
use terrain::scenario::{self, Family};
use terrain::{MapParams, TerrainMap};

/// Benchmarks of `vctp bench`.
#[derive(Subcommand)]
pub enum BenchCmd {
    /// Query-field compilation: full field on the 200 × 120 sim map and selective
    /// update after a 2 × 2 m changed patch (bars: ≤ 15 ms, ≤ 1 ms and ≤ 1/20 of full).
    Field(FieldArgs),
    /// Planning: full plan on the 40 × 24 m sim map and D* Lite repair after a
    /// 2 × 2 m change versus a fresh A* (bars: ≤ 100 ms, ≤ 1/10 of A*).
    Plan(super::bench_plan::Args),
    /// Growth with map size: the field on rough-terrain maps of 40, 100 and 200 m
    /// (and 0.1/0.2/0.4 m cells): time and heap bytes per cell-heading pair.
    Scale(super::bench_scale::Args),
    /// Point-cloud fusion: synthetic OS1-128 scans (131 072 returns) onto a 100 × 100 m
    /// grid; points/s against the 1.31 M points/s of an OS1-128 at 10 Hz.
    Fusion(super::bench_fusion::Args),
    /// IPC latency per message, iceoryx2 against a copying Unix-socket transport
    /// (`--compare uds`), per payload size (bar: ≤ 50 µs p99).
    Ipc(super::bench_ipc::Args),
}

/// Runs a `vctp bench` subcommand.
pub fn run(cmd: BenchCmd) -> Result<()> {
    match cmd {
        BenchCmd::Field(args) => field(&args),
        BenchCmd::Plan(args) => super::bench_plan::run(&args),
        BenchCmd::Scale(args) => super::bench_scale::run(&args),
        BenchCmd::Fusion(args) => super::bench_fusion::run(&args),
        BenchCmd::Ipc(args) => super::bench_ipc::run(&args),
    }
}

/// Arguments of `vctp bench field`.
#[derive(Args)]
pub struct FieldArgs {
    /// Print only the JSON line.
    #[arg(long)]
    pub json: bool,
    /// Scenario family whose variant 0 provides the map (unless `--map`).
    #[arg(long, default_value = "cross-slope")]
    pub family: String,
    /// Benchmark on the final map of this MCAP recording instead (any size; the
    /// full-field bar is 15 ms or 320 ns per cell, whichever is larger).
    #[arg(long)]
    pub map: Option<std::path::PathBuf>,
    /// Kernel instruction set: auto (the best this CPU has), scalar, avx2.
    #[arg(long, default_value = "auto")]
    pub simd: costd::SimdLevel,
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
    #[serde(flatten)]
    run: RebuildRun,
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
pub fn worker_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| Machine::detect().nproc)
}

/// The full-field bar for a map of `cells` cells, ms: docs/design.md §10's 15 ms on
/// the 24k-cell sim map, and issue 12's 80 ms at 250k cells scaled linearly
/// (320 ns per cell) for larger maps.
pub fn bar_full_ms(cells: usize) -> f64 {
    (80.0 * cells as f64 / 250_000.0).max(15.0)
}

/// The map of `vctp bench field`: a recording's final map or a scenario's variant 0,
/// with its description.
fn bench_map(args: &FieldArgs) -> Result<(TerrainMap, String)> {
    let (map, _, name) = load_map(args.map.as_deref(), &args.family)?;
    Ok((map, name))
}

/// A benchmark's map: `map`'s final map, else variant 0 of `family`; with the
/// scenario record and a name for the report.
pub(crate) fn load_map(
    map: Option<&std::path::Path>,
    family: &str,
) -> Result<(TerrainMap, Option<terrain::ScenarioInfo>, String)> {
    if let Some(path) = map {
        let (map, info) = offline::common::final_map(path)?;
        let g = map.geometry();
        let name = format!("{} ({}×{} cells)", path.display(), g.width, g.height);
        return Ok((map, info, name));
    }
    let family: Family = family.parse()?;
    let sc = scenario::generate(family, 0)?;
    let g = scenario::geometry();
    let mut map = TerrainMap::new(g, family.map_id(0), MapParams::default())?;
    for inc in &sc.increments {
        map.apply(&inc.header, &inc.cells)?;
    }
    let name = format!("{} variant 0 ({}×{} cells)", family, g.width, g.height);
    Ok((map, Some(sc.info), name))
}

fn field(args: &FieldArgs) -> Result<()> {
    let (mut map, map_name) = bench_map(args)?;
    let g = *map.geometry();
    let policy = offline::common::load_policy(&args.policy)?;
    let (_, run, fig) = measure_run(&mut map, &policy, args.method, args.simd, args.reps)?;
    let (full_ms, selective_ms) = (fig.full_ms, fig.selective_ms);
    let (full_ms_min, selective_ms_min) = (fig.full_ms_min, fig.selective_ms_min);
    let (pairs, fraction, equal) = (
        fig.recomputed_pairs,
        fig.recomputed_fraction,
        fig.selective_equals_full,
    );
    let ratio = selective_ms / full_ms;
    let (bar_full, bar_sel, bar_ratio) = (bar_full_ms(g.len()), 1.0, 1.0 / 20.0);
    let report = FieldReport {
        bench: "field",
        machine: Machine::detect(),
        map: map_name,
        cells: g.len(),
        run,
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
            "field benchmark: {}, method {}, policy {}, kernel {}, {} threads, median of {} ({} × {})",
            report.map,
            report.run.method,
            report.run.policy,
            report.run.simd,
            report.run.threads,
            report.run.reps,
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
            "{:<34} {:>7.3} ms",
            "full field, process CPU (all thr.)", report.run.full_cpu_ms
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_field_bar_scales_past_the_sim_map() {
        // docs/design.md §10: 15 ms on the 24k-cell sim map; 320 ns per cell beyond.
        assert_eq!(bar_full_ms(24_000), 15.0);
        assert_eq!(bar_full_ms(0), 15.0);
        assert_eq!(bar_full_ms(250_000), 80.0);
        assert_eq!(bar_full_ms(1_000_000), 320.0);
    }

    #[test]
    fn medians_are_nearest_rank_and_ignore_nan() {
        assert_eq!(median_ms(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_ms(vec![f64::NAN, 4.0, 1.0, 9.0]), 4.0);
        assert!(median_ms(Vec::new()).is_nan());
    }
}
