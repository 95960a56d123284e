//! Pieces shared by the subcommands: loading configuration files and replaying a
//! recording into its final map. Errors name the file.

use anyhow::{Context, Result};
use mapper::recording::{read_recording, Recording};
use mapper::{ChangeSet, MapParams, ScenarioInfo, TerrainMap};
use std::path::Path;

pub use mapper::config_files::{load_catalogue, load_policy, load_vehicle};

/// Applies every increment of `rec` (read from `path`) to a fresh map, calling
/// `each(map, changes)` after each; errors name the file and the increment.
pub fn replay(
    rec: &Recording,
    path: &Path,
    mut each: impl FnMut(&TerrainMap, &ChangeSet) -> Result<()>,
) -> Result<TerrainMap> {
    mapper::recording::replay(rec, MapParams::default(), |_, map, changes| {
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
