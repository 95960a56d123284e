//! `plannerd`: the planner daemon of the VCTP pipeline (`plannerd::cli`, docs/ipc.md
//! §8); the same as `vctp plannerd`.

use std::process::ExitCode;

fn main() -> ExitCode {
    use plannerd::cli;
    stage::main("plannerd", cli::ABOUT, cli::DEFAULT_LOG, cli::run)
}
