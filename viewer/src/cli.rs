//! The view stage's command line (`vctp foxglove …`, what the launcher starts for
//! `vctp run|demo --foxglove/--record`) and the run behind it.

use crate::daemon::{self, ViewerConfig};
use std::net::SocketAddr;
use std::path::PathBuf;
use terrain::Heading;

/// One line of what the stage does (`--help`).
pub const ABOUT: &str = "The live Foxglove view: observes the pipeline's map, cost and route \
                         streams and serves them as foxglove.Grid / foxglove.SceneUpdate on a \
                         Foxglove WebSocket and/or records them to MCAP.";

/// Default log filter of the stage.
pub const DEFAULT_LOG: &str = "warn";

/// Default WebSocket address: loopback only, Foxglove's usual port.
pub const DEFAULT_LISTEN: &str = "127.0.0.1:8765";

/// Parses a `--listen` address (`IP:PORT`; only an IP, no host names, so nothing
/// is resolved). A non-loopback address is accepted but logged: the view is then
/// reachable from the network.
pub fn parse_listen(s: &str) -> Result<SocketAddr, String> {
    s.trim()
        .parse::<SocketAddr>()
        .map_err(|e| format!("`{s}` is not an IP:PORT address ({e}); e.g. {DEFAULT_LISTEN}"))
}

/// Parses a heading bin 0–7 (bin h faces 45°·h counter-clockwise from +x).
pub fn parse_heading(s: &str) -> Result<Heading, String> {
    let h = ipc_types::bounds::parse_u64_in(s, 0, 7, "heading bin")?;
    // 0..=7 fits in u8.
    Ok(Heading::new(u8::try_from(h).unwrap_or(0)))
}

/// The view stage's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// iceoryx2 prefix shared by the pipeline's processes.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Serve the Foxglove WebSocket on IP:PORT (port 0: any free port).
    #[arg(long, value_parser = parse_listen)]
    pub listen: Option<SocketAddr>,
    /// Record the same channels to this MCAP file (overwritten).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Heading bin (0–7; bin h faces 45°·h from +x) whose cost K is shown.
    #[arg(long, default_value = "0", value_parser = parse_heading)]
    pub heading: Heading,
    /// Vehicle TOML for the footprint (default: the built-in Table II vehicle).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Most grid messages per second per grid topic.
    #[arg(long, default_value_t = crate::rate::GRID_HZ,
          value_parser = ipc_types::bounds::bounded_f64(0.1, 50.0, "Hz"))]
    pub grid_hz: f64,
    /// Most route and vehicle scene updates per second.
    #[arg(long, default_value_t = crate::rate::SCENE_HZ,
          value_parser = ipc_types::bounds::bounded_f64(0.1, 100.0, "Hz"))]
    pub scene_hz: f64,
    /// Everything is sent again this often, s (for late viewers and seeking).
    #[arg(long, default_value_t = crate::rate::REFRESH_S,
          value_parser = ipc_types::bounds::bounded_f64(0.5, 3600.0, "s"))]
    pub refresh_s: f64,
}

/// The configuration the flags describe (the vehicle file loaded and checked).
pub fn config(args: &Args) -> anyhow::Result<ViewerConfig> {
    if args.listen.is_none() && args.record.is_none() {
        anyhow::bail!("nothing to do: give --listen IP:PORT and/or --record FILE.mcap");
    }
    if let Some(addr) = args.listen.filter(|a| !a.ip().is_loopback()) {
        tracing::warn!("the Foxglove view on {addr} is reachable from the network");
    }
    let vehicle = terrain::config_files::load_vehicle(args.vehicle.as_deref())?;
    Ok(ViewerConfig {
        prefix: args.prefix.clone(),
        listen: args.listen,
        record: args.record.clone(),
        heading: args.heading,
        vehicle,
        grid_hz: args.grid_hz,
        scene_hz: args.scene_hz,
        refresh: ipc_types::bounds::duration("--refresh-s", args.refresh_s)?,
        ..ViewerConfig::default()
    })
}

/// Runs the stage until SIGINT/SIGTERM; prints its counters as one JSON line on
/// stdout when it stops.
pub fn run(args: Args) -> anyhow::Result<()> {
    ipc_types::transport::parent::run_stage(args.prefix.as_deref(), |shutdown| {
        let counters = daemon::run(&config(&args)?, shutdown)?;
        println!("{}", serde_json::to_string(&counters)?);
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_parse_and_refuse_what_they_must() {
        assert_eq!(parse_listen(DEFAULT_LISTEN).map(|a| a.port()), Ok(8765));
        assert!(parse_listen("[::1]:0").is_ok());
        assert!(
            parse_listen("localhost:8765").is_err(),
            "no name resolution"
        );
        assert!(parse_listen("127.0.0.1").is_err());
        assert_eq!(parse_heading("7").map(Heading::bin), Ok(7));
        assert!(parse_heading("8").is_err());
        assert!(parse_heading("-1").is_err());
    }
}
