//! `vctp stress`: drives synthetic increments (random M × M m terrain bumps on a
//! fully observed map: the built-in 24k-cell map or any recording's final map,
//! `--map`) through the real costd and plannerd processes at a fixed rate, and
//! prints the end-to-end latency distribution per stage (increment published →
//! cost update published → route status published, from the `sent_ns` stamps),
//! dropped and resynced counts, and each daemon's memory. `--json` prints one JSON
//! object.
//!
//! - `--sweep` steps the rate and the patch size per map and finds the saturation
//!   point (`sweep`), with a table, JSON and a PNG (`--png`, `plot`);
//! - `--chaos` SIGKILLs random stages while the increments stream and checks that
//!   nothing was lost or leaked (`chaos`, docs/reliability.md §4);
//! - `--slow-consumer costd:MS|plannerd:MS` slows one daemon down and checks that
//!   the final field and a fresh route equal an offline run (`slow`,
//!   `final_check`; `--check-final` does that check without a slow daemon).
//!
//! One step is `session::run_step`; its figures are `result::report`.

mod base;
mod chaos;
mod counters;
mod final_check;
mod memory;
mod plot;
mod points;
mod result;
mod session;
mod slow;
mod source;
mod sweep;
mod vehicle;

use anyhow::{bail, Result};
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};
use launcher::run_prefix;
use session::{Base, Step};
use slow::SlowConsumer;
use std::path::PathBuf;

/// Arguments of `vctp stress`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Increments per second.
    #[arg(long, default_value_t = 50.0, value_parser = ipc_types::bounds::bounded_f64(0.1, 1000.0, "increments per second"))]
    pub rate: f64,
    /// Edge of each random patch, m.
    #[arg(long, default_value_t = 2.0, value_parser = ipc_types::bounds::bounded_f64(0.2, 40.0, "m"))]
    pub patch: f64,
    /// Measured duration, s.
    #[arg(long, default_value_t = 10.0, value_parser = ipc_types::bounds::duration_s(3600.0))]
    pub duration: f64,
    /// Largest bump height, m.
    #[arg(long, default_value_t = 0.04, value_parser = ipc_types::bounds::bounded_f64(0.0, 1.0, "m"))]
    pub amplitude: f64,
    /// Policy (A, B, D, E, F).
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Cost method of costd (baseline, no-surface, slope-magnitude,
    /// heading-average, center-cell, center-surface, body-center, body-contacts,
    /// vctp).
    #[arg(long, default_value = "vctp")]
    pub method: costd::Method,
    /// Base map: the final map of this recording (default: the built-in 24k-cell
    /// surface-avoidance map). The route goes from the recording's scenario start
    /// to its goal unless --start/--goal say otherwise.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Route start X,Y,PSI_DEG (with --map).
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Route goal X,Y (with --map).
    #[arg(long, allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Slow one daemon down: `costd:MS` or `plannerd:MS` (it sleeps MS ms after
    /// each update); implies --check-final.
    #[arg(long)]
    pub slow_consumer: Option<SlowConsumer>,
    /// After the run, compare costd's field with a full rebuild of the final map
    /// and a fresh plan by plannerd with an offline plan (exit 1 if they differ).
    #[arg(long)]
    pub check_final: bool,
    /// Sweep: step --sweep-rates × --sweep-patches on each of --sweep-maps and
    /// find the saturation point per map and patch.
    #[arg(long)]
    pub sweep: bool,
    /// Sweep rates, increments per second, ascending.
    #[arg(long, default_value = sweep::DEFAULT_RATES)]
    pub sweep_rates: String,
    /// Sweep patch edges, m.
    #[arg(long, default_value = sweep::DEFAULT_PATCHES)]
    pub sweep_patches: String,
    /// Sweep maps: comma-separated `builtin`, `rough:SIZE_M` (rough terrain,
    /// 0.2 m cells, generated in memory) or recording paths (default: builtin, plus
    /// --map if given).
    #[arg(long)]
    pub sweep_maps: Option<String>,
    /// Measured time per sweep step, s.
    #[arg(long, default_value_t = 2.0, value_parser = ipc_types::bounds::bounded_f64(0.1, 600.0, "s"))]
    pub step_duration: f64,
    /// Fewest increments per sweep step (slow steps last longer).
    #[arg(long, default_value_t = 100, value_parser = ipc_types::bounds::bounded_u64(1, 1_000_000, "increments"))]
    pub step_min_increments: u64,
    /// Keep stepping a row's rate after it first drops or cannot keep the rate.
    #[arg(long)]
    pub sweep_full: bool,
    /// End-to-end p99 bar, ms (docs/design.md §10: 10 ms).
    #[arg(long, default_value_t = result::P99_BAR_MS, value_parser = ipc_types::bounds::bounded_f64(0.001, 60_000.0, "ms"))]
    pub p99_bar_ms: f64,
    /// Write every memory sample of costd and plannerd (single run) to this CSV.
    #[arg(long)]
    pub memory_csv: Option<PathBuf>,
    /// Sweep: write the latency-vs-rate figure to this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// iceoryx2 prefix (default: unique for this run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// A simulated vehicle (`vctp sim-vehicle`) drives the route; once per second
    /// a 1 m obstruction is dropped 8 m ahead of it, and the latency from that
    /// increment to the repaired route is reported.
    #[arg(long)]
    pub vehicle_sim: bool,
    /// Simulated seconds per wall second of the vehicle (with --vehicle-sim).
    #[arg(long, default_value_t = 1.0,
          value_parser = ipc_types::bounds::bounded_f64(0.01, plannerd::sim::MAX_TIME_SCALE, ""))]
    pub time_scale: f64,
    /// Chaos: SIGKILL a random stage (costd, plannerd, the simulated vehicle) every
    /// --kill-every s on average and let the supervisor restart it; implies
    /// --check-final, and fails if anything was lost or leaked.
    #[arg(long)]
    pub chaos: bool,
    /// Mean time between kills, s (with --chaos; each interval is uniform in 0.5–1.5 × this).
    #[arg(long, default_value_t = 2.0, value_parser = ipc_types::bounds::bounded_f64(0.05, 3600.0, "s"))]
    pub kill_every: f64,
    /// Seed of the victims and intervals (with --chaos).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where the increments come from (with --chaos): `stress` (this process) or
    /// `replayer` (a replayer stage playing them from a recording, with the viewer
    /// running: both are victims too; docs/reliability.md §4).
    #[arg(long, value_enum, default_value_t)]
    pub source: source::SourceKind,
    /// Sensor to route: synthetic 128 × 1024 scans at --rate scans/s into the live
    /// mapper → costd → plannerd on a 250k-cell live map (`points`).
    #[arg(long)]
    pub points: bool,
}

