//! Pieces shared by the subcommands: loading configuration files and replaying a
//! recording into its final map. Errors name the file.

use anyhow::{bail, Context, Result};
use mapper::recording::{read_recording, Recording};
use mapper::{
    ChangeSet, MapParams, Policy, ScenarioInfo, SurfaceCatalogue, TerrainMap, VehicleParams,
};
use std::path::Path;

/// A policy by built-in name, or from a TOML file (errors name the file).
pub fn load_policy(spec: &str) -> Result<Policy> {
    if let Ok(p) = Policy::builtin(spec) {
        return Ok(p);
    }
    let path = Path::new(spec);
    if !path.exists() {
        bail!("unknown policy `{spec}` (built-in: A, B, D, E, F; or a path to a TOML file)");
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading policy file {}", path.display()))?;
    Policy::from_toml(&text, &path.display().to_string())
        .with_context(|| format!("policy file {}", path.display()))
}

/// The shipped vehicle, or one from a TOML file (errors name the file).
pub fn load_vehicle(path: Option<&Path>) -> Result<VehicleParams> {
    let Some(path) = path else {
        return Ok(VehicleParams::default());
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading vehicle file {}", path.display()))?;
    VehicleParams::from_toml(&text).with_context(|| format!("vehicle file {}", path.display()))
}

/// The shipped surface catalogue, or one from a TOML file (errors name the file).
pub fn load_catalogue(path: Option<&Path>) -> Result<SurfaceCatalogue> {
    let Some(path) = path else {
        return Ok(SurfaceCatalogue::builtin());
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading surface catalogue {}", path.display()))?;
    SurfaceCatalogue::from_toml(&text)
        .with_context(|| format!("surface catalogue {}", path.display()))
}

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
