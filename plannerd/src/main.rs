//! `plannerd`: the planner daemon of the VCTP pipeline (SPEC §6, §8).
//!
//! Subscribes to goals, cost updates and map increments under an iceoryx2 prefix
//! and publishes route events. Stops cleanly on SIGINT/SIGTERM.

use anyhow::Result;
use clap::Parser;
use mapper::config_files::{load_catalogue, load_policy, load_vehicle};
use plannerd::daemon::{self, DaemonConfig};
use plannerd::PlannerParams;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

/// The VCTP planner daemon.
#[derive(Parser, Debug)]
#[command(name = "plannerd", version, about)]
struct Args {
    /// iceoryx2 prefix shared by the pipeline's processes.
    #[arg(long)]
    prefix: Option<String>,
    /// Built-in policy name (A, B, D, E, F) for the attitude limits of the checks.
    #[arg(long, default_value = "A")]
    policy: String,
    /// A policy TOML file (top-level fields) instead of a built-in policy.
    #[arg(long)]
    policy_file: Option<PathBuf>,
    /// A vehicle TOML file (default: the built-in Table III vehicle).
    #[arg(long)]
    vehicle: Option<PathBuf>,
    /// A surface catalogue TOML (default: the built-in catalogue) for the assessment.
    #[arg(long)]
    surfaces: Option<PathBuf>,
    /// Wall-time budget per planning query, s.
    #[arg(long, default_value_t = 45.0, value_parser = ipc_types::bounds::duration_s(3600.0))]
    time_budget_s: f64,
    /// Log filter (tracing EnvFilter syntax).
    #[arg(long, env = "VCTP_LOG", default_value = "warn")]
    log: String,
}

fn config(args: &Args) -> Result<DaemonConfig> {
    let vehicle = load_vehicle(args.vehicle.as_deref())?;
    let policy = match &args.policy_file {
        Some(p) => load_policy(&p.display().to_string())?,
        None => load_policy(&args.policy)?,
    };
    let catalogue = load_catalogue(args.surfaces.as_deref())?;
    if !(args.time_budget_s.is_finite() && args.time_budget_s > 0.0) {
        anyhow::bail!("--time-budget-s must be a positive number of seconds");
    }
    let planner = PlannerParams {
        time_budget: ipc_types::bounds::duration("--time-budget-s", args.time_budget_s)?,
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

fn main() -> ExitCode {
    let args = Args::parse();
    let filter = tracing_subscriber::EnvFilter::try_new(&args.log)
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        // After a launcher's death stderr is a broken pipe: a failed log write
        // must not panic the stage in the middle of its clean shutdown.
        .log_internal_errors(false)
        .init();
    // Started by the launcher: exit (cleanly) when it dies.
    ipc_types::transport::parent::exit_with_parent();
    let prefix = args.prefix.clone();
    let result = config(&args).and_then(|c| {
        let shutdown = AtomicBool::new(false);
        daemon::run(&c, &shutdown).map_err(anyhow::Error::from)
    });
    ipc_types::transport::parent::cleanup_if_orphaned(prefix.as_deref());
    match result {
        Ok(stats) => {
            tracing::info!(
                cost_updates = stats.cost_updates,
                routes = stats.routes_published,
                rejected = stats.rejected,
                "plannerd stopped"
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            let _ = std::io::Write::write_fmt(
                &mut std::io::stderr(),
                format_args!("plannerd: error: {e:#}\n"),
            );
            ExitCode::FAILURE
        }
    }
}
