//! Scenario maps for the studies, built in memory from `terrain::scenario`.

use anyhow::{Context, Result};
use plannerd::Obstacles;
use plannerd::Pose;
use terrain::recording::Recording;
use terrain::scenario::{self, Family};
use terrain::{MapParams, ScenarioInfo, TerrainMap};

/// One scenario variant's final map with its obstacles and endpoints.
pub(super) struct ScenarioMap {
    /// Family.
    pub family: Family,
    /// Variant.
    pub variant: u32,
    /// Start, goal.
    pub info: ScenarioInfo,
    /// The map after every increment.
    pub map: TerrainMap,
    /// Its obstruction layer.
    pub obstacles: Obstacles,
}

impl ScenarioMap {
    /// The start pose.
    pub(super) fn start(&self) -> Pose {
        start_pose(&self.info)
    }

    /// The goal, m.
    pub(super) fn goal(&self) -> (f64, f64) {
        (self.info.goal_x_m, self.info.goal_y_m)
    }
}

/// The start pose of a scenario.
pub(super) fn start_pose(info: &ScenarioInfo) -> Pose {
    Pose {
        x_m: info.start_x_m,
        y_m: info.start_y_m,
        psi_rad: info.start_psi_deg.to_radians(),
    }
}

/// The scenario as a recording (increments + metadata).
pub(super) fn recording(family: Family, variant: u32) -> Result<Recording> {
    let s = scenario::generate(family, variant)
        .with_context(|| format!("generating {family} variant {variant}"))?;
    Ok(Recording {
        increments: s.increments,
        scenario: Some(s.info),
    })
}

/// The map after the first `upto` increments of a recording (all when `None`).
pub(super) fn replay_prefix(rec: &Recording, upto: Option<usize>) -> Result<TerrainMap> {
    let n = upto.unwrap_or(rec.increments.len());
    let prefix = Recording {
        increments: rec.increments[..n.min(rec.increments.len())].to_vec(),
        scenario: rec.scenario.clone(),
    };
    terrain::recording::replay(&prefix, MapParams::default(), |_, _, _| {
        Ok::<(), terrain::recording::RecordingError>(())
    })
    .context("replaying a scenario")
}

/// Builds a variant's final map.
pub(super) fn build(family: Family, variant: u32) -> Result<ScenarioMap> {
    build_with(family, variant, &|_, _, _| {})
}

/// Builds a variant's final map with every cell first passed through `edit` (its
/// centre x, y in m): the sensitivity study's scaled slopes and moved roads.
pub(super) fn build_with(
    family: Family,
    variant: u32,
    edit: &dyn Fn(f64, f64, &mut ipc_types::increment::MapCell),
) -> Result<ScenarioMap> {
    let mut rec = recording(family, variant)?;
    for inc in &mut rec.increments {
        let h = inc.header;
        let r = f64::from(h.resolution_m);
        for (k, c) in inc.cells.iter_mut().enumerate() {
            let (i, j) = (
                h.patch_i0 as usize + k % h.patch_w.max(1) as usize,
                h.patch_j0 as usize + k / h.patch_w.max(1) as usize,
            );
            edit(
                h.origin_x_m + (i as f64 + 0.5) * r,
                h.origin_y_m + (j as f64 + 0.5) * r,
                c,
            );
        }
    }
    let map = replay_prefix(&rec, None)?;
    let info = rec
        .scenario
        .context("internal: a generated scenario has no metadata")?;
    Ok(ScenarioMap {
        family,
        variant,
        info,
        obstacles: Obstacles::from_map(&map),
        map,
    })
}
