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
    /// The search budgets and the goal tolerance.
    #[command(flatten)]
    pub limits: LimitArgs,
    /// Test only: sleep this many ms after each applied cost update (a slow
    /// consumer: its subscriber buffers overflow and it must resync).
    #[arg(long, hide = true, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u64(0, 60_000, "ms"))]
    pub slow_ms: u64,
}

/// The search budgets and the goal tolerance of a planning query, shared by
/// `plannerd`, `vctp plan` and `vctp run` (which passes them to plannerd).
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct LimitArgs {
    /// Goal tolerance, m: the fallback when no exact final connection to the goal
    /// position is admissible (routes otherwise end at the goal itself), and the
    /// arrival radius.
    #[arg(long, default_value_t = PlannerParams::default().goal_tolerance_m,
          value_parser = ipc_types::bounds::bounded_f64(0.01, 100.0, "m"))]
    pub goal_tolerance: f64,
    /// Wall-time budget per planning query, s.
    #[arg(long, default_value_t = DEFAULT_TIME_BUDGET_S, value_parser = ipc_types::bounds::duration_s(3600.0))]
    pub time_budget_s: f64,
    /// Vehicle-state (lattice) expansion budget per plan; a search that spends it
    /// ends `budget_exhausted` (raise it for large surveys).
    #[arg(long, alias = "lattice-expansions",
          default_value_t = PlannerParams::default().lattice_expansions,
          value_parser = ipc_types::bounds::bounded_u64(1, 10_000_000_000, "expansions"))]
    pub max_expansions: u64,
    /// Grid (D* Lite guidance) expansion budget per plan.
    #[arg(long, default_value_t = PlannerParams::default().coarse_expansions,
          value_parser = ipc_types::bounds::bounded_u64(1, 10_000_000_000, "expansions"))]
    pub max_grid_expansions: u64,
    /// Connections a reached route's shortcuts may try (docs/design.md §6
    /// "Shortcuts"; 0: lattice routes as searched).
    #[arg(long, default_value_t = PlannerParams::default().shortcut_checks,
          value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub shortcut_checks: u32,
}

/// Default wall-time budget per planning query, s.
pub const DEFAULT_TIME_BUDGET_S: f64 = 45.0;

impl Default for LimitArgs {
    fn default() -> Self {
        let p = PlannerParams::default();
        Self {
            goal_tolerance: p.goal_tolerance_m,
            time_budget_s: DEFAULT_TIME_BUDGET_S,
            max_expansions: p.lattice_expansions,
            max_grid_expansions: p.coarse_expansions,
            shortcut_checks: p.shortcut_checks,
        }
    }
}

impl LimitArgs {
    /// `params` with these budgets and tolerance (checked again here, for callers
    /// that did not parse them from flags).
    pub fn apply(
        &self,
        params: PlannerParams,
    ) -> Result<PlannerParams, ipc_types::bounds::BoundsError> {
        Ok(PlannerParams {
            time_budget: ipc_types::bounds::duration("--time-budget-s", self.time_budget_s)?,
            goal_tolerance_m: ipc_types::bounds::check_f64(
                "--goal-tolerance",
                self.goal_tolerance,
                0.01,
                100.0,
                "m",
            )?,
            lattice_expansions: self.max_expansions.max(1),
            coarse_expansions: self.max_grid_expansions.max(1),
            shortcut_checks: self.shortcut_checks,
            ..params
        })
    }

    /// The flags that pass these values to `plannerd` (all of them, explicit).
    pub fn flags(&self) -> Vec<std::ffi::OsString> {
        [
            ("--goal-tolerance", self.goal_tolerance.to_string()),
            ("--time-budget-s", self.time_budget_s.to_string()),
            ("--max-expansions", self.max_expansions.to_string()),
            (
                "--max-grid-expansions",
                self.max_grid_expansions.to_string(),
            ),
        ]
        .into_iter()
        .flat_map(|(f, v)| [f.into(), v.into()])
        .collect()
    }
}

/// The daemon configuration the flags describe (files loaded and checked).
pub fn config(args: &Args) -> anyhow::Result<DaemonConfig> {
    let files = args.config.load()?;
    let planner = args.limits.apply(PlannerParams::default())?;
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
    ipc_types::transport::parent::run_stage(args.prefix.as_deref(), |shutdown| {
        run_daemon(&args, shutdown)
    })
}

fn run_daemon(args: &Args, shutdown: &AtomicBool) -> anyhow::Result<()> {
    let stats = daemon::run(&config(args)?, shutdown)?;
    println!("{}", stats.to_json());
    Ok(())
}
