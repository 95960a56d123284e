//! Runs the three stages as separate processes on one recording, sends the goal,
//! follows the output streams until the replay is done and the route stream has
//! settled, and returns everything observed.

use super::locate::{start_daemons_and_send_goal, Stages};
use super::supervisor::{StageEvent, Supervisor};
use super::timeline::Timeline;
use super::vehicle::{PoseSeen, VehicleOptions, VehicleWatch};
use crate::RunError;
use costd::Method;
use ipc_types::monotonic_ns;
use ipc_types::transport::create_node;
use ipc_types::transport::{goal_request, CostSeen, GoalPublisher, Observer, RouteSeen};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// What to run.
#[derive(Debug, Clone)]
pub struct PipelineOptions {
    /// The MCAP recording (unused when `bag` is given).
    pub map: PathBuf,
    /// A ROS 2 bag to map instead (`vctp run --bag`): the mapper stage replaces
    /// the replayer.
    pub bag: Option<mapper::daemon::MapperConfig>,
    /// Live input (`vctp run --points`): the mapper fuses `vctp/sensor/points`
    /// onto this grid; the run has no end of input.
    pub live: Option<LiveInput>,
    /// Start (x_m, y_m, psi_deg); default: the recording's scenario start.
    pub start: Option<(f64, f64, f64)>,
    /// Goal (x_m, y_m); default: the recording's scenario goal.
    pub goal: Option<(f64, f64)>,
    /// Replay rate (1 = recorded speed, 0 = as fast as possible).
    pub rate: f64,
    /// Policy name for costd and plannerd.
    pub policy: String,
    /// Vehicle and surface-catalogue files for costd and plannerd (`--vehicle`,
    /// `--surfaces`; `None`: the built-in ones).
    pub stage_config: StageConfig,
    /// Cost method for costd.
    pub method: Method,
    /// iceoryx2 prefix (default: unique per run).
    pub prefix: String,
    /// Give up after this long.
    pub timeout: Duration,
    /// The route stream counts as settled after this long without messages.
    pub settle: Duration,
    /// Print JSON lines instead of text.
    pub json: bool,
    /// Restarts allowed per stage.
    pub max_restarts: u32,
    /// The Foxglove view stage, if asked for (`--foxglove`, `--record`).
    pub viewer: Option<super::viewer::ViewerOptions>,
    /// Run a simulated vehicle (`vctp sim-vehicle`) that drives the route; the run
    /// then ends when it has arrived (docs/design.md "Vehicle progress").
    pub vehicle: Option<VehicleOptions>,
    /// Commands run in place of the launcher's own stages (`--stage`).
    pub stage_overrides: Vec<crate::swap::StageOverride>,
}

impl PipelineOptions {
    /// The stages a run with these options starts, by their `--stage` names.
    pub fn stage_names(&self) -> Vec<&'static str> {
        let mut v = vec!["costd", "plannerd"];
        v.push(if self.bag.is_some() || self.live.is_some() {
            "mapper"
        } else {
            "replayer"
        });
        if self.vehicle.is_some() {
            v.push("sim-vehicle");
        }
        if self.viewer.is_some() {
            v.push("viewer");
        }
        v
    }
}

/// The configuration files every planning stage is started with, and plannerd's
/// budgets and goal tolerance.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageConfig {
    /// Vehicle TOML (`--vehicle`).
    pub vehicle: Option<PathBuf>,
    /// Surface catalogue TOML (`--surfaces`).
    pub surfaces: Option<PathBuf>,
    /// plannerd's `--goal-tolerance`, `--time-budget-s`, `--max-expansions`,
    /// `--max-grid-expansions`.
    pub limits: plannerd::cli::LimitArgs,
}

impl StageConfig {
    /// The flags that pass these files to a stage.
    pub fn flags(&self) -> Vec<std::ffi::OsString> {
        let mut out = Vec::new();
        for (flag, path) in [("--vehicle", &self.vehicle), ("--surfaces", &self.surfaces)] {
            if let Some(p) = path {
                out.push(flag.into());
                out.push(p.as_os_str().to_owned());
            }
        }
        out
    }
}

