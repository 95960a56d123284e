//! The base maps a stress run lays its bumps on: the built-in map (the final map
//! of the surface-avoidance scenario, 24k cells) or the final map of any recording
//! (`--map REC.mcap`, its scenario record or `--start`/`--goal` giving the route),
//! or, for sweeps, a rough-terrain map generated in memory (`rough:SIZE_M`:
//! `terrain::scenario::rough`, 0.2 m cells, seed 1, the same map as `vctp scenario
//! rough --size-m SIZE_M`).

use super::session::Base;
use anyhow::{bail, Result};
use launcher::bumps::builtin_base;
use offline::common::final_map;
use std::path::Path;
use terrain::scenario::rough::{self, RoughParams};
use terrain::{MapParams, ScenarioInfo, TerrainMap};

/// The built-in base map.
pub(super) fn builtin() -> Result<Base> {
    let (map, info) = builtin_base()?;
    Ok(Base {
        label: "builtin".into(),
        map,
        info,
    })
}

/// The final map of the recording at `path`; the route from `start`
/// (x, y, heading in degrees) to `goal` (x, y), each defaulting to the recording's
/// scenario record.
pub(super) fn recording(
    path: &Path,
    start: Option<[f64; 3]>,
    goal: Option<[f64; 2]>,
) -> Result<Base> {
    let (map, record) = final_map(path)?;
    let observed = map.geometry().len()
        - map
            .flags()
            .iter()
            .filter(|f| **f & ipc_types::cell_flags::GEOMETRY_OBSERVED == 0)
            .count();
    if observed == 0 {
        bail!("{}: the final map has no observed cell", path.display());
    }
    let (start, goal) = match (start, goal, &record) {
        (Some(s), Some(g), _) => (s, g),
        (s, g, Some(r)) => (
            s.unwrap_or([r.start_x_m, r.start_y_m, r.start_psi_deg]),
            g.unwrap_or([r.goal_x_m, r.goal_y_m]),
        ),
        (None, _, None) => bail!(
            "{}: no scenario record; give --start X,Y,PSI_DEG",
            path.display()
        ),
        (_, None, None) => bail!("{}: no scenario record; give --goal X,Y", path.display()),
    };
    let label = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string());
    Ok(Base {
        label,
        map,
        info: ScenarioInfo {
            family: record
                .as_ref()
                .map_or_else(|| "recording".into(), |r| r.family.clone()),
            variant: record.as_ref().map_or(0, |r| r.variant),
            start_x_m: start[0],
            start_y_m: start[1],
            start_psi_deg: start[2],
            goal_x_m: goal[0],
            goal_y_m: goal[1],
        },
    })
}

/// The rough-terrain map of edge `size_m` (0.2 m cells, seed 1), corner to corner.
pub(super) fn rough(size_m: f64) -> Result<Base> {
    let r = rough::generate(&RoughParams {
        size_m,
        ..RoughParams::default()
    })?;
    let Some(first) = r.increments.first() else {
        bail!("rough map of {size_m} m has no increments");
    };
    let mut map = TerrainMap::new(r.geometry, first.header.map_id, MapParams::default())?;
    for inc in &r.increments {
        map.apply(&inc.header, &inc.cells)?;
    }
    Ok(Base {
        label: format!("rough {size_m} m"),
        map,
        info: r.info,
    })
}
