//! `vctp`: the vehicle-conditioned terrain planner's command line.
//!
//! Each subcommand lives in `src/commands/<name>.rs` with its own clap `Args` and a
//! `run(args) -> anyhow::Result<()>`; this file only parses and dispatches.

mod commands;
mod launcher;
mod plot;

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
enum Command {
    /// Run replayer, costd and plannerd as separate processes on a recording, with a
    /// live timeline and a final summary.
    Run(commands::run::Args),
    /// Demo: the hidden-object scenario planned, withdrawn when the obstruction
    /// appears, and repaired (exit 0 only if that happened).
    Demo(commands::demo::Args),
    /// Stress the pipeline with synthetic increments and print the end-to-end
    /// latency distribution per stage.
    Stress(commands::stress::Args),
    /// Inspect map recordings.
    Map {
        #[command(subcommand)]
        command: commands::map_info::MapCommand,
    },
    /// Print the surface catalogue with each surface's sinkage z and cost c for the
    /// configured vehicle.
    Catalogue(commands::catalogue::Args),
    /// Generate a simulation scenario (paper Sec. IV-B) as an MCAP recording.
    Scenario(commands::scenario::Args),
    /// Compile a recording's eight-heading query field (JSON), or check selective
    /// updates against full rebuilds (`--check-selective`).
    Field(commands::field::Args),
    /// Plan on the final map of a recording: one-screen summary, optional JSON (exit
    /// code per outcome class, see `vctp plan --help`).
    Plan(commands::plan::Args),
    /// Reproduce the paper's simulation studies (sim, joint, body, updates, width)
    /// with our numbers beside the paper's, verdicts, CSV/JSON and figures.
    Experiments(commands::experiments::Args),
    /// Performance benchmarks (SPEC §10).
    Bench {
        #[command(subcommand)]
        command: commands::bench::BenchCmd,
    },
}

/// Restores the default SIGPIPE action, so that `vctp ... | head` ends quietly
/// like any Unix tool instead of panicking in `println!` on a closed pipe.
#[allow(unsafe_code)]
fn default_sigpipe() {
    // SAFETY: called first thing in main, before any thread exists; `signal` with
    // SIG_DFL installs no handler code and touches no Rust state.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    default_sigpipe();
    let cli = Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_new(&cli.log)
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    // The launcher passes the filter on to the stages it starts through `VCTP_LOG`,
    // so `vctp --log info run ...` reaches replayer, costd and plannerd too.
    std::env::set_var("VCTP_LOG", &cli.log);
    let result: anyhow::Result<()> = match cli.command {
        Command::Run(args) => commands::run::run(args),
        Command::Demo(args) => commands::demo::run(args),
        Command::Stress(args) => commands::stress::run(args),
        Command::Map { command } => commands::map_info::run(command),
        Command::Catalogue(args) => commands::catalogue::run(args),
        Command::Scenario(args) => commands::scenario::run(args),
        Command::Field(args) => commands::field::run(args),
        // `vctp plan` has its own exit codes per outcome class.
        Command::Plan(args) => return commands::plan::main(args),
        Command::Experiments(args) => commands::experiments::run(args),
        Command::Bench { command } => commands::bench::run(command),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
