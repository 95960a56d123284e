//! `vctp run --map FILE.mcap` (or `--bag BAG.mcap --topic /points`, or `--points
//! --grid X0,Y0,W,H` for a live sensor driver, with the mapper stage in place of the
//! replayer): runs replayer, costd and plannerd as separate processes, sends the
//! goal, prints a live timeline (increments applied, pairs recomputed, route events,
//! latencies) and a final summary. Exits when the replay is done and the route
//! stream has settled; a live run (`--points`) has no end of input and exits when the
//! vehicle has arrived (plannerd's `Arrived`, from whatever publishes
//! `vctp/vehicle/pose`), on Ctrl-C / SIGTERM, or at `--timeout-s`.

use crate::summary::summarize;
use crate::RunError;
use crate::{run_pipeline, run_prefix, PipelineOptions, Timeline};
use clap::Args as ClapArgs;
use std::path::PathBuf;
use std::time::Duration;

fn numbers<const N: usize>(s: &str, what: &str) -> Result<[f64; N], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{what} `{s}`: {e}"))?;
    let arr: [f64; N] = v
        .try_into()
        .map_err(|_| format!("{what} `{s}` needs {N} comma-separated numbers"))?;
    if arr.iter().any(|x| !x.is_finite()) {
        return Err(format!("{what} `{s}` must be finite"));
    }
    for x in &arr {
        ipc_types::bounds::coord_m(what, *x).map_err(|e| e.to_string())?;
    }
    Ok(arr)
}

/// Parses `X,Y` (metres).
pub fn parse_xy(s: &str) -> Result<(f64, f64), String> {
    numbers::<2>(s, "point").map(|[x, y]| (x, y))
}

/// Parses `X,Y,PSI` (metres, degrees).
pub fn parse_pose(s: &str) -> Result<(f64, f64, f64), String> {
    let [x, y, p] = numbers::<3>(s, "pose")?;
    let psi_rad =
        ipc_types::bounds::heading_deg_to_rad("pose heading", p).map_err(|e| e.to_string())?;
    Ok((x, y, psi_rad.to_degrees()))
}

