//! The `mapper` command line: its flags, shared by the `mapper` program and
//! `vctp mapper`, and the run behind both.

use crate::daemon::{load_self_box, LiveConfig, MapperConfig, PlayParams};
use crate::fusion::StartFill;
use crate::sensors::hygiene::{Crop, Hygiene, MAX_RANGE_LIMIT_M};
use crate::sensors::ros2::BagFuseParams;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Duration;
use terrain::grid::GridGeometry;

/// One line of what the program does (`--help`).
pub const ABOUT: &str = "Fuses a ROS 2 bag's point clouds (PointCloud2 + tf), or live samples of \
                         vctp/sensor/points (--points --grid), into map increments, \
                         publishes them on vctp/map/increments over iceoryx2 and serves \
                         vctp/map/snapshot, like the replayer.";

/// Default log filter of the stage.
pub const DEFAULT_LOG: &str = "info";

/// The publishing flags of a map source, shared by the mapper and the replayer.
#[derive(clap::Args, Debug, Clone)]
pub struct PlaybackArgs {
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
    /// Progress file: after each increment its index is written here, and a start
    /// that finds one resumes after it (the map as of then as one NEW_MAP
    /// increment, then the rest): a restarted source loses nothing.
    #[arg(long)]
    pub resume: Option<PathBuf>,
}

impl PlaybackArgs {
    /// `base` with these flags' wait and exit settings.
    pub fn params(&self, base: PlayParams) -> Result<PlayParams, ipc_types::bounds::BoundsError> {
        let exit_after_done = match self.exit_after_done {
            Some(s) => Some(ipc_types::bounds::duration("--exit-after-done", s)?),
            None => None,
        };
        Ok(PlayParams {
            wait_subscribers: self.wait_subscribers,
            wait_timeout: Duration::from_millis(self.wait_timeout_ms),
            exit_after_done,
            resume: self.resume.clone(),
            ..base
        })
    }
}

/// The mapper's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// The ROS 2 bag: a bag directory (metadata.yaml + .mcap or .db3 files) or one
    /// .mcap / .db3 file (sensor_msgs/msg/PointCloud2 scans, /tf, /tf_static).
    #[arg(long, required_unless_present = "points", conflicts_with = "points")]
    pub bag: Option<PathBuf>,
    /// Live mode: fuse the samples of `vctp/sensor/points` (a sensor driver,
    /// docs/ipc.md §9) instead of a bag; needs `--grid`.
    #[arg(long, requires = "grid")]
    pub points: bool,
    /// Live mode's grid: `X0,Y0,WIDTH_M,HEIGHT_M` (lower-left corner and extent in
    /// the map frame, m; cells of `--resolution`). Points outside are dropped and
    /// counted.
    #[arg(long, value_parser = parse_grid, allow_hyphen_values = true)]
    pub grid: Option<[f64; 4]>,
    /// `--topic`, `--frame`, `--config`, `--surfaces`, `--resolution` and the
    /// hygiene flags (`--resolution` and the hygiene also in live mode).
    #[command(flatten)]
    pub read: BagReadArgs,
    /// iceoryx2 prefix (all processes of one pipeline use the same).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Playback speed of the scans (1 = their own pace, 2 = twice as fast, 0 = as
    /// fast as possible).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_parser = ipc_types::bounds::replay_rate)]
    pub rate: f64,
    /// `--wait-subscribers`, `--wait-timeout-ms`, `--exit-after-done`.
    #[command(flatten)]
    pub playback: PlaybackArgs,
    /// iceoryx2 node name.
    #[arg(long, default_value = "mapper")]
    pub node_name: String,
    /// The support model (bag and live mode).
    #[command(flatten)]
    pub support: SupportArgs,
}

/// How a bag is read into a map: the flags `mapper`, `vctp mapper` and `vctp map
/// from-bag` share (`vctp run --bag` builds one from its own `--bag-config`).
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct BagReadArgs {
    /// Topic of the point clouds (sensor_msgs/msg/PointCloud2).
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
    /// Which returns are kept, and the start-patch fill.
    #[command(flatten)]
    pub hygiene: HygieneArgs,
}

impl BagReadArgs {
    /// The mapper configuration that reads `bag` this way, with the default playback
    /// and without the support model (the caller sets `fuse.fusion.surface` from its
    /// [`SupportArgs::surface`]).
    pub fn mapper_config(&self, bag: PathBuf) -> MapperConfig {
        let mut fuse = BagFuseParams {
            resolution_m: self.resolution as f32,
            hygiene: self.hygiene.hygiene(),
            ..BagFuseParams::default()
        };
        fuse.fusion.start_fill = self.hygiene.start_fill();
        MapperConfig {
            bag,
            topic: self.topic.clone(),
            frame: self.frame.clone(),
            bag_config: self.config.clone(),
            surfaces: self.surfaces.clone(),
            self_box: self.hygiene.self_box.clone(),
            fuse,
            tf_tolerance_ns: self.hygiene.tf_tolerance_ns(),
            ..MapperConfig::default()
        }
    }
}

