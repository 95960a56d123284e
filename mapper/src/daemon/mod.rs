//! A map source on the pipeline's IPC (docs/ipc.md §§3–4): publishes increments
//! on `vctp/map/increments` and serves `vctp/map/snapshot` from the map it has
//! published. One implementation for every producer, so costd and plannerd cannot
//! tell them apart: the replayer (a recording), the mapper process (a ROS 2 bag,
//! [`run`]) and `vctp stress` (synthetic increments).
//!
//! [`MapSource`] is the publish-and-serve core, [`play`] the scheduled playback
//! loop around it, [`run`] the mapper process (`mapper::cli`, `vctp mapper`).

mod error;
pub mod gate;
mod live;
mod play;
pub mod resume;
mod run;
mod schedule;
mod snapshot;
mod source;

pub use error::SourceError;
pub use live::{run_live, LiveConfig, LiveError, LiveSummary};
pub use play::{check_params, play, PlayParams, PlaySummary};
pub use run::{
    fuse_bag_file, fuse_bag_file_into, load_self_box, run, MapperConfig, MapperError, MapperSummary,
};
pub use schedule::due_offset;
pub use snapshot::map_snapshot_header;
pub use source::MapSource;
