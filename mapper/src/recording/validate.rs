//! Replaying a recording into a [`TerrainMap`] to find the first bad increment.

use super::{Recording, RecordingError};
use crate::{GridGeometry, MapParams, TerrainMap};
use ipc_types::increment_flags;

/// [`validate_with`] with default [`MapParams`].
pub fn validate(rec: &Recording) -> Result<TerrainMap, RecordingError> {
    validate_with(rec, MapParams::default())
}

/// Applies every increment in order to a fresh map and returns the final map, or the
/// index of the first increment the map refuses. Also requires a non-empty recording,
/// `NEW_MAP` on increment 0 and non-decreasing `stamp_ns`. A replayer runs this
/// before publishing anything.
pub fn validate_with(rec: &Recording, params: MapParams) -> Result<TerrainMap, RecordingError> {
    let first = rec.increments.first().ok_or(RecordingError::Empty)?;
    if first.header.flags & increment_flags::NEW_MAP == 0 {
        return Err(RecordingError::FirstNotNewMap);
    }
    let h = &first.header;
    let geometry = GridGeometry {
        origin_x_m: h.origin_x_m,
        origin_y_m: h.origin_y_m,
        resolution_m: h.resolution_m,
        width: h.width,
        height: h.height,
    };
    let mut map = TerrainMap::new(geometry, h.map_id, params)
        .map_err(|cause| RecordingError::Increment { index: 0, cause })?;
    let mut previous_ns = 0u64;
    for (index, inc) in rec.increments.iter().enumerate() {
        let stamp_ns = inc.header.stamp_ns;
        if stamp_ns < previous_ns {
            return Err(RecordingError::StampDecreases {
                index,
                stamp_ns,
                previous_ns,
            });
        }
        previous_ns = stamp_ns;
        map.apply(&inc.header, &inc.cells)
            .map_err(|cause| RecordingError::Increment { index, cause })?;
    }
    Ok(map)
}
