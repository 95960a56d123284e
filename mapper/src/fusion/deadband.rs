//! The publish deadband of fusion (docs/design.md §12, "Publishing"): how far a
//! cell's fused values may move before the cell is published again. A receiver
//! holds exactly the published map (every increment is built from it), so a
//! cell left out is one whose published value stays as it is, not a lost update.

use ipc_types::{cell_flags, MapCell};

/// Largest change of a cell's values that is not published, per value. Flags and
/// surface ID changes are always published. `Default` (all 0): only the map's own
/// change tolerance (`terrain::MapParams::change_tolerance`) applies.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PublishDeadband {
    /// Support and upper heights, m.
    pub z_m: f32,
    /// Surface confidence γ (unitless, of [0, 1]).
    pub confidence: f32,
}

impl PublishDeadband {
    /// The live mapper's band (`mapper --points`): 5 mm of height (below a lidar's
    /// range noise) and 0.02 of γ. A cell re-observed with nothing new then
    /// publishes nothing; a slow drift is published once it exceeds the band.
    pub const LIVE: Self = Self {
        z_m: 0.005,
        confidence: 0.02,
    };

    /// Whether this band leaves every change to the map's own tolerance.
    pub fn is_exact(&self) -> bool {
        self.z_m == 0.0 && self.confidence == 0.0
    }

    /// Whether `new` must be published over the published `old` (both as
    /// `TerrainMap::cell` gives them: unobserved values normalised).
    pub fn exceeds(&self, old: &MapCell, new: &MapCell) -> bool {
        if old.flags != new.flags || old.surface != new.surface {
            return true;
        }
        let moved = |a: f32, b: f32, band: f32| match (a.is_nan(), b.is_nan()) {
            (true, true) => false,
            (false, false) => (a - b).abs() > band,
            _ => true,
        };
        let geometry = new.flags & cell_flags::GEOMETRY_OBSERVED != 0;
        let surface = new.flags & cell_flags::SURFACE_OBSERVED != 0;
        (geometry
            && (moved(old.z_support_m, new.z_support_m, self.z_m)
                || moved(old.z_upper_m, new.z_upper_m, self.z_m)))
            || (surface && moved(old.confidence, new.confidence, self.confidence))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(z: f32, up: f32, conf: f32) -> MapCell {
        MapCell {
            z_support_m: z,
            z_upper_m: up,
            confidence: conf,
            surface: 2,
            flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
            reserved: 0,
        }
    }

    #[test]
    fn changes_within_the_band_are_not_published() {
        let b = PublishDeadband::LIVE;
        let old = cell(1.0, 1.2, 0.9);
        assert!(!b.exceeds(&old, &cell(1.004, 1.196, 0.915)));
        assert!(b.exceeds(&old, &cell(1.006, 1.2, 0.9)));
        assert!(b.exceeds(&old, &cell(1.0, 1.2, 0.93)));
        assert!(b.exceeds(&old, &cell(1.0, f32::NAN, 0.9)));
        assert!(b.exceeds(&old, &MapCell { surface: 3, ..old }));
        assert!(b.exceeds(&old, &MapCell { flags: 0, ..old }));
        // The exact band publishes any change (the map's tolerance decides).
        assert!(PublishDeadband::default().exceeds(&old, &cell(1.0, 1.2, 0.9001)));
        assert!(!PublishDeadband::default().exceeds(&old, &old));
    }
}
