//! The launcher's typed error: starting stages ([`crate::supervisor`],
//! [`crate::locate`]), the stress base map ([`crate::bumps`]) and `vctp goal`;
//! each message names the stage, the file, the prefix, the flag or the goal.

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
