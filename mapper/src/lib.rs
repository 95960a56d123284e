//! The terrain map model of VCTP (docs/design.md §2, §3, §9): grid geometry, per-cell layers
//! and flags, bilinear sampling, obstruction stamping, increments with exact change
//! sets, the surface catalogue with Bekker sinkage, vehicle and policy parameters,
//! MCAP recordings of increments and the paper's scenario families.
//!
//! Everything except [`recording`] and [`sensors::ros2::bag`] is pure: no IPC, no
//! file I/O.

pub mod catalogue;
pub mod config_files;
pub mod daemon;
pub mod error;
pub mod grid;
pub mod heading;
pub mod increment;
pub mod map;
pub mod recording;
pub mod scenario;
pub mod sensors;
pub mod stamping;
pub mod vehicle;

pub use catalogue::{Surface, SurfaceCatalogue};
pub use error::MapError;
pub use grid::{BilinearStencil, GridGeometry};
pub use heading::Heading;
pub use increment::{Increment, ScenarioInfo};
pub use map::{ChangeSet, MapParams, Sample, TerrainMap};
pub use recording::{Recording, RecordingError};
pub use vehicle::{ConfigError, Policy, VehicleParams};
