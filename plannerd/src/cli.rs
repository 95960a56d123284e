//! The `plannerd` command line: its flags, shared by the `plannerd` program and
//! `vctp plannerd`, and the run behind both.

use crate::daemon::{self, DaemonConfig};
use crate::PlannerParams;
use mapper::config_files::{load_catalogue, load_policy, load_vehicle};
use std::path::PathBuf;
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
    /// Policy for the attitude limits of the checks: a built-in name (A, B, D, E,
    /// F) or a single-policy TOML file.
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// A vehicle TOML file (default: the built-in Table II vehicle).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// A surface catalogue TOML (default: the built-in catalogue) for the assessment.
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
    /// Wall-time budget per planning query, s.
    #[arg(long, default_value_t = 45.0, value_parser = ipc_types::bounds::duration_s(3600.0))]
    pub time_budget_s: f64,
    /// Expansion budget of the lattice search per planning query.
    #[arg(long, default_value_t = PlannerParams::default().lattice_expansions,
          value_parser = ipc_types::bounds::bounded_u64(1, 10_000_000_000, "expansions"))]
    pub lattice_expansions: u64,
}

/// The daemon configuration the flags describe (files loaded and checked).
pub fn config(args: &Args) -> anyhow::Result<DaemonConfig> {
    let vehicle = load_vehicle(args.vehicle.as_deref())?;
    let policy = load_policy(&args.policy)?;
    let catalogue = load_catalogue(args.surfaces.as_deref())?;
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
        vehicle,
        policy,
        planner,
        catalogue,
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
