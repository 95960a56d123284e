//! The terrain map model of VCTP (docs/design.md §2, §3, §9): grid geometry, per-cell layers
//! and flags, bilinear sampling, obstruction stamping, increments with exact change
//! sets, the surface catalogue with Bekker sinkage, vehicle and policy parameters,
//! MCAP recordings of increments and the paper's scenario families.
//!
//! Point-cloud fusion ([`fusion`]) turns registered range data into increments;
//! [`survey`] reads LAS/LAZ survey files into it, [`sensors::ros2`] ROS 2 bags.
//! [`daemon`] is the map source on the pipeline's IPC (replayer, mapper process).
//!
//! Everything except [`recording`], [`config_files`], `survey::read`,
//! [`sensors::ros2::bag`] and [`daemon`] is pure: no IPC, no file I/O.

pub mod catalogue;
pub mod cli;
pub mod config_files;
pub mod daemon;
pub mod error;
pub mod fusion;
pub mod grid;
pub mod heading;
pub mod increment;
pub mod map;
pub mod recording;
pub mod scenario;
pub mod sensors;
pub mod stamping;
pub mod survey;
pub mod vehicle;

pub use catalogue::{Surface, SurfaceCatalogue};
pub use error::MapError;
pub use grid::{BilinearStencil, GridGeometry};
pub use heading::Heading;
pub use increment::{Increment, ScenarioInfo};
pub use map::{ChangeSet, MapParams, Sample, TerrainMap};
pub use recording::{Recording, RecordingError};
pub use vehicle::{ConfigError, Policy, VehicleParams};