/// The live map of `vctp run --points`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveInput {
    /// `X0, Y0, WIDTH_M, HEIGHT_M` of the grid in the map frame, m.
    pub grid: [f64; 4],
    /// Cell edge, m.
    pub resolution_m: f64,
}

/// What a run observed.
#[derive(Debug, Default)]
pub struct RunReport {
    /// Increments in the recording.
    pub increments: usize,
    /// Cost updates, in arrival order.
    pub costs: Vec<CostSeen>,
    /// Route messages, in arrival order.
    pub routes: Vec<RouteSeen>,
    /// Stage crashes and restarts.
    pub stage_events: Vec<StageEvent>,
    /// Whether the run was interrupted (Ctrl-C / SIGTERM).
    pub interrupted: bool,
    /// Whether the run ended by its timeout.
    pub timed_out: bool,
    /// The goal's start (x_m, y_m, psi_deg) and goal (x_m, y_m).
    pub endpoints: ((f64, f64, f64), (f64, f64)),
    /// The vehicle's poses, in arrival order (with `--vehicle-sim`).
    pub poses: Vec<PoseSeen>,
}

/// The goal id `vctp run` uses.
pub const GOAL_ID: u64 = 1;

/// Runs the pipeline, printing the timeline as events arrive.
pub fn run_pipeline(opts: &PipelineOptions, timeline: &Timeline) -> Result<RunReport, RunError> {
    // Only regular files, bounded reads; the error names the file. A bag is fused
    // here too (the same code as the mapper stage): a malformed bag is refused
    // before any process starts, and its increment count tells when the run is done.
    // A live input has no increment count: `n` = 0 and the run never counts as
    // answered (it ends on arrival, interrupt or timeout).
    let (n, scenario, input) = match (&opts.bag, &opts.live) {
        (_, Some(live)) => {
            let [x0, y0, w, h] = live.grid;
            let what = format!(
                "vctp/sensor/points onto the grid {x0},{y0},{w} x {h} m at {} m",
                live.resolution_m
            );
            (0, None, PathBuf::from(what))
        }
        (None, None) => {
            let raw = terrain::recording::read_raw_recording(&opts.map)?;
            (raw.messages.len(), raw.scenario, opts.map.clone())
        }
        (Some(bag), None) => {
            let (increments, _) = mapper::daemon::fuse_bag_file(bag, &mut |_, _| {})?;
            (increments.len(), None, bag.bag.clone())
        }
    };
    let start = match (opts.start, &scenario) {
        (Some(s), _) => s,
        (None, Some(sc)) => (sc.start_x_m, sc.start_y_m, sc.start_psi_deg),
        (None, None) => {
            return Err(RunError::NoEndpoints {
                input,
                give: "--start X,Y,PSI_DEG and --goal X,Y",
            })
        }
    };
    let goal = match (opts.goal, &scenario) {
        (Some(g), _) => g,
        (None, Some(sc)) => (sc.goal_x_m, sc.goal_y_m),
        (None, None) => {
            return Err(RunError::NoEndpoints {
                input,
                give: "--goal X,Y",
            })
        }
    };
    let prefix = opts.prefix.clone();
    let node = create_node("vctp-run", Some(&prefix))?;
    let observer = Observer::create(&node)?;
    let mut goals = GoalPublisher::create(&node)?;
    let mut vehicle = match opts.vehicle {
        Some(_) => Some(VehicleWatch::create(&node)?),
        None => None,
    };
    let mut sup = Supervisor::new(opts.max_restarts);
    let t0 = monotonic_ns();
    timeline.set_origin(t0);
    timeline.note(
        t0,
        "run",
        &format!(
            "{} ({} increments), prefix {prefix}, policy {}, method {}",
            input.display(),
            n,
            opts.policy,
            opts.method
        ),
    );
    crate::swap::check_overrides(&opts.stage_overrides, &opts.stage_names())
        .map_err(RunError::StageOverride)?;
    let stages = Stages::new(&prefix)?.with_overrides(&opts.stage_overrides);
    for o in &opts.stage_overrides {
        let words: Vec<_> = o.argv.iter().map(|w| w.to_string_lossy()).collect();
        timeline.note(
            monotonic_ns(),
            "stage",
            &format!("{}: `{}` in place of vctp's own", o.name, words.join(" ")),
        );
    }
    if let Some(v) = &opts.viewer {
        // First, so that it sees the map from its first increment.
        sup.start(stages.viewer(v))?;
        timeline.note(monotonic_ns(), "foxglove", &v.describe());
    }
    let request = goal_request(GOAL_ID, (start.0, start.1, start.2.to_radians()), goal);
    start_daemons_and_send_goal(
        &mut sup,
        &stages,
        (&opts.policy, opts.method, &opts.stage_config),
        &mut goals,
        request,
        || true,
    )?;
    timeline.note(
        monotonic_ns(),
        "goal",
        &format!(
            "start ({:.2}, {:.2}, {:.1}°) → goal ({:.2}, {:.2})",
            start.0, start.1, start.2, goal.0, goal.1
        ),
    );
    if let Some(v) = opts.vehicle {
        sup.start(stages.sim_vehicle(start, v.time_scale))?;
        timeline.note(
            monotonic_ns(),
            "vehicle",
            &format!(
                "simulated vehicle at the start, time scale {}, sensor range {}",
                v.time_scale,
                v.sensor_range_m
                    .map_or_else(|| "— (recorded times)".to_string(), |r| format!("{r} m"))
            ),
        );
    }
    let range = opts.vehicle.and_then(|v| v.sensor_range_m);
    // A restarted replayer or bag mapper resumes after the last increment it
    // published instead of replaying from the first (docs/reliability.md §4);
    // not a replayer revealing the map around a moving vehicle (`--sensor-range`:
    // what it publishes follows the vehicle, not the recording's order).
    let progress = (opts.bag.is_some() || range.is_none()).then(|| source_progress(&prefix));
    if let Some(p) = &progress {
        let _ = std::fs::remove_file(p); // an earlier run's, under an explicit --prefix
    }
    let resume: Vec<std::ffi::OsString> = progress
        .iter()
        .flat_map(|p| ["--resume".into(), p.into()])
        .collect();
    let mut last_map = LastMap::new(n as u64, progress);
    match (&opts.bag, &opts.live) {
        (_, Some(live)) => sup.start(stages.live_mapper(live))?,
        (None, None) => sup.start(
            stages
                .replayer(&opts.map, opts.rate, range)
                .with_args(resume),
        )?,
        (Some(bag), None) => sup.start(stages.mapper(bag, opts.rate).with_args(resume))?,
    };
    let mut report = RunReport {
        increments: n,
        endpoints: (start, goal),
        ..RunReport::default()
    };
    let mut arrived = false;
    let started = Instant::now();
    let mut last_msg = Instant::now();
    let mut final_cost_seq: Option<u64> = None;
    let mut answered = false;
    loop {
        let obs = observer.wait(Duration::from_millis(100))?;
        let got = !obs.costs.is_empty() || !obs.routes.is_empty();
        for c in obs.costs {
            timeline.cost(&c);
            if last_map.is_answered_by(c.header.map_seq) {
                final_cost_seq = Some(c.header.seq);
                answered = false;
            }
            report.costs.push(c);
        }
        if let Some(v) = vehicle.as_mut() {
            v.poll(timeline)?;
        }
        for r in obs.routes {
            timeline.route(&r);
            if let Some(v) = &vehicle {
                v.note_route(&r, timeline);
            }
            if r.header.event == ipc_types::RouteEvent::Arrived.code()
                && r.header.goal_id == GOAL_ID
            {
                arrived = true;
            }
            if final_cost_seq.is_some_and(|f| r.header.cost_seq >= f) {
                answered = true;
            }
            report.routes.push(r);
        }
        if got {
            last_msg = Instant::now();
        }
        for e in sup.poll() {
            timeline.note(monotonic_ns(), "stage", &e.to_string());
            if let StageEvent::Crashed {
                name,
                restarted: true,
                ..
            } = &e
            {
                if name == "replayer" || (name == "mapper" && opts.live.is_none()) {
                    last_map.source_restarted();
                    final_cost_seq = None;
                    answered = false;
                }
            }
            let fatal = matches!(e, StageEvent::Crashed { gave_up: true, .. });
            report.stage_events.push(e.clone());
            if fatal {
                sup.shutdown(Duration::from_secs(3));
                return Err(RunError::StageGaveUp(e.to_string()));
            }
        }
        if let Err(e) = goals.update_connections() {
            tracing::debug!("{e}");
        }
        observer.cleanup_dead();
        if obs.terminate {
            report.interrupted = true;
            timeline.note(monotonic_ns(), "run", "interrupted: stopping the stages");
            break;
        }
        // With a vehicle (or live input, whose vehicle is whoever publishes its
        // poses) the run is over when it has arrived; otherwise when the whole
        // recording has been answered.
        let done = if vehicle.is_some() || opts.live.is_some() {
            arrived
        } else {
            final_cost_seq.is_some() && answered
        };
        if done && last_msg.elapsed() >= opts.settle {
            break;
        }
        if started.elapsed() > opts.timeout {
            report.timed_out = true;
            timeline.note(monotonic_ns(), "run", "timeout: stopping the stages");
            break;
        }
    }
    sup.shutdown(Duration::from_secs(3));
    if let Some(v) = vehicle {
        report.poses = v.into_poses();
    }
    Ok(report)
}

