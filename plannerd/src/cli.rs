//! The `plannerd` command line: its flags, shared by the `plannerd` program and
//! `vctp plannerd`, and the run behind both.

use crate::daemon::{self, DaemonConfig};
use crate::PlannerParams;
use stage::ConfigArgs;
use std::sync::atomic::AtomicBool;

/// One line of what the program does (`--help`).
pub const ABOUT: &str = "The VCTP planner daemon: plans on costd's field towards the goals on \
                         vctp/plan/goals and publishes route events on vctp/plan/routes.";

/// Default log filter of the stage.
pub const DEFAULT_LOG: &str = "warn";

/// The planner daemon's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// iceoryx2 prefix shared by the pipeline's processes.
    #[arg(long)]
    pub prefix: Option<String>,
    /// `--policy` (the attitude limits of the checks), `--vehicle` and
    /// `--surfaces` (for the assessment).
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Wall-time budget per planning query, s.
    #[arg(long, default_value_t = 45.0, value_parser = ipc_types::bounds::duration_s(3600.0))]
    pub time_budget_s: f64,
    /// Expansion budget of the lattice search per planning query.
    #[arg(long, default_value_t = PlannerParams::default().lattice_expansions,
          value_parser = ipc_types::bounds::bounded_u64(1, 10_000_000_000, "expansions"))]
    pub lattice_expansions: u64,
    /// Test only: sleep this many ms after each applied cost update (a slow
    /// consumer: its subscriber buffers overflow and it must resync).
    #[arg(long, hide = true, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u64(0, 60_000, "ms"))]
    pub slow_ms: u64,
}

/// The daemon configuration the flags describe (files loaded and checked).
pub fn config(args: &Args) -> anyhow::Result<DaemonConfig> {
    let files = args.config.load()?;
    if !(args.time_budget_s.is_finite() && args.time_budget_s > 0.0) {
        anyhow::bail!("--time-budget-s must be a positive number of seconds");
    }
    if args.lattice_expansions == 0 {
        anyhow::bail!("--lattice-expansions must be at least 1");
    }
    let planner = PlannerParams {
        time_budget: ipc_types::bounds::duration("--time-budget-s", args.time_budget_s)?,
        lattice_expansions: args.lattice_expansions,
        ..PlannerParams::default()
    };
    Ok(DaemonConfig {
        prefix: args.prefix.clone(),
        vehicle: files.vehicle,
        policy: files.policy,
        planner,
        catalogue: files.catalogue,
        slow: std::time::Duration::from_millis(args.slow_ms),
        ..DaemonConfig::default()
    })
}

/// Runs the daemon until SIGINT/SIGTERM; prints its counters as one JSON line on
/// stdout when it stops (docs/ipc.md §8).
pub fn run(args: Args) -> anyhow::Result<()> {
    // Started by the launcher: exit (cleanly) when it dies, leave no files.
    ipc_types::transport::parent::run_stage(args.prefix.as_deref(), || run_daemon(&args))
}

fn run_daemon(args: &Args) -> anyhow::Result<()> {
    let config = config(args)?;
    let shutdown = AtomicBool::new(false);
    let stats = daemon::run(&config, &shutdown)?;
    println!("{}", stats.to_json());
    Ok(())
}
