//! `costd`: the cost daemon (`costd::cli`, `costd::daemon`, docs/ipc.md §8); the
//! same as `vctp costd`.

use std::process::ExitCode;

fn main() -> ExitCode {
    use costd::cli;
    stage::main("costd", cli::ABOUT, cli::DEFAULT_LOG, cli::run)
}