/// The map source's `--resume` progress file: in /dev/shm under the run's prefix,
/// so that the run's cleanup (`remove_prefix_files`) removes it with the prefix's
/// iceoryx2 files — and so does the last stage out after a kill -9 of the launcher.
pub fn source_progress(prefix: &str) -> PathBuf {
    std::path::Path::new("/dev/shm").join(format!("{prefix}source.progress"))
}

/// Which cost update answers the recording's last increment. The source numbers
/// its increments from 1; a restarted one starts again from 1 — with `--resume`
/// its first increment is the map as of the last one it had published (index k
/// in the recording, read from the progress file when it restarts), so the last
/// of n is then numbered n − k; without, it replays all n.
#[derive(Debug)]
struct LastMap {
    increments: u64,
    progress: Option<PathBuf>,
    /// The map_seq that is the recording's last increment.
    last_seq: u64,
    /// After a restart, until the new source's first increment is seen: updates
    /// of the dead source's numbering may still arrive.
    awaiting_first: bool,
}

impl LastMap {
    fn new(increments: u64, progress: Option<PathBuf>) -> Self {
        Self {
            increments,
            progress,
            last_seq: increments,
            awaiting_first: false,
        }
    }

    fn source_restarted(&mut self) {
        let resumed_after = self
            .progress
            .as_deref()
            .and_then(mapper::daemon::resume::read_progress)
            .filter(|&k| (k as u64) < self.increments);
        self.last_seq = resumed_after.map_or(self.increments, |k| self.increments - k as u64);
        self.awaiting_first = true;
    }