/// Arguments of `vctp run`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The MCAP recording to replay.
    #[arg(long, required_unless_present_any = ["bag", "points"], conflicts_with_all = ["bag", "points"])]
    pub map: Option<PathBuf>,
    /// A ROS 2 MCAP bag to map instead (the mapper stage replaces the replayer;
    /// give --start and --goal).
    #[arg(long, conflicts_with = "points")]
    pub bag: Option<PathBuf>,
    /// Live input: the mapper fuses the samples a sensor driver publishes on
    /// `vctp/sensor/points` (docs/ipc.md §9) onto `--grid`; give --start and --goal.
    #[arg(long, requires_all = ["grid", "start", "goal"])]
    pub points: bool,
    /// The live map's grid `X0,Y0,WIDTH_M,HEIGHT_M` (lower-left corner and extent in
    /// the map frame, m; cells of `--resolution`).
    #[arg(long, requires = "points", value_parser = mapper::cli::parse_grid, allow_hyphen_values = true)]
    pub grid: Option<[f64; 4]>,
    /// Topic of the bag's sensor_msgs/msg/PointCloud2 scans.
    #[arg(long, default_value = "/points", requires = "bag")]
    pub topic: String,
    /// The bag's map frame (default: the root of its tf tree).
    #[arg(long, requires = "bag")]
    pub frame: Option<String>,
    /// Bag config (config/bag.toml format: label field and label → surface table).
    #[arg(long, requires = "bag")]
    pub bag_config: Option<PathBuf>,
    /// Grid resolution of the bag's or the live map, m.
    #[arg(long, default_value_t = 0.2, value_parser = ipc_types::bounds::bounded_f64(0.01, 10.0, "m"))]
    pub resolution: f64,
    /// Goal `X,Y` in metres (default: the recording's scenario goal).
    #[arg(long, value_parser = parse_xy)]
    pub goal: Option<(f64, f64)>,
    /// Start pose `X,Y,PSI` (metres, degrees; default: the scenario start).
    #[arg(long, value_parser = parse_pose, allow_hyphen_values = true)]
    pub start: Option<(f64, f64, f64)>,
    /// Replay rate: 1 = recorded speed, 2 = twice as fast, 0 = as fast as possible.
    #[arg(long, default_value_t = 1.0, value_parser = ipc_types::bounds::replay_rate)]
    pub rate: f64,
    /// Policy (A, B, D, E, F).
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Cost method of costd (baseline, no-surface, slope-magnitude,
    /// heading-average, center-cell, center-surface, body-center, body-contacts,
    /// vctp).
    #[arg(long, default_value = "vctp")]
    pub method: costd::Method,
    /// iceoryx2 prefix (default: unique for this run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Give up after this many seconds.
    #[arg(long, default_value_t = 300.0, value_parser = ipc_types::bounds::duration_s(ipc_types::bounds::MAX_DURATION_S))]
    pub timeout_s: f64,
    /// Print JSON lines (one per event, then a summary object).
    #[arg(long)]
    pub json: bool,
    /// The Foxglove view (`--foxglove`, `--record`).
    #[command(flatten)]
    pub viewer: super::viewer_args::ViewerArgs,
    /// The simulated vehicle (`--vehicle-sim`, `--time-scale`, `--sensor-range-m`).
    #[command(flatten)]
    pub vehicle: crate::vehicle::VehicleArgs,
    /// Surface catalogue TOML for costd and plannerd (default: built in).
    #[arg(long, value_name = "FILE")]
    pub surfaces: Option<PathBuf>,
    /// `--vehicle FILE` (for costd and plannerd, and the body band of a bag's map)
    /// and the support model of a bag's map (`--support`, `--fill-edge`,
    /// `--body-band`), as `vctp map from-bag`.
    #[command(flatten)]
    pub support: mapper::cli::SupportArgs,
    /// Which returns of a bag are kept, and the start-patch fill, as `vctp map
    /// from-bag` (`--min-range`, `--max-range`, `--self-box`, `--crop`,
    /// `--start-fill`, `--tf-tolerance`).
    #[command(flatten)]
    pub hygiene: mapper::cli::HygieneArgs,
    /// plannerd's budgets and goal tolerance, as `vctp plan`.
    #[command(flatten)]
    pub limits: plannerd::cli::LimitArgs,
    /// Run COMMAND in place of the stage NAME (replayer, mapper, costd, plannerd,
    /// sim-vehicle, viewer); repeatable. The command (split into words as a shell
    /// would, no expansion) gets `--prefix P` appended and `VCTP_PREFIX=P` in its
    /// environment, and is supervised like the stage it replaces (docs/deploy.md).
    #[arg(long = "stage", value_name = "NAME=COMMAND", value_parser = crate::swap::parse_stage_override)]
    pub stages: Vec<crate::swap::StageOverride>,
}