/// The support-model flags (docs/design.md §12.2), shared by `mapper`, `vctp
/// mapper` and `vctp map from-bag`, so that a live run fuses as the offline import.
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct SupportArgs {
    /// Support model: `surface` (a TIN of ground returns read at cell centres,
    /// cells between returns inferred, returns above the body band not
    /// obstructing; docs/design.md §12.2) or `cell` (each cell's own returns only).
    #[arg(long, default_value = "surface", value_parser = ["surface", "cell"])]
    pub support: String,
    /// Longest TIN edge interpolated across, m (a gap wider than it stays
    /// unobserved). Default 1.5 m: ground rings of a scan are sparse at range.
    #[arg(long, default_value_t = 1.5, value_parser = ipc_types::bounds::bounded_f64(0.0, 100.0, "m"))]
    pub fill_edge: f64,
    /// Vehicle TOML whose body height sets the body band (returns more than body
    /// height + 0.3 m above the support do not obstruct; default: the built-in
    /// vehicle, 2.3 m); in `vctp run` also the vehicle costd and plannerd plan for.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Body band, m, overriding the vehicle's.
    #[arg(long, value_parser = ipc_types::bounds::bounded_f64(0.05, 1000.0, "m"))]
    pub body_band: Option<f64>,
}

impl Default for SupportArgs {
    fn default() -> Self {
        Self {
            support: "surface".into(),
            fill_edge: 1.5,
            vehicle: None,
            body_band: None,
        }
    }
}

impl SupportArgs {
    /// The support-surface parameters these flags give (`None` for `--support
    /// cell`); reads the vehicle file for the body band.
    pub fn surface(
        &self,
    ) -> Result<Option<crate::fusion::SurfaceParams>, terrain::config_files::ConfigFileError> {
        if self.support != "surface" {
            return Ok(None);
        }
        let body_band_m = match self.body_band {
            Some(b) => b,
            None => terrain::config_files::load_vehicle(self.vehicle.as_deref())?.body_band_m(),
        };
        Ok(Some(crate::fusion::SurfaceParams {
            max_edge_m: self.fill_edge,
            body_band_m,
        }))
    }
}

/// The sensor-hygiene flags (docs/design.md §13), shared by `mapper`, `vctp mapper`
/// and `vctp map from-bag`.
#[derive(clap::Args, Debug, Clone, Default, PartialEq)]
pub struct HygieneArgs {
    /// Drop returns nearer than M metres to the sensor origin (default 0 = off, or
    /// the self box's `min_range_m` when `--self-box` is given).
    #[arg(long, value_name = "M", value_parser = ipc_types::bounds::bounded_f64(0.0, MAX_RANGE_LIMIT_M, "m"))]
    pub min_range: Option<f64>,
    /// Drop returns farther than M metres from the sensor origin (default: off).
    #[arg(long, value_name = "M", value_parser = ipc_types::bounds::bounded_f64(0.01, MAX_RANGE_LIMIT_M, "m"))]
    pub max_range: Option<f64>,
    /// The vehicle's own body: an axis-aligned box in the sensor frame or a body
    /// frame (TOML, config/self_box_husky.toml); returns inside are dropped.
    #[arg(long, value_name = "FILE")]
    pub self_box: Option<PathBuf>,
    /// Keep only returns inside `X0,Y0,WIDTH_M,HEIGHT_M` (map frame, m).
    #[arg(long, value_name = "X0,Y0,W,H", allow_hyphen_values = true, value_parser = parse_crop)]
    pub crop: Option<Crop>,
    /// Fill the unobserved cells of a 3 m start patch at `X,Y` (map metres) with a
    /// gated local plane, flagged inferred (off by default).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true, value_parser = parse_xy)]
    pub start_fill: Option<(f64, f64)>,
    /// Bags: place a scan whose stamp is up to S seconds before the first (or after
    /// the last) sample of a moving transform by holding that sample (default 0:
    /// never; the summary says how far the held transform moves over that span).
    #[arg(long, value_name = "S", value_parser = ipc_types::bounds::bounded_f64(0.0, 3600.0, "s"))]
    pub tf_tolerance: Option<f64>,
}

fn parse_crop(s: &str) -> Result<Crop, String> {
    Crop::parse("--crop", s).map_err(|e| e.0)
}

/// Parses `X,Y` in metres (finite, |v| ≤ 1e7 m) for `--start-fill`.
pub fn parse_xy(s: &str) -> Result<(f64, f64), String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("--start-fill {s:?}: expected X,Y in metres ({e})"))?;
    let [x, y] = v[..] else {
        return Err(format!("--start-fill {s:?}: expected X,Y in metres"));
    };
    if !(x.is_finite() && y.is_finite() && x.abs() <= 1e7 && y.abs() <= 1e7) {
        return Err(format!(
            "--start-fill {s:?}: values must be finite and |v| <= 1e7 m"
        ));
    }
    Ok((x, y))
}

impl HygieneArgs {
    /// The hygiene these flags give (the self box is loaded from its file later,
    /// [`crate::daemon::load_self_box`]).
    pub fn hygiene(&self) -> Hygiene {
        Hygiene {
            min_range_m: self.min_range,
            max_range_m: self.max_range,
            self_box: None,
            crop: self.crop,
        }
    }

