//! Writing a map made in one piece (`vctp map from-las`, `vctp map from-dem`): its
//! one `NEW_MAP` increment as a normal recording, then the summary `vctp map info`
//! would print of it.

use crate::map_info::{summarize, MapSummary};
use std::path::Path;
use terrain::config_files::{load_vehicle, ConfigFileError};
use terrain::recording::{write_recording, Recording, RecordingError};
use terrain::{Increment, SurfaceCatalogue, TerrainMap};

/// What was written.
pub struct Written {
    /// The recording's summary (as `vctp map info`).
    pub summary: MapSummary,
    /// Lowest observed support, m.
    pub z_min_m: Option<f32>,
    /// Highest observed upper height, m.
    pub z_max_m: Option<f32>,
}

/// Why [`write_new_map`] failed.
#[derive(Debug, thiserror::Error)]
pub enum WriteMapError {
    /// The recording could not be written.
    #[error("cannot write the recording")]
    Write(#[source] RecordingError),
    /// The default vehicle (for the summary) could not be loaded.
    #[error(transparent)]
    Vehicle(#[from] ConfigFileError),
}

/// Writes `increment` (the whole of `map` as one `NEW_MAP` patch) to `out` and
/// summarises it.
pub fn write_new_map(
    out: &Path,
    increment: Increment,
    map: &TerrainMap,
    cat: &SurfaceCatalogue,
) -> Result<Written, WriteMapError> {
    let rec = Recording {
        increments: vec![increment],
        scenario: None,
    };
    write_recording(out, &rec).map_err(WriteMapError::Write)?;
    let vehicle = load_vehicle(None)?;
    let summary = summarize(&out.display().to_string(), &rec, map, cat, &vehicle);
    let observed = |k: &usize| map.geometry_observed(*k);
    let zs = (0..map.geometry().len()).filter(observed);
    let z_min_m = zs.clone().map(|k| map.z_support()[k]).reduce(f32::min);
    let z_max_m = zs.map(|k| map.z_upper()[k]).reduce(f32::max);
    Ok(Written {
        summary,
        z_min_m,
        z_max_m,
    })
}
