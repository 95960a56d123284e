//! An owned increment (header + cells) and the scenario description that travels
//! with a recording.

use ipc_types::{MapCell, MapIncrementHeader};

/// One map increment: a rectangular patch replacing the same cells of the map.
#[derive(Debug, Clone, PartialEq)]
pub struct Increment {
    /// The 88-byte contract header.
    pub header: MapIncrementHeader,
    /// `patch_w × patch_h` cells, row-major within the patch.
    pub cells: Vec<MapCell>,
}

/// A scenario's start pose and goal (the `vctp.scenario` MCAP metadata record).
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioInfo {
    /// Family name, e.g. `hidden-object`.
    pub family: String,
    /// Variant number.
    pub variant: u32,
    /// Start x, m.
    pub start_x_m: f64,
    /// Start y, m.
    pub start_y_m: f64,
    /// Start heading, degrees (0 = +x, counter-clockwise).
    pub start_psi_deg: f64,
    /// Goal x, m.
    pub goal_x_m: f64,
    /// Goal y, m.
    pub goal_y_m: f64,
}
