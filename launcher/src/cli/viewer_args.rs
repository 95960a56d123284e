//! The view flags shared by `vctp run` and `vctp demo` (`--foxglove [ADDR]`,
//! `--record OUT.mcap`, `--foxglove-heading H`).

use crate::viewer::ViewerOptions;
use clap::Args as ClapArgs;
use std::net::SocketAddr;
use std::path::PathBuf;
use terrain::Heading;

/// Flags of the Foxglove view.
#[derive(ClapArgs, Debug, Clone)]
pub struct ViewerArgs {
    /// Serve a live Foxglove view of the run on a WebSocket at ADDR (IP:PORT;
    /// default 127.0.0.1:8765, loopback only): map layers and the chosen heading's
    /// K as foxglove.Grid, route, vehicle and obstructions as foxglove.SceneUpdate.
    #[arg(long, value_name = "ADDR", num_args = 0..=1,
          default_missing_value = viewer::cli::DEFAULT_LISTEN, value_parser = viewer::cli::parse_listen)]
    pub foxglove: Option<SocketAddr>,
    /// Record the view's channels (official Foxglove schemas) to this MCAP file.
    #[arg(long, value_name = "OUT.mcap")]
    pub record: Option<PathBuf>,
    /// Heading bin (0–7; bin h faces 45°·h from +x) whose cost K the view shows.
    #[arg(long, value_name = "H", default_value = "0", value_parser = viewer::cli::parse_heading)]
    pub foxglove_heading: Heading,
}

impl ViewerArgs {
    /// The view to start, if any was asked for.
    pub fn options(&self) -> Option<ViewerOptions> {
        (self.foxglove.is_some() || self.record.is_some()).then(|| ViewerOptions {
            listen: self.foxglove,
            record: self.record.clone(),
            heading: self.foxglove_heading,
        })
    }
}
