//! Pieces shared by the subcommands: loading configuration files and replaying a
//! recording into its final map. Errors name the file.

use std::convert::Infallible;
use std::path::{Path, PathBuf};
use terrain::recording::{read_recording, Recording, RecordingError};
use terrain::{ChangeSet, MapParams, ScenarioInfo, TerrainMap};

/// Whether two paths name the same existing file (same device and inode).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// An output path that is one of the inputs ([`refuse_overwriting_inputs`]).
#[derive(Debug, thiserror::Error)]
#[error("{flag} {} is the input file {}: refusing to overwrite an input", out.display(), input.display())]
pub struct OverwriteError {
    /// The output flag (`--json`, `--out`, …).
    pub flag: String,
    /// The output path as given.
    pub out: PathBuf,
    /// The input it names.
    pub input: PathBuf,
}

/// Refuses an output path (`--json`, `--out`) that is one of the inputs (same
/// file by inode, whatever the spelling or links), so an input is never
/// overwritten.
pub fn refuse_overwriting_inputs(
    flag: &str,
    out: &Path,
    inputs: &[&Path],
) -> Result<(), OverwriteError> {
    match inputs.iter().find(|i| same_file(out, i)) {
        Some(input) => Err(OverwriteError {
            flag: flag.to_string(),
            out: out.to_path_buf(),
            input: input.to_path_buf(),
        }),
        None => Ok(()),
    }
}

pub use terrain::config_files::load_policy;

/// What stopped a replay: the recording, or the caller's step `E`.
#[derive(Debug, thiserror::Error)]
pub enum ReplayStepError<E: std::error::Error + 'static> {
    /// An increment does not apply (the error names it).
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// The caller's step failed.
    #[error(transparent)]
    Step(E),
}

/// A recording that could not be replayed ([`replay`]), naming the file.
#[derive(Debug, thiserror::Error)]
#[error("replaying recording {}", path.display())]
pub struct ReplayError<E: std::error::Error + 'static> {
    /// The recording.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: ReplayStepError<E>,
}

/// Applies every increment of `rec` (read from `path`) to a fresh map, calling
/// `each(map, changes)` after each; errors name the file and the increment.
pub fn replay<E: std::error::Error + 'static>(
    rec: &Recording,
    path: &Path,
    mut each: impl FnMut(&TerrainMap, &ChangeSet) -> Result<(), E>,
) -> Result<TerrainMap, ReplayError<E>> {
    terrain::recording::replay(rec, MapParams::default(), |_, map, changes| {
        each(map, changes).map_err(ReplayStepError::Step)
    })
    .map_err(|source| ReplayError {
        path: path.to_path_buf(),
        source,
    })
}

/// Why [`final_map`] failed.
#[derive(Debug, thiserror::Error)]
pub enum FinalMapError {
    /// The file is not a readable recording (the error names the file).
    #[error(transparent)]
    Read(#[from] RecordingError),
    /// It does not replay.
    #[error(transparent)]
    Replay(#[from] ReplayError<Infallible>),
}

/// Reads a recording and applies every increment to a fresh map.
pub fn final_map(path: &Path) -> Result<(TerrainMap, Option<ScenarioInfo>), FinalMapError> {
    let rec = read_recording(path)?;
    let map = replay(&rec, path, |_, _| Ok::<(), Infallible>(()))?;
    Ok((map, rec.scenario))
}

/// A length flag that takes metres or `auto` (`--resolution`, `--fill-edge`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MetresOrAuto {
    /// Chosen from the input (e.g. the measured point density).
    Auto,
    /// This many metres.
    Metres(f64),
}

impl MetresOrAuto {
    /// A clap value parser: `auto`, or metres within [lo, hi].
    pub fn parser(lo: f64, hi: f64) -> impl Fn(&str) -> Result<MetresOrAuto, String> + Clone {
        move |s: &str| {
            if s.trim().eq_ignore_ascii_case("auto") {
                return Ok(MetresOrAuto::Auto);
            }
            match s.trim().parse::<f64>() {
                Ok(v) if v.is_finite() && (lo..=hi).contains(&v) => Ok(MetresOrAuto::Metres(v)),
                _ => Err(format!(
                    "expected `auto` or metres in [{lo}, {hi}], got `{s}`"
                )),
            }
        }
    }
}
