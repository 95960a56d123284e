//! `costd`: the cost daemon (see `costd::daemon` and `docs/ipc.md`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use clap::Parser;
use costd::daemon::CostdConfig;
use costd::Method;
use mapper::config_files::{load_catalogue, load_policy, load_vehicle};

/// Keeps the vehicle query field up to date from map increments and publishes
/// cost updates over iceoryx2.
#[derive(Parser, Debug)]
#[command(name = "costd", version, about)]
struct Args {
    /// iceoryx2 prefix (all processes of one pipeline use the same).
    #[arg(long)]
    prefix: Option<String>,
    /// Policy: a built-in name (A, B, D, E, F) or a single-policy TOML file.
    #[arg(long, default_value = "A")]
    policy: String,
    /// Cost method (baseline, no-surface, slope-magnitude, heading-average,
    /// center-cell, center-surface, body-center, body-contacts, vctp).
    #[arg(long, default_value = "vctp")]
    method: String,
    /// Vehicle TOML file (default: the built-in Table III vehicle).
    #[arg(long)]
    vehicle: Option<PathBuf>,
    /// Surface catalogue TOML file (default: the built-in catalogue).
    #[arg(long)]
    surfaces: Option<PathBuf>,
    /// Compare the field with a full rebuild every N updates (0 = never).
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u64(0, 1_000_000, "updates"))]
    verify_every: u64,
    /// Test only: sleep this many ms after each update.
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u64(0, 60_000, "ms"))]
    slow_ms: u64,
    /// iceoryx2 node name.
    #[arg(long, default_value = "costd")]
    node_name: String,
    /// Log filter (tracing EnvFilter syntax), e.g. `info` or `costd=debug`.
    #[arg(long, env = "VCTP_LOG", default_value = "info")]
    log: String,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let filter = tracing_subscriber::EnvFilter::try_new(&args.log)
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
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
    let result = run(args);
    ipc_types::transport::parent::cleanup_if_orphaned(prefix.as_deref());
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let _ =
                std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {e:#}\n"));
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    let vehicle = load_vehicle(args.vehicle.as_deref())?;
    let policy = load_policy(&args.policy)?;
    let catalogue = load_catalogue(args.surfaces.as_deref())?;
    let method: Method = args.method.parse()?;
    let config = CostdConfig {
        prefix: args.prefix,
        node_name: args.node_name,
        vehicle,
        policy,
        method,
        catalogue,
        verify_every: args.verify_every,
        slow: Duration::from_millis(args.slow_ms),
        ..CostdConfig::default()
    };
    let shutdown = AtomicBool::new(false);
    let summary = costd::daemon::run(config, &shutdown)?;
    println!("{}", summary.to_json());
    Ok(())
}