    /// Whether a cost update for `map_seq` is for the recording's last increment.
    fn is_answered_by(&mut self, map_seq: u64) -> bool {
        if self.awaiting_first && map_seq == 1 {
            self.awaiting_first = false;
        }
        !self.awaiting_first && map_seq >= self.last_seq
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::LastMap;

    #[test]
    fn the_last_increment_is_renumbered_after_a_resumed_restart() {
        let progress = std::env::temp_dir().join(format!("vctp-lastmap-{}", std::process::id()));
        let mut m = LastMap::new(18, Some(progress.clone()));
        assert!(!m.is_answered_by(17) && m.is_answered_by(18));
        // Killed after publishing index 3: the new source sends the map as of it
        // as seq 1, then indices 4..=17 as seqs 2..=15.
        mapper::daemon::resume::write_progress(&progress, 3).unwrap();
        m.source_restarted();
        assert!(!m.is_answered_by(16), "the dead source's numbering");
        assert!(!m.is_answered_by(1) && !m.is_answered_by(14) && m.is_answered_by(15));
        // Without a progress file (killed before its first increment, or no
        // --resume) it replays all 18.
        std::fs::remove_file(&progress).unwrap();
        m.source_restarted();
        assert!(!m.is_answered_by(1) && !m.is_answered_by(17) && m.is_answered_by(18));
        let mut plain = LastMap::new(18, None);
        plain.source_restarted();
        assert!(!plain.is_answered_by(18) && !plain.is_answered_by(1) && plain.is_answered_by(18));
    }
}