impl Args {
    /// The pipeline options these arguments describe.
    pub fn options(&self) -> Result<PipelineOptions, RunError> {
        if !(self.rate.is_finite() && self.rate >= 0.0) {
            return Err(RunError::Flag {
                flag: "--rate",
                value: self.rate,
                must: "finite and >= 0",
            });
        }
        if !(self.timeout_s.is_finite() && self.timeout_s > 0.0) {
            return Err(RunError::Flag {
                flag: "--timeout-s",
                value: self.timeout_s,
                must: "a positive number",
            });
        }
        let bag = match self.bag.clone() {
            Some(bag) => {
                let mut config = mapper::cli::BagReadArgs {
                    topic: self.topic.clone(),
                    frame: self.frame.clone(),
                    config: self.bag_config.clone(),
                    surfaces: None,
                    resolution: self.resolution,
                    hygiene: self.hygiene.clone(),
                }
                .mapper_config(bag);
                // The support model of `vctp map from-bag`, with the body band of
                // the vehicle that plans.
                config.fuse.fusion.surface = self.support.surface()?;
                Some(config)
            }
            None => None,
        };
        let live = match (self.points, self.grid) {
            (true, Some(grid)) => Some(crate::LiveInput {
                grid,
                resolution_m: self.resolution,
            }),
            _ => None,
        };
        Ok(PipelineOptions {
            map: self.map.clone().unwrap_or_default(),
            bag,
            live,
            start: self.start,
            goal: self.goal,
            rate: self.rate,
            policy: self.policy.clone(),
            stage_config: crate::pipeline::StageConfig {
                vehicle: self.support.vehicle.clone(),
                surfaces: self.surfaces.clone(),
                limits: self.limits.clone(),
            },
            method: self.method,
            prefix: self.prefix.clone().unwrap_or_else(run_prefix),
            timeout: ipc_types::bounds::duration("--timeout-s", self.timeout_s)?,
            settle: Duration::from_millis(500),
            json: self.json,
            max_restarts: 3,
            viewer: self.viewer.options(),
            vehicle: self.vehicle.options(),
            stage_overrides: self.stages.clone(),
        })
    }
}

/// Runs the pipeline and prints the summary.
pub fn run(args: Args) -> Result<(), RunError> {
    let opts = args.options()?;
    if let Some(p) = &args.prefix {
        crate::supervisor::refuse_prefix_in_use(p)?;
    }
    let timeline = Timeline::new(ipc_types::monotonic_ns(), opts.json);
    let report = run_pipeline(&opts, &timeline);
    if args.prefix.is_none() {
        crate::cleanup::remove_prefix_files(&opts.prefix);
    } else {
        // An explicit prefix may be shared with processes of someone else's:
        // its files go only when no live node is left under it.
        ipc_types::transport::parent::cleanup_after_exit(Some(&opts.prefix));
    }
    let report = report?;
    summarize(&report).print(opts.json);
    if report.interrupted {
        if opts.live.is_some()
            && !report
                .stage_events
                .iter()
                .any(|e| matches!(e, crate::supervisor::StageEvent::Crashed { .. }))
        {
            // Stopping a live run is how it normally ends.
            return Ok(());
        }
        return Err(RunError::Interrupted);
    }
    if report.timed_out {
        return Err(RunError::TimedOut {
            timeout_s: opts.timeout.as_secs_f64(),
        });
    }
    if opts.vehicle.is_some() || opts.live.is_some() {
        // With a vehicle the run succeeds when it has arrived at the goal.
        let v = crate::vehicle::report_vehicle(&report, opts.json);
        if v.arrived == 0 {
            return Err(RunError::NotArrived);
        }
        return Ok(());
    }
    // The exit code reflects the route outcome: the last route event must carry a
    // reached route.
    match report.routes.last() {
        None => Err(RunError::NoRouteEvent),
        Some(r)
            if r.header.outcome != ipc_types::RouteOutcome::Reached.code()
                || !matches!(
                    ipc_types::RouteEvent::from_code(r.header.event),
                    Some(
                        ipc_types::RouteEvent::Planned
                            | ipc_types::RouteEvent::Retained
                            | ipc_types::RouteEvent::Repaired
                    )
                ) =>
        {
            let why = plannerd::flags_in_words(r.header.flags)
                .map(|w| format!(": {w}"))
                .unwrap_or_default();
            Err(RunError::RouteFailed {
                event: crate::timeline::event_name(r.header.event),
                outcome: crate::timeline::outcome_name(r.header.outcome),
                why,
            })
        }
        Some(_) => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_poses_parse() {
        assert_eq!(parse_xy("35,12"), Ok((35.0, 12.0)));
        assert_eq!(parse_pose("5, 12, -90"), Ok((5.0, 12.0, -90.0)));
        assert!(parse_xy("1").is_err());
        assert!(parse_xy("1,x").is_err());
        assert!(parse_pose("1,2,inf").is_err());
    }
}
