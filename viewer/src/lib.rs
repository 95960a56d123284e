//! The live Foxglove view of the VCTP pipeline (docs/design.md §8.1; ARCHITECTURE.md,
//! "viewer"): a stage that observes the pipeline's streams and serves them, through
//! the Foxglove SDK, on a Foxglove WebSocket (protocol v1, subprotocol
//! `foxglove.sdk.v1`) and/or records them to MCAP. Its channels (topic, schema,
//! content): docs/design.md §8.1.
//!
//! Pure conversions (`layers`, `scene`, `footprint`, `rate`, `state`, `msg`) are
//! separate from the I/O (`sink`: the Foxglove SDK; `daemon`: iceoryx2).
//!
//! It may depend on the contract, the terrain model and the Foxglove SDK; not on the
//! algorithm crates (costd, plannerd, mapper). Only `vctp` and the launcher use it.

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
