//! The `replayer` command line: its flags, shared by the `replayer` program and
//! `vctp replayer`, and the run behind both.

use crate::ReplayerConfig;
use mapper::cli::PlaybackArgs;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// One line of what the program does (`--help`).
pub const ABOUT: &str = "Replays a map recording onto vctp/map/increments over iceoryx2 and \
                         serves vctp/map/snapshot.";

/// Default log filter of the stage.
pub const DEFAULT_LOG: &str = "info";

/// The replayer's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// The MCAP recording to play.
    #[arg(long)]
    pub map: PathBuf,
    /// iceoryx2 prefix (all processes of one pipeline use the same).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Playback speed (1 = recorded, 2 = twice as fast, 0 = as fast as possible).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_parser = ipc_types::bounds::replay_rate)]
    pub rate: f64,
    /// As fast as possible (same as `--rate 0`).
    #[arg(long)]
    pub fast: bool,
    /// Delay before the first increment, ms.
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_u64(0, 3_600_000, "ms"))]
    pub start_delay_ms: u64,
    /// `--wait-subscribers`, `--wait-timeout-ms`, `--exit-after-done`.
    #[command(flatten)]
    pub playback: PlaybackArgs,
    /// iceoryx2 node name.
    #[arg(long, default_value = "replayer")]
    pub node_name: String,
    /// Sensor range, m: publish each increment only once the vehicle on
    /// vctp/vehicle/pose is within this distance of its patch (and its time has
    /// come); nothing is published before the first pose (docs/ipc.md §8).
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(0.0, 10_000.0, "m"))]
    pub sensor_range_m: Option<f64>,
}

/// The replayer configuration the flags describe.
pub fn config(args: Args) -> anyhow::Result<ReplayerConfig> {
    let defaults = ReplayerConfig::default();
    Ok(ReplayerConfig {
        map_path: args.map,
        play: args.playback.params(mapper::daemon::PlayParams {
            prefix: args.prefix,
            node_name: args.node_name,
            rate: if args.fast { 0.0 } else { args.rate },
            start_delay: Duration::from_millis(args.start_delay_ms),
            sensor_range_m: args.sensor_range_m,
            ..defaults.play
        })?,
    })
}

/// Plays the recording, then serves snapshots until SIGINT/SIGTERM (or
/// `--exit-after-done`).
pub fn run(args: Args) -> anyhow::Result<()> {
    // Started by the launcher: exit (cleanly) when it dies, leave no files.
    let prefix = args.prefix.clone();
    ipc_types::transport::parent::run_stage(prefix.as_deref(), |shutdown| {
        run_daemon(args, shutdown)
    })
}

fn run_daemon(args: Args, shutdown: &AtomicBool) -> anyhow::Result<()> {
    let summary = crate::run(config(args)?, shutdown)?;
    tracing::info!(
        published = summary.published,
        total = summary.total,
        snapshots = summary.snapshots_served,
        "replayer exiting"
    );
    Ok(())
}
