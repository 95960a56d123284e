//! `mapper`: fuses a ROS 2 bag into map increments, publishes them on
//! `vctp/map/increments` and serves `vctp/map/snapshot` (`mapper::cli`,
//! `mapper::daemon`, docs/ipc.md §8); the same as `vctp mapper`.

use std::process::ExitCode;

fn main() -> ExitCode {
    use mapper::cli;
    stage::main("mapper", cli::ABOUT, cli::DEFAULT_LOG, cli::run)
}
