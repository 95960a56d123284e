//! `replayer`: plays an MCAP recording onto `vctp/map/increments` and serves
//! `vctp/map/snapshot` (`replayer::cli`, docs/ipc.md §8); the same as
//! `vctp replayer`.

use std::process::ExitCode;

fn main() -> ExitCode {
    use replayer::cli;
    stage::main("replayer", cli::ABOUT, cli::DEFAULT_LOG, cli::run)
}
