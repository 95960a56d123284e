//! The `mapper` command line: its flags, shared by the `mapper` program and
//! `vctp mapper`, and the run behind both.

use crate::daemon::{MapperConfig, PlayParams};
use crate::sensors::ros2::BagFuseParams;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// One line of what the program does (`--help`).
pub const ABOUT: &str = "Fuses a ROS 2 bag's point clouds (PointCloud2 + tf) into map increments, \
                         publishes them on vctp/map/increments over iceoryx2 and serves \
                         vctp/map/snapshot, like the replayer.";

/// Default log filter of the stage.
pub const DEFAULT_LOG: &str = "info";

/// The mapper's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// The ROS 2 MCAP bag (sensor_msgs/msg/PointCloud2 scans, /tf, /tf_static).
    #[arg(long)]
    pub bag: PathBuf,
    /// Topic of the point clouds.
    #[arg(long, default_value = "/points")]
    pub topic: String,
    /// The map frame (default: the root of the bag's tf tree).
    #[arg(long)]
    pub frame: Option<String>,
    /// Bag config: label field and label → surface table (config/bag.toml format;
    /// default: geometry only).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Surface catalogue the config's surface names refer to (default: built in).
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
    /// Grid resolution, m.
    #[arg(long, default_value_t = 0.2, value_parser = ipc_types::bounds::bounded_f64(0.01, 10.0, "m"))]
    pub resolution: f64,
    /// iceoryx2 prefix (all processes of one pipeline use the same).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Playback speed of the scans (1 = their own pace, 2 = twice as fast, 0 = as
    /// fast as possible).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_parser = ipc_types::bounds::replay_rate)]
    pub rate: f64,
    /// Wait until this many subscribers are connected before publishing (bounded
    /// by `--wait-timeout-ms`).
    #[arg(long, default_value_t = 0, value_parser = ipc_types::bounds::bounded_usize(0, 64, "subscribers"))]
    pub wait_subscribers: usize,
    /// Bound of the subscriber wait, ms.
    #[arg(long, default_value_t = 10_000, value_parser = ipc_types::bounds::bounded_u64(0, 3_600_000, "ms"))]
    pub wait_timeout_ms: u64,
    /// Exit this many seconds after the last increment (default: serve snapshots
    /// until SIGINT/SIGTERM).
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(0.0, ipc_types::bounds::MAX_DURATION_S, "s"))]
    pub exit_after_done: Option<f64>,
    /// iceoryx2 node name.
    #[arg(long, default_value = "mapper")]
    pub node_name: String,
}

/// The mapper configuration the flags describe.
pub fn config(args: Args) -> anyhow::Result<MapperConfig> {
    let exit_after_done = match args.exit_after_done {
        Some(s) => Some(ipc_types::bounds::duration("--exit-after-done", s)?),
        None => None,
    };
    Ok(MapperConfig {
        bag: args.bag,
        topic: args.topic,
        frame: args.frame,
        bag_config: args.config,
        surfaces: args.surfaces,
        fuse: BagFuseParams {
            resolution_m: args.resolution as f32,
            ..BagFuseParams::default()
        },
        play: PlayParams {
            prefix: args.prefix,
            node_name: args.node_name,
            rate: args.rate,
            wait_subscribers: args.wait_subscribers,
            wait_timeout: Duration::from_millis(args.wait_timeout_ms),
            exit_after_done,
            ..PlayParams::default()
        },
    })
}

/// Fuses the bag and publishes it, then serves snapshots until SIGINT/SIGTERM
/// (or `--exit-after-done`).
pub fn run(args: Args) -> anyhow::Result<()> {
    // Started by the launcher: exit (cleanly) when it dies, leave no files.
    let prefix = args.prefix.clone();
    ipc_types::transport::parent::run_stage(prefix.as_deref(), || run_daemon(args))
}

fn run_daemon(args: Args) -> anyhow::Result<()> {
    let config = config(args)?;
    let shutdown = AtomicBool::new(false);
    let summary = crate::daemon::run(config, &shutdown)?;
    tracing::info!(
        scans = summary.bag.scans_read,
        scans_dropped = summary.bag.scans_dropped,
        published = summary.play.published,
        snapshots = summary.play.snapshots_served,
        "mapper exiting"
    );
    Ok(())
}
