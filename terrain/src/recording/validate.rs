//! Replaying a recording into a [`TerrainMap`] to find the first bad increment.

use super::{Recording, RecordingError};
use crate::{ChangeSet, GridGeometry, MapParams, TerrainMap};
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
    replay(rec, params, |_, _, _| Ok(()))
}

/// Replays a recording like [`validate_with`], calling `each(index, map, changes)`
/// after every increment is applied; the first error (the recording's or the
/// callback's) stops the replay.
pub fn replay<E: From<RecordingError>>(
    rec: &Recording,
    params: MapParams,
    mut each: impl FnMut(usize, &TerrainMap, &ChangeSet) -> Result<(), E>,
) -> Result<TerrainMap, E> {
    let first = rec.increments.first().ok_or(RecordingError::Empty)?;
    if first.header.flags & increment_flags::NEW_MAP == 0 {
        return Err(RecordingError::FirstNotNewMap.into());
    }
    let h = &first.header;
    let mut map = TerrainMap::new(GridGeometry::of_increment(h), h.map_id, params)
        .map_err(|cause| RecordingError::Increment { index: 0, cause })?;
    let mut previous_ns = 0u64;
    for (index, inc) in rec.increments.iter().enumerate() {
        let stamp_ns = inc.header.stamp_ns;
        if stamp_ns < previous_ns {
            return Err(RecordingError::StampDecreases {
                index,
                stamp_ns,
                previous_ns,
            }
            .into());
        }
        previous_ns = stamp_ns;
        let changes = map
            .apply(&inc.header, &inc.cells)
            .map_err(|cause| RecordingError::Increment { index, cause })?;
        each(index, &map, &changes)?;
    }
    Ok(map)
}
