//! Process supervision for the pipeline: locating the stage binaries next to the
//! `vctp` executable (building them when run inside the workspace), starting each
//! stage as its own OS process under a unique iceoryx2 prefix, restarting a crashed
//! stage, forwarding termination and always reaping children; plus the live
//! timeline and summary of `vctp run` / `vctp demo`, whose commands are [`cli`].
//!
//! It may depend on the contract (iceoryx2 ports, prefixes, the parent watchdog),
//! the libraries whose configurations it passes on (`terrain`, `mapper` — whose
//! `cli::BagReadArgs` makes the bag mapper configuration of `vctp run --bag` —,
//! `plannerd`, `viewer`), `stage`, clap and thiserror (starting stages and `vctp
//! goal` fail with a [`LaunchError`], a run with a [`RunError`]); it starts the
//! stages as processes (`vctp <stage>`), never links their loops into its own. The
//! tools (`vctp stress`, `bench fusion --live`) and the `vctp` binary depend on it.

pub mod bumps;
pub mod cleanup;
pub mod cli;
mod error;
pub mod locate;
pub mod pipeline;
pub mod summary;
pub mod supervisor;
pub mod swap;
pub mod timeline;
pub mod vehicle;
pub mod viewer;

pub use error::{LaunchError, RunError};

pub use pipeline::{run_pipeline, LiveInput, PipelineOptions};
pub use timeline::Timeline;

/// An iceoryx2 prefix unique to this launcher run: `<VCTP_PREFIX_TAG>vctp<pid>_<µs>_`
/// (see [`ipc_types::transport::prefix_tag`]).
pub fn run_prefix() -> String {
    let us = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros() % 1_000_000_000_000)
        .unwrap_or(0);
    format!(
        "{}vctp{}_{us}_",
        ipc_types::transport::prefix_tag(),
        std::process::id()
    )
}
