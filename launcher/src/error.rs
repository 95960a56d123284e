//! The launcher's typed error: starting stages ([`crate::supervisor`],
//! [`crate::locate`]) and the stress base map ([`crate::bumps`]); each message
//! names the stage, the file, the prefix or the flag.

use ipc_types::transport::TransportError;
use std::path::PathBuf;

/// Why a stage could not be started, the pipeline not brought up, or the bump
/// source not set up.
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
