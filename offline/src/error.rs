//! The typed error of the offline commands: what each `run` returns, one message
//! per cause, naming the input or the flag (the binary prints it with its causes).

use crate::common::{OverwriteError, ReplayError};
use crate::field::{SelectiveError, WriteJsonError};
use crate::map_output::WriteMapError;
use std::convert::Infallible;
use std::path::PathBuf;
use terrain::config_files::{ConfigFileError, MAX_CONFIG_BYTES};
use terrain::recording::RecordingError;

/// Why an offline command (`vctp field`, `vctp catalogue`, `vctp map …`) failed.
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    /// An output flag names an input.
    #[error(transparent)]
    Overwrite(#[from] OverwriteError),
    /// A configuration file (policy, vehicle, catalogue, support; the error names it).
    #[error(transparent)]
    Config(#[from] ConfigFileError),
    /// A recording cannot be read or written (the error names the file).
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// A recording does not replay.
    #[error(transparent)]
    Replay(#[from] ReplayError<Infallible>),
    /// A report or field cannot be serialised.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A map recording made in one piece cannot be written.
    #[error(transparent)]
    WriteMap(#[from] WriteMapError),
    /// `vctp field` without `--json` or `--check-selective`.
    #[error("nothing to do: give --json OUT.json and/or --check-selective")]
    NothingToDo,
    /// The recording holds no increment.
    #[error("{}: the recording has no increments", .0.display())]
    Empty(PathBuf),
    /// The field cannot be compiled.
    #[error(transparent)]
    Cost(#[from] costd::CostError),
    /// `--check-selective` failed to run.
    #[error(transparent)]
    Selective(#[from] SelectiveError),
    /// `--check-selective` found differences.
    #[error("selective update differs from the full rebuild at increment(s) {0:?}")]
    Differs(Vec<usize>),
    /// `vctp field --json` cannot write its file.
    #[error("writing {}", path.display())]
    WriteJson {
        /// The output file.
        path: PathBuf,
        /// Why.
        #[source]
        source: WriteJsonError,
    },
    /// Reading or fusing a ROS 2 bag (the error names the input).
    #[error(transparent)]
    Bag(#[from] mapper::daemon::MapperError),
    /// Reading a DEM or building its map (the error names the file).
    #[error(transparent)]
    Dem(#[from] mapper::dem::DemFileError),
    /// Reading or fusing a survey file (the error names it).
    #[error(transparent)]
    Las(#[from] mapper::survey::LasError),
    /// `--start-fill` is not two numbers.
    #[error("--start-fill `{value}`: expected X,Y in metres")]
    StartFill {
        /// The value given.
        value: String,
        /// The number that did not parse, if one did not.
        #[source]
        source: Option<std::num::ParseFloatError>,
    },
    /// A coordinate flag is out of range.
    #[error(transparent)]
    Bounds(#[from] ipc_types::bounds::BoundsError),
    /// The class table file cannot be read.
    #[error("cannot read class table {}", path.display())]
    ClassTableRead {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The class table file is not a small regular file.
    #[error("class table {}: not a regular file of at most {MAX_CONFIG_BYTES} bytes", path.display())]
    ClassTableFile {
        /// The file.
        path: PathBuf,
    },
    /// The class table file's content.
    #[error("{}", path.display())]
    ClassTableParse {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: mapper::survey::ClassTableError,
    },
    /// The built-in class table.
    #[error(transparent)]
    Classes(#[from] mapper::survey::ClassTableError),
    /// `vctp scenario FAMILY`: the family is neither a scenario family nor `rough`.
    #[error("{0}, or rough (terrain at scale)")]
    Family(terrain::scenario::ScenarioError),
    /// `vctp scenario FAMILY --variant N` cannot be generated.
    #[error("cannot generate {family} variant {variant}")]
    Scenario {
        /// The family.
        family: terrain::scenario::Family,
        /// The variant asked for.
        variant: u32,
        /// Why.
        #[source]
        source: terrain::scenario::ScenarioError,
    },
    /// `vctp scenario rough` cannot generate its map (its flags are out of range).
    #[error("cannot generate the rough map")]
    Rough(#[source] terrain::scenario::rough::RoughError),
    /// `vctp scenario --out FILE` cannot be written (the error names the file).
    #[error("cannot write the scenario recording")]
    WriteScenario(#[source] RecordingError),
}
