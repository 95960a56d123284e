//! `replayer`: plays an MCAP recording onto `vctp/map/increments` and serves
//! `vctp/map/snapshot` (see the `replayer` library and `docs/ipc.md`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use clap::Parser;

/// Replays a map recording over iceoryx2.
#[derive(Parser, Debug)]
#[command(name = "replayer", version, about)]
struct Args {
    /// The MCAP recording to play.
    #[arg(long)]
    map: PathBuf,
    /// iceoryx2 prefix (all processes of one pipeline use the same).
    #[arg(long)]
    prefix: Option<String>,
    /// Playback speed (1 = recorded, 2 = twice as fast, 0 = as fast as possible).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_parser = ipc_types::bounds::replay_rate)]
    rate: f64,
    /// As fast as possible (same as `--rate 0`).
    #[arg(long)]
    fast: bool,
    /// Delay before the first increment, ms.
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u64(0, 3_600_000, "ms"))]
    start_delay_ms: u64,
    /// Wait until this many subscribers are connected before playing (bounded by
    /// `--wait-timeout-ms`).
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_usize(0, 64, "subscribers"))]
    wait_subscribers: usize,
    /// Bound of the subscriber wait, ms.
    #[arg(long, default_value_t = 10_000, value_parser = ipc_types::bounds::bounded_u64(0, 3_600_000, "ms"))]
    wait_timeout_ms: u64,
    /// Exit this many seconds after the last increment (default: serve snapshots
    /// until SIGINT/SIGTERM).
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(0.0, ipc_types::bounds::MAX_DURATION_S, "s"))]
    exit_after_done: Option<f64>,
    /// iceoryx2 node name.
    #[arg(long, default_value = "replayer")]
    node_name: String,
    /// Log filter (tracing EnvFilter syntax).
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
    let exit_after_done = match args.exit_after_done {
        Some(s) => Some(ipc_types::bounds::duration("--exit-after-done", s)?),
        None => None,
    };
    let config = replayer::ReplayerConfig {
        map_path: args.map,
        prefix: args.prefix,
        node_name: args.node_name,
        rate: if args.fast { 0.0 } else { args.rate },
        start_delay: Duration::from_millis(args.start_delay_ms),
        wait_subscribers: args.wait_subscribers,
        wait_timeout: Duration::from_millis(args.wait_timeout_ms),
        exit_after_done,
        ..replayer::ReplayerConfig::default()
    };
    let shutdown = AtomicBool::new(false);
    let summary = replayer::run(config, &shutdown)?;
    tracing::info!(
        published = summary.published,
        total = summary.total,
        snapshots = summary.snapshots_served,
        "replayer exiting"
    );
    Ok(())
}
