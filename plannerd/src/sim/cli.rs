//! The `vctp sim-vehicle` command line: its flags and the run behind them.

use super::run::{self as sim_run, SimConfig, MAX_RATE_HZ, MAX_TIME_SCALE, MIN_RATE_HZ};
use super::tracker::TrackerParams;
use crate::planner::Pose;

/// One line of what the stage does (`--help`).
pub const ABOUT: &str = "A simulated vehicle: follows the newest route on vctp/plan/routes with \
                         pure pursuit and publishes its pose on vctp/vehicle/pose.";

/// Default log filter of the stage.
pub const DEFAULT_LOG: &str = "warn";

/// Parses a start pose `X,Y,PSI_DEG` (metres, degrees).
pub fn parse_start(s: &str) -> Result<Pose, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [x, y, psi] = parts.as_slice() else {
        return Err(format!("start `{s}` needs X,Y,PSI_DEG"));
    };
    let num = |v: &str, what: &str| -> Result<f64, String> {
        v.parse::<f64>()
            .map_err(|_| format!("start {what} `{v}` is not a number"))
    };
    let x_m = ipc_types::bounds::coord_m("start x", num(x, "x")?).map_err(|e| e.to_string())?;
    let y_m = ipc_types::bounds::coord_m("start y", num(y, "y")?).map_err(|e| e.to_string())?;
    let psi_rad = ipc_types::bounds::heading_deg_to_rad("start heading", num(psi, "heading")?)
        .map_err(|e| e.to_string())?;
    Ok(Pose { x_m, y_m, psi_rad })
}

/// The simulated vehicle's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// iceoryx2 prefix shared by the pipeline's processes.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Start pose `X,Y,PSI_DEG` (metres, degrees): published from the start
    /// (default: appear at the first route's first sample).
    #[arg(long, value_parser = parse_start, allow_hyphen_values = true)]
    pub start: Option<Pose>,
    /// Poses per second, Hz (20–50).
    #[arg(long, default_value_t = 25.0,
          value_parser = ipc_types::bounds::bounded_f64(MIN_RATE_HZ, MAX_RATE_HZ, "Hz"))]
    pub rate_hz: f64,
    /// Simulated seconds per wall-clock second (e.g. 4: the vehicle drives four
    /// times as fast as it reports).
    #[arg(long, default_value_t = 1.0,
          value_parser = ipc_types::bounds::bounded_f64(0.01, MAX_TIME_SCALE, ""))]
    pub time_scale: f64,
    /// Vehicle TOML file (turning radius, speed and acceleration bounds; default:
    /// the built-in Table II vehicle).
    #[arg(long)]
    pub vehicle: Option<std::path::PathBuf>,
    /// After stopping at the goal, keep publishing the standing pose this many
    /// seconds, then exit (default: until a signal).
    #[arg(long, value_parser = ipc_types::bounds::duration_s(ipc_types::bounds::MAX_DURATION_S))]
    pub exit_after_arrival_s: Option<f64>,
}

/// The configuration the flags describe (the vehicle file loaded and checked).
pub fn config(args: &Args) -> anyhow::Result<SimConfig> {
    let vehicle = terrain::config_files::load_vehicle(args.vehicle.as_deref())?;
    let exit_after_arrival = args
        .exit_after_arrival_s
        .map(|s| ipc_types::bounds::duration("--exit-after-arrival-s", s))
        .transpose()?;
    Ok(SimConfig {
        prefix: args.prefix.clone(),
        start: args.start,
        rate_hz: args.rate_hz,
        time_scale: args.time_scale,
        tracker: TrackerParams::for_vehicle(&vehicle),
        exit_after_arrival,
    })
}

/// Runs the simulated vehicle until SIGINT/SIGTERM (or `--exit-after-arrival-s`);
/// prints its counters as one JSON line on stdout when it stops.
pub fn run(args: Args) -> anyhow::Result<()> {
    ipc_types::transport::parent::run_stage(args.prefix.as_deref(), |shutdown| {
        let stats = sim_run::run(&config(&args)?, shutdown)?;
        println!("{}", stats.to_json());
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_poses_parse() {
        let p = parse_start("5, 12, 90").unwrap();
        assert_eq!((p.x_m, p.y_m), (5.0, 12.0));
        assert!((p.psi_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(parse_start("1,2").is_err());
        assert!(parse_start("1,2,x").is_err());
        assert!(parse_start("1e99,2,0").is_err());
        assert!(parse_start("1,2,inf").is_err());
    }
}
