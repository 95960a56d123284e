//! The launcher's typed errors: [`LaunchError`] for starting stages
//! ([`crate::supervisor`], [`crate::locate`]), the stress base map ([`crate::bumps`])
//! and `vctp goal`; [`RunError`] for a pipeline run ([`crate::pipeline`], `vctp run`,
//! `vctp demo`). Each message names the stage, the file, the prefix, the flag, the
//! goal or what the run did not show.

use ipc_types::transport::TransportError;
use std::path::PathBuf;

/// Why a stage could not be started, the pipeline not brought up, the bump
/// source not set up, or `vctp goal` not answered.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// The path of the running `vctp` is unknown.
    #[error("cannot determine the path of vctp itself")]
    CurrentExe(#[source] std::io::Error),
    /// A stage's output file cannot be created.
    #[error("cannot create {} for {stage}'s output", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// The stage.
        stage: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A stage's process cannot be started.
    #[error("cannot start {stage} ({})", program.display())]
    Spawn {
        /// The stage.
        stage: String,
        /// Its program.
        program: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Live iceoryx2 nodes already use the prefix.
    #[error(
        "prefix {prefix} is in use by {nodes} running iceoryx2 node(s) (another vctp run \
         or stress?): choose another --prefix or stop that run"
    )]
    PrefixInUse {
        /// The prefix.
        prefix: String,
        /// Live nodes under it.
        nodes: usize,
    },
    /// costd and plannerd did not subscribe to the goals in time.
    #[error("costd and plannerd did not subscribe within {0} s")]
    NotSubscribed(u64),
    /// A stage failed while the daemons were starting.
    #[error("a stage failed while starting: {0}")]
    StageFailed(String),
    /// iceoryx2 (looking up nodes, sending the goal).
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// `vctp goal`: no planner subscribed to the goals in time.
    #[error("no planner subscribed to vctp/plan/goals within {timeout_s:.1} s (prefix {prefix})")]
    NoPlanner {
        /// The wait, s.
        timeout_s: f64,
        /// The prefix (`none` for the default).
        prefix: String,
    },
    /// `vctp goal`: the goal could not be sent.
    #[error("sending the goal")]
    SendGoal(#[source] TransportError),
    /// `vctp goal --wait`: SIGINT/SIGTERM before the answer.
    #[error("interrupted before the planner answered")]
    Interrupted,
    /// `vctp goal --wait`: no answer in time.
    #[error("no answer to goal {goal_id} within {timeout_s:.1} s")]
    NoAnswer {
        /// The goal.
        goal_id: u64,
        /// The wait, s.
        timeout_s: f64,
    },
    /// The built-in scenario of the bump source cannot be generated.
    #[error(transparent)]
    Scenario(#[from] terrain::scenario::ScenarioError),
    /// Its increments do not make a map.
    #[error(transparent)]
    Map(#[from] terrain::MapError),
    /// `--patch` is smaller than a cell.
    #[error("--patch {patch_m} m must be at least one cell ({resolution_m} m)")]
    Patch {
        /// The patch edge given, m.
        patch_m: f64,
        /// The map's cell edge, m.
        resolution_m: f64,
    },
}

/// Why a pipeline run (`vctp run`, `vctp demo`, [`crate::run_pipeline`]) failed or
/// did not show what it should.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A flag's value is out of range (`--rate`, `--timeout-s`).
    #[error("{flag} {value} must be {must}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        must: &'static str,
    },
    /// A flag's value is out of the contract's bounds.
    #[error(transparent)]
    Bounds(#[from] ipc_types::bounds::BoundsError),
    /// A configuration file (the error names it).
    #[error(transparent)]
    Config(#[from] terrain::config_files::ConfigFileError),
    /// The recording cannot be read (the error names the file).
    #[error(transparent)]
    Recording(#[from] terrain::recording::RecordingError),
    /// The bag cannot be read or fused (the error names it).
    #[error(transparent)]
    Bag(#[from] mapper::daemon::MapperError),
    /// Neither the flags nor the input give the start or the goal.
    #[error("{} has no vctp.scenario metadata: give {give}", input.display())]
    NoEndpoints {
        /// The input (recording, bag or live grid).
        input: PathBuf,
        /// The flags to give.
        give: &'static str,
    },
    /// Starting the stages.
    #[error(transparent)]
    Launch(#[from] LaunchError),
    /// iceoryx2 (the run's node, observing the streams, the goal publisher).
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// A stage crashed more often than it may be restarted.
    #[error("the run cannot go on: {0}")]
    StageGaveUp(String),
    /// `--stage NAME=COMMAND` names a stage twice or one the run does not start
    /// (the message names the stage and what the run starts).
    #[error("{0}")]
    StageOverride(String),
    /// SIGINT/SIGTERM stopped the run.
    #[error("interrupted")]
    Interrupted,
    /// The replay did not finish in time (`--timeout-s`).
    #[error("the replay did not finish within {timeout_s} s")]
    TimedOut {
        /// The timeout, s.
        timeout_s: f64,
    },
    /// With a vehicle: it did not arrive.
    #[error("the vehicle did not arrive at the goal")]
    NotArrived,
    /// plannerd published nothing.
    #[error("plannerd published no route event")]
    NoRouteEvent,
    /// The last route event carries no reached route.
    #[error("the route failed: the last route event is {event} with outcome {outcome}{why}")]
    RouteFailed {
        /// The last event's name.
        event: &'static str,
        /// Its outcome's name.
        outcome: &'static str,
        /// Its failure flags in words, after `: `, or empty.
        why: String,
    },
    /// `vctp demo`: its scenario cannot be generated.
    #[error("cannot generate the hidden-object scenario")]
    DemoScenario(#[source] terrain::scenario::ScenarioError),
    /// `vctp demo`: its recording cannot be written.
    #[error("cannot write {}", path.display())]
    DemoRecording {
        /// The temporary recording.
        path: PathBuf,
        /// Why.
        #[source]
        source: terrain::recording::RecordingError,
    },
    /// `vctp demo`: the routes did not go planned → withdrawn → repaired.
    #[error("the demo did not show planned → withdrawn → repaired (route events: {0:?})")]
    NoRepair(Vec<&'static str>),
    /// `vctp demo`: the vehicle did not arrive on a route repaired from its pose.
    #[error(
        "the vehicle did not reach the goal having repaired from its own pose \
         (arrived {arrived}×, {goal_distance} from the goal, repairs from the vehicle: \
         {repairs_from_vehicle:?})"
    )]
    NoArrivalAfterRepair {
        /// Arrivals.
        arrived: usize,
        /// The final distance to the goal in words.
        goal_distance: String,
        /// For each repair, whether it began at the vehicle.
        repairs_from_vehicle: Vec<bool>,
    },
}
