//! The live Foxglove view of the VCTP pipeline (docs/design.md §8 "Looking at a
//! run"; ARCHITECTURE.md, "viewer"): a stage that observes the pipeline's streams
//! and serves them, through the Foxglove SDK, on a Foxglove WebSocket
//! (protocol v1, subprotocol `foxglove.sdk.v1`) and/or records them to MCAP.
//!
//! Channels (all JSON with the official JSON schemas of `docs/foxglove-schemas/`,
//! frame `map`):
//!
//! | topic | schema | content |
//! |---|---|---|
//! | `/vctp/map/support_elevation` | `foxglove.Grid` | z_support, m (NaN unobserved) |
//! | `/vctp/map/surface` | `foxglove.Grid` | surface id |
//! | `/vctp/map/confidence` | `foxglove.Grid` | surface-ID confidence |
//! | `/vctp/map/obstruction` | `foxglove.Grid` | stamped obstruction 0/1 |
//! | `/vctp/cost/k` | `foxglove.Grid` | K of one heading bin (NaN inadmissible) and the reasons bitmask |
//! | `/vctp/scene/route` | `foxglove.SceneUpdate` | the route (withdrawn: red) |
//! | `/vctp/scene/vehicle` | `foxglove.SceneUpdate` | footprint, clearance, contacts, heading |
//! | `/vctp/scene/obstruction` | `foxglove.SceneUpdate` | obstruction cells (revealed: red) |
//!
//! Pure conversions (`layers`, `scene`, `footprint`, `rate`, `state`, `msg`) are
//! separate from the I/O (`sink`: the Foxglove SDK; `daemon`: iceoryx2).

pub mod cli;
pub mod daemon;
pub mod error;
pub mod footprint;
pub mod layers;
pub mod msg;
pub mod rate;
pub mod scene;
pub mod schema;
pub mod sink;
pub mod state;

pub use daemon::{run, ViewerConfig};
pub use error::ViewerError;