fn coords<const N: usize>(s: &Option<String>, what: &str) -> Result<Option<[f64; N]>> {
    let Some(s) = s else { return Ok(None) };
    let v = crate::plan::parse_list(s, N, what)?;
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(Some(out))
}

fn load_base(spec: &str, args: &Args) -> Result<Base> {
    if spec == "builtin" {
        return base::builtin();
    }
    if let Some(size) = spec.strip_prefix("rough:") {
        let (lo, hi) = terrain::scenario::rough::SIZE_RANGE_M;
        let size_m = ipc_types::bounds::parse_f64_in(size, lo, hi, "m")
            .map_err(|e| anyhow::anyhow!("--sweep-maps `{spec}`: {e}"))?;
        return base::rough(size_m);
    }
    base::recording(
        std::path::Path::new(spec),
        coords::<3>(&args.start, "start")?,
        coords::<2>(&args.goal, "goal")?,
    )
}

/// Runs the stress test (and removes its generated prefixes' files afterwards).
pub fn run(args: Args) -> Result<()> {
    if let Some(p) = &args.prefix {
        launcher::supervisor::refuse_prefix_in_use(p)?;
    }
    if args.start.is_some() || args.goal.is_some() {
        if args.map.is_none() && args.sweep_maps.is_none() {
            bail!("--start/--goal need --map (the built-in map has its own route)");
        }
        if let Some(s) = &args.start {
            let v = crate::plan::parse_list(s, 3, "start")?;
            ipc_types::bounds::heading_deg_to_rad("--start heading", v[2])?;
        }
    }
    terrain::config_files::load_policy(&args.policy)?;
    if args.points && args.chaos {
        bail!("--chaos drives the recording-map run: not with --points");
    }
    if args.points {
        return points::run(&args);
    }
    let template = Step {
        rate_hz: args.rate,
        patch_m: args.patch,
        duration_s: args.duration,
        amplitude_m: args.amplitude,
        policy: args.policy.clone(),
        method: args.method,
        slow: args.slow_consumer,
        check_final: args.check_final || args.slow_consumer.is_some() || args.chaos,
        vehicle: args.vehicle_sim.then_some(vehicle::StressVehicle {
            time_scale: args.time_scale,
        }),
        chaos: args.chaos.then_some(chaos::ChaosParams {
            kill_every_s: args.kill_every,
            seed: args.seed,
        }),
        source: args.source,
    };
    if args.source == source::SourceKind::Replayer && !args.chaos {
        bail!("--source replayer is a --chaos mode");
    }
    let run_prefix = run_prefix();
    let own_prefix = args.prefix.is_none();
    let prefix_of = |k: usize| match &args.prefix {
        Some(p) => format!("{p}{k}_"),
        None => format!("{run_prefix}{k}_"),
    };
    let cleanup = |p: &str| {
        if own_prefix {
            launcher::cleanup::remove_prefix_files(p);
        }
    };
    if args.sweep && args.chaos {
        bail!("--chaos is a single run: not with --sweep");
    }
    if args.sweep {
        return run_sweep(&args, &template, &prefix_of, &cleanup);
    }
    if let (Some(csv), Some(map)) = (&args.memory_csv, &args.map) {
        offline::common::refuse_overwriting_inputs("--memory-csv", csv, &[map])?;
    }
    let base = match &args.map {
        Some(p) => load_base(&p.to_string_lossy(), &args)?,
        None => base::builtin()?,
    };
    let total = (args.duration * args.rate).round().max(1.0) as u64;
    let bar = if args.json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} increments, {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let p = args.prefix.clone().unwrap_or(run_prefix);
    let obs = session::run_step(&base, &template, &p, &bar);
    bar.finish_and_clear();
    // Every process of the run has stopped: the files of the nodes killed by the
    // chaos are removed as a supervisor does (dead nodes), and nothing else of the
    // prefix may be left.
    let left = if args.chaos {
        let _ = ipc_types::transport::parent::remove_dead_nodes(Some(&p));
        chaos::prefix_files(&p)
    } else {
        Vec::new()
    };
    cleanup(&p);
    let obs = obs?;
    if let Some(csv) = &args.memory_csv {
        memory::write_csv(csv, &obs.memory)?;
    }
    let mut r = result::report(&base, &template, &obs, args.p99_bar_ms);
    if template.vehicle.is_some() {
        let (lines, j) = vehicle::report(&obs.routes, obs.vehicle_blocks);
        r.text.extend(lines);
        r.json["vehicle"] = j;
    }
    let chaos_failures = obs
        .chaos
        .as_ref()
        .map(|c| chaos::report(c, &obs, &left, &mut r.text, &mut r.json))
        .unwrap_or_default();
    if args.json {
        println!("{}", r.json);
    } else {
        for line in &r.text {
            println!("{line}");
        }
    }
    if !chaos_failures.is_empty() {
        bail!("chaos: {}", chaos_failures.join("; "));
    }
    if !obs.stage_exits.is_empty() {
        bail!("a stage exited during the stress run");
    }
    if obs.final_check.as_ref().is_some_and(|f| !f.passed()) {
        bail!("the final state differs from the offline run");
    }
    if template.check_final && obs.final_check.is_none() {
        bail!("the pipeline did not answer the last increment in time: no final check");
    }
    Ok(())
}

