//! The `costd` command line: its flags, shared by the `costd` program and
//! `vctp costd`, and the run behind both.

use crate::daemon::CostdConfig;
use crate::Method;
use stage::ConfigArgs;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// One line of what the program does (`--help`).
pub const ABOUT: &str = "The VCTP cost daemon: keeps the vehicle query field up to date from \
                         map increments and publishes cost updates over iceoryx2.";

/// Default log filter of the stage.
pub const DEFAULT_LOG: &str = "info";

/// The cost daemon's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// iceoryx2 prefix (all processes of one pipeline use the same).
    #[arg(long)]
    pub prefix: Option<String>,
    /// `--policy`, `--vehicle` and `--surfaces`.
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Cost method (baseline, no-surface, slope-magnitude, heading-average,
    /// center-cell, center-surface, body-center, body-contacts, vctp).
    #[arg(long, default_value = "vctp")]
    pub method: Method,
    /// Compare the field with a full rebuild every N updates (0 = never).
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u64(0, 1_000_000, "updates"))]
    pub verify_every: u64,
    /// Test only: sleep this many ms after each update.
    #[arg(long, hide = true, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u64(0, 60_000, "ms"))]
    pub slow_ms: u64,
    /// iceoryx2 node name.
    #[arg(long, default_value = "costd")]
    pub node_name: String,
}

/// The daemon configuration the flags describe (files loaded and checked).
pub fn config(args: Args) -> anyhow::Result<CostdConfig> {
    let files = args.config.load()?;
    Ok(CostdConfig {
        vehicle: files.vehicle,
        policy: files.policy,
        catalogue: files.catalogue,
        prefix: args.prefix,
        node_name: args.node_name,
        method: args.method,
        verify_every: args.verify_every,
        slow: Duration::from_millis(args.slow_ms),
        ..CostdConfig::default()
    })
}

/// Runs the daemon until SIGINT/SIGTERM; prints its counters as one JSON line on
/// stdout when it stops (docs/ipc.md §8).
pub fn run(args: Args) -> anyhow::Result<()> {
    // Started by the launcher: exit (cleanly) when it dies, leave no files.
    let prefix = args.prefix.clone();
    ipc_types::transport::parent::run_stage(prefix.as_deref(), |shutdown| {
        run_daemon(args, shutdown)
    })
}

fn run_daemon(args: Args, shutdown: &AtomicBool) -> anyhow::Result<()> {
    let summary = crate::daemon::run(config(args)?, shutdown)?;
    println!("{}", summary.to_json());
    Ok(())
}
