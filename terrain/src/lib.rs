//! The terrain model of VCTP (docs/design.md §2, §3, §9), the ground floor of the
//! workspace: grid geometry, per-cell layers and flags, bilinear sampling, obstruction
//! stamping, increments with exact change sets, the surface catalogue with Bekker
//! sinkage, vehicle and policy parameters, heading bins, the storage of the query
//! field ([`QueryField`], computed by costd, read by plannerd), MCAP recordings of increments
//! (the recording format) and the paper's scenario families. Everything except
//! [`recording`] and [`config_files`] is pure: no IPC, no file I/O. It may depend only
//! on `ipc-types` (for the wire cell layout) plus serde, toml, mcap, nalgebra,
//! thiserror, tracing (and libc for non-blocking opens): no iceoryx2 directly, no clap,
//! no sensor formats (`.ci/run` checks it).

pub mod catalogue;
pub mod config_files;
pub mod error;
pub mod grid;
pub mod heading;
pub mod increment;
pub mod map;
pub mod query_field;
pub mod recording;
pub mod scenario;
pub mod stamping;
pub mod vehicle;

pub use catalogue::{Surface, SurfaceCatalogue};
pub use error::MapError;
pub use grid::{BilinearStencil, GridGeometry};
pub use heading::Heading;
pub use increment::{Increment, ScenarioInfo};
pub use map::{ChangeSet, MapParams, Sample, TerrainMap};
pub use query_field::{CellRect, QueryField};
pub use recording::{Recording, RecordingError};
pub use vehicle::{ConfigError, Policy, VehicleParams};
