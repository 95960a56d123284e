//! `vctp conform STAGE [--json] -- COMMAND …`: runs a candidate implementation of a
//! stage between the project's reference stages and checks it against the
//! contract (docs/ipc.md), one check per rule with the section it tests; exit 0
//! only when every check passes (docs/deploy.md §5). The candidate is started as
//! `vctp run --stage` starts one: its words, `--prefix P` appended, `VCTP_PREFIX`.
//! Stages: `costd` ([`cost_stage`]) and `plannerd` ([`plan_stage`]).

mod cost_stage;
mod plan_stage;
mod report;
mod scene;

pub use report::{Check, Report};

use clap::{Args as ClapArgs, ValueEnum};
use std::ffi::OsString;

/// Why a conformance run could not be carried out (a failed check is not an
/// error: it is in the [`Report`]).
#[derive(Debug, thiserror::Error)]
pub enum ConformError {
    /// Starting a stage, or the prefix (the launcher's own error).
    #[error(transparent)]
    Launch(#[from] launcher::LaunchError),
    /// iceoryx2: the conformance harness's own ports.
    #[error(transparent)]
    Transport(#[from] ipc_types::transport::TransportError),
    /// The built-in test map.
    #[error("the conformance map: {0}")]
    Scenario(String),
    /// The reference field.
    #[error("the reference field: {0}")]
    Reference(#[from] ::costd::CostError),
    /// Writing the test map.
    #[error("cannot write the conformance map {}", path.display())]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: terrain::recording::RecordingError,
    },
    /// No command after `--`.
    #[error(
        "give the candidate's command after `--`, e.g. `vctp conform costd -- python3 my_costd.py`"
    )]
    NoCommand,
}

/// The stages `vctp conform` can check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Stage {
    /// The cost stage: map increments in, cost updates and snapshots out.
    Costd,
    /// The planning stage: goals and cost updates in, routes out.
    Plannerd,
}

/// Arguments of `vctp conform`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The stage the candidate implements.
    pub stage: Stage,
    /// The cost method: a costd candidate's field is compared with the reference
    /// field of this method; a plannerd candidate reads the reference costd's.
    #[arg(long, default_value = "vctp")]
    pub method: ::costd::Method,
    /// Policy the candidate runs under (give it the same in its command).
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Relative tolerance of K against the reference (reason bits are exact).
    #[arg(long, default_value_t = cost_stage::K_TOLERANCE, value_parser = ipc_types::bounds::bounded_f64(0.0, 1.0, ""))]
    pub k_tolerance: f64,
    /// costd: do not compare the field with the reference (a candidate with a cost
    /// model of its own); the snapshot after the restart is compared with its
    /// snapshot before the kill instead.
    #[arg(long)]
    pub no_field: bool,
    /// How long to wait for each step (the candidate connecting, answering), s.
    #[arg(long, default_value_t = 30.0, value_parser = ipc_types::bounds::duration_s(600.0))]
    pub timeout_s: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// The candidate's command (program and arguments; `--prefix P` is appended).
    #[arg(last = true, value_name = "COMMAND")]
    pub command: Vec<OsString>,
}

/// Runs the checks; returns the report (printed by [`run`]).
pub fn check(args: &Args) -> Result<Report, ConformError> {
    if args.command.is_empty() {
        return Err(ConformError::NoCommand);
    }
    // The harness kills the candidate on purpose: iceoryx2's warnings about the dead
    // node it leaves are expected, not news.
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    match args.stage {
        Stage::Costd => cost_stage::check(args),
        Stage::Plannerd => plan_stage::check(args),
    }
}

/// `vctp conform`: prints the report; returns the exit code (0 all passed, 1 not).
pub fn run(args: &Args) -> Result<u8, ConformError> {
    let report = check(args)?;
    report.print(args.json);
    Ok(if report.passed() { 0 } else { 1 })
}
