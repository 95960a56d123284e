//! Pieces shared by the subcommands: loading configuration files and replaying a
//! recording into its final map. Errors name the file.

use anyhow::{Context, Result};
use std::path::Path;
use terrain::recording::{read_recording, Recording};
use terrain::{ChangeSet, MapParams, ScenarioInfo, TerrainMap};

/// Whether two paths name the same existing file (same device and inode).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// Refuses an output path (`--json`, `--out`) that is one of the inputs (same
/// file by inode, whatever the spelling or links), so an input is never
/// overwritten.
pub fn refuse_overwriting_inputs(flag: &str, out: &Path, inputs: &[&Path]) -> Result<()> {
    if let Some(input) = inputs.iter().find(|i| same_file(out, i)) {
        anyhow::bail!(
            "{flag} {} is the input file {}: refusing to overwrite an input",
            out.display(),
            input.display()
        );
    }
    Ok(())
}

pub use terrain::config_files::load_policy;

/// Applies every increment of `rec` (read from `path`) to a fresh map, calling
/// `each(map, changes)` after each; errors name the file and the increment.
pub fn replay(
    rec: &Recording,
    path: &Path,
    mut each: impl FnMut(&TerrainMap, &ChangeSet) -> Result<()>,
) -> Result<TerrainMap> {
    terrain::recording::replay(rec, MapParams::default(), |_, map, changes| {
        each(map, changes)
    })
    .with_context(|| format!("replaying recording {}", path.display()))
}

/// Reads a recording and applies every increment to a fresh map.
pub fn final_map(path: &Path) -> Result<(TerrainMap, Option<ScenarioInfo>)> {
    // RecordingError already names the file.
    let rec = read_recording(path)?;
    let map = replay(&rec, path, |_, _| Ok(()))?;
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
