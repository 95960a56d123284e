//! `vctp`: the vehicle-conditioned terrain planner's command line.
//!
//! Each subcommand lives in `src/commands/<name>.rs` with its own clap `Args` and a
//! `run(args) -> anyhow::Result<()>`; this file only parses and dispatches.

mod commands;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Vehicle-conditioned terrain planning for off-road ground vehicles.
#[derive(Parser)]
#[command(name = "vctp", version, about)]
struct Cli {
    /// Log filter (tracing EnvFilter syntax), e.g. `info` or `costd=debug`.
    #[arg(long, global = true, env = "VCTP_LOG", default_value = "warn")]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_new(&cli.log)
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    let result: anyhow::Result<()> = match cli.command {};
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