    /// `--tf-tolerance` in ns (0 when not given).
    pub fn tf_tolerance_ns(&self) -> u64 {
        self.tf_tolerance.map_or(0, |s| (s * 1e9).round() as u64)
    }

    /// `--start-fill` as fusion's start patch.
    pub fn start_fill(&self) -> Option<StartFill> {
        self.start_fill.map(|(x, y)| StartFill::at(x, y))
    }
}

/// Parses `X0,Y0,WIDTH_M,HEIGHT_M` (finite; extent > 0 and ≤ 100 km): the rectangle
/// of `--crop` ([`Crop::parse`]), named `--grid`.
pub fn parse_grid(s: &str) -> Result<[f64; 4], String> {
    let r = Crop::parse("--grid", s).map_err(|e| e.0)?;
    Ok([r.x0_m, r.y0_m, r.width_m, r.height_m])
}

/// The live configuration the flags describe (`--points --grid …`).
pub fn live_config(args: &Args) -> anyhow::Result<LiveConfig> {
    let Some([x0, y0, w, h]) = args.grid else {
        anyhow::bail!("--points needs --grid X0,Y0,WIDTH_M,HEIGHT_M");
    };
    let r = args.read.resolution;
    let (width, height) = ((w / r).ceil(), (h / r).ceil());
    let too_big = |n: f64| n > f64::from(u32::MAX);
    if too_big(width) || too_big(height) {
        anyhow::bail!("--grid {w} x {h} m at --resolution {r} m has too many cells");
    }
    let geometry = GridGeometry::new(x0, y0, r as f32, width as u32, height as u32)
        .map_err(|e| anyhow::anyhow!("--grid {x0},{y0},{w},{h} at --resolution {r}: {e}"))?;
    let mut hygiene = args.read.hygiene.hygiene();
    if let Some(path) = &args.read.hygiene.self_box {
        hygiene.self_box = Some(load_self_box(path)?);
    }
    let filters = hygiene.resolve()?;
    crate::sensors::live::live_box_pose(&filters)?;
    let mut fusion = BagFuseParams::default().fusion;
    fusion.start_fill = args.read.hygiene.start_fill();
    fusion.surface = args.support.surface()?;
    // A live sensor re-observes most cells every scan: publish a cell only when
    // its values moved beyond the deadband (docs/design.md §12, "Publishing").
    fusion.publish_deadband = crate::fusion::PublishDeadband::LIVE;
    Ok(LiveConfig {
        geometry,
        map_id: 0x5643_5450_4c49_5645, // "VCTPLIVE"
        fusion,
        filters,
        prefix: args.prefix.clone(),
        node_name: args.node_name.clone(),
        tick: Duration::from_millis(100),
    })
}

/// The mapper configuration the flags describe.
pub fn config(args: Args) -> anyhow::Result<MapperConfig> {
    let Some(bag) = args.bag else {
        anyhow::bail!("--bag BAG.mcap or --points is required");
    };
    let mut config = args.read.mapper_config(bag);
    config.fuse.fusion.surface = args.support.surface()?;
    config.play = args.playback.params(PlayParams {
        prefix: args.prefix,
        node_name: args.node_name,
        rate: args.rate,
        ..PlayParams::default()
    })?;
    Ok(config)
}

/// Fuses the bag and publishes it, then serves snapshots until SIGINT/SIGTERM
/// (or `--exit-after-done`).
pub fn run(args: Args) -> anyhow::Result<()> {
    // Started by the launcher: exit (cleanly) when it dies, leave no files.
    let prefix = args.prefix.clone();
    ipc_types::transport::parent::run_stage(prefix.as_deref(), |shutdown| {
        run_daemon(args, shutdown)
    })
}

fn run_daemon(args: Args, shutdown: &AtomicBool) -> anyhow::Result<()> {
    if args.points {
        let s = crate::daemon::run_live(&live_config(&args)?, shutdown)?;
        tracing::info!(
            samples = s.samples,
            bad_samples = s.bad_samples,
            points_outside = s.points_outside,
            points_dropped = %s.drops.describe(),
            published = s.published,
            "mapper exiting"
        );
        return Ok(());
    }
    let config = config(args)?;
    let summary = crate::daemon::run(config, shutdown)?;
    tracing::info!(
        scans = summary.bag.scans_read,
        scans_dropped = summary.bag.scans_dropped,
        published = summary.play.published,
        snapshots = summary.play.snapshots_served,
        "mapper exiting"
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_grid;

    #[test]
    fn grid_flag_is_bounded() {
        assert_eq!(parse_grid("-2,1.5,8,6"), Ok([-2.0, 1.5, 8.0, 6.0]));
        for bad in [
            "",
            "1,2,3",
            "1,2,3,4,5",
            "nan,0,1,1",
            "0,0,0,1",
            "0,0,1,-1",
            "0,0,1e6,1",
            "a,0,1,1",
        ] {
            let e = parse_grid(bad).unwrap_err();
            assert!(e.contains("--grid"), "{bad}: {e}");
        }
    }
}