fn run_sweep(
    args: &Args,
    template: &Step,
    prefix_of: &dyn Fn(usize) -> String,
    cleanup: &dyn Fn(&str),
) -> Result<()> {
    let plan = sweep::SweepPlan {
        rates_hz: sweep::parse_list(&args.sweep_rates, 0.1, 1000.0, "Hz", "--sweep-rates")?,
        patches_m: sweep::parse_list(&args.sweep_patches, 0.2, 40.0, "m", "--sweep-patches")?,
        step_duration_s: args.step_duration,
        full: args.sweep_full,
        min_increments: args.step_min_increments,
        p99_bar_ms: args.p99_bar_ms,
    };
    let specs: Vec<String> = match (&args.sweep_maps, &args.map) {
        (Some(list), _) => list.split(',').map(|s| s.trim().to_string()).collect(),
        (None, Some(m)) => vec!["builtin".into(), m.to_string_lossy().into_owned()],
        (None, None) => vec!["builtin".into()],
    };
    if specs.is_empty() || specs.len() > 16 || specs.iter().any(String::is_empty) {
        bail!("--sweep-maps: give 1 to 16 comma-separated maps (builtin or recording paths)");
    }
    let maps = specs
        .iter()
        .map(|s| load_base(s, args))
        .collect::<Result<Vec<_>>>()?;
    if let Some(png) = &args.png {
        let inputs: Vec<&std::path::Path> = specs.iter().map(std::path::Path::new).collect();
        offline::common::refuse_overwriting_inputs("--png", png, &inputs)?;
    }
    let template = Step {
        check_final: false,
        ..template.clone()
    };
    let (rows, sats) = sweep::run_sweep(&maps, &plan, &template, prefix_of, cleanup)?;
    if let Some(png) = &args.png {
        plot::draw(png, &rows, plan.p99_bar_ms)?;
    }
    if args.json {
        println!("{}", sweep::to_json(&plan, &rows, &sats));
    } else {
        for line in sweep::text(&plan, &rows, &sats) {
            println!("{line}");
        }
        if let Some(png) = &args.png {
            println!("figure: {}", png.display());
        }
    }
    Ok(())
}
