//! `vctp`: the vehicle-conditioned terrain planner's command line.
//!
//! Each subcommand is its own clap `Args` and a `run(args) -> anyhow::Result<()>` in
//! the library that owns it (`offline`, `launcher::cli`, `tools`); this file only
//! parses and dispatches. The
//! pipeline's stages are subcommands too (`vctp replayer|mapper|costd|plannerd …`, the
//! same flags and code as the stage programs): the launcher starts them by running
//! this executable again, so nothing needs building at run time.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Vehicle-conditioned terrain planning for off-road ground vehicles.
#[derive(Parser)]
#[command(name = "vctp", version, about)]
struct Cli {
    /// Log filter (tracing EnvFilter syntax), e.g. `info` or `costd=debug`
    /// [default: warn; the stage subcommands: their stage's default].
    #[arg(long, global = true, env = stage::LOG_ENV)]
    log: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run replayer, costd and plannerd as separate processes on a recording, with a
    /// live timeline and a final summary.
    Run(Box<launcher::cli::run::Args>),
    /// Send a goal to the plannerd of a running pipeline (`--prefix`), optionally
    /// waiting for its answer (`--wait`; exit code per outcome class).
    Goal(launcher::cli::goal::Args),
    /// What runs under a prefix: nodes (alive or dead), services, and the rate and
    /// newest message of each output stream.
    Status(launcher::cli::status::Args),
    /// Print the cost updates and route events of a running pipeline as they
    /// arrive (the `vctp run` timeline of any pipeline).
    Watch(launcher::cli::watch::Args),
    /// Check a foreign implementation of a stage against the contract:
    /// `vctp conform costd -- COMMAND …` (exit 0 only when every check passes).
    Conform(tools::conform::Args),
    /// Demo: the hidden-object scenario planned, withdrawn when the obstruction
    /// appears, and repaired (exit 0 only if that happened).
    Demo(launcher::cli::demo::Args),
    /// Stress the pipeline with synthetic increments and print the end-to-end
    /// latency distribution per stage.
    Stress(tools::stress::Args),
    /// Inspect map recordings, or make one from a LAS/LAZ survey file.
    Map {
        #[command(subcommand)]
        command: offline::map_info::MapCommand,
    },
    /// Print the surface catalogue with each surface's sinkage z and cost c for the
    /// configured vehicle.
    Catalogue(offline::catalogue::Args),
    /// Generate a simulation scenario (paper Sec. III-E) as an MCAP recording.
    Scenario(offline::scenario::Args),
    /// Compile a recording's eight-heading query field (JSON), or check selective
    /// updates against full rebuilds (`--check-selective`).
    Field(offline::field::Args),
    /// Plan on the final map of a recording: one-screen summary, optional JSON (exit
    /// code per outcome class, see `vctp plan --help`).
    Plan(tools::plan::Args),
    /// Reproduce the paper's simulation studies (sim, joint, body, updates, width)
    /// with our numbers beside the paper's, verdicts, CSV/JSON and figures.
    Experiments(tools::experiments::Args),
    /// Performance benchmarks (docs/design.md §10).
    Bench {
        #[command(subcommand)]
        command: tools::bench::BenchCmd,
    },
    /// The replayer stage (what `vctp run` starts): plays a recording onto
    /// vctp/map/increments and serves vctp/map/snapshot.
    Replayer(replayer::cli::Args),
    /// The mapper stage (what `vctp run --bag` starts): fuses a ROS 2 bag and
    /// publishes it like the replayer.
    Mapper(mapper::cli::Args),
    /// The cost daemon stage (what `vctp run` starts).
    Costd(costd::cli::Args),
    /// The planner daemon stage (what `vctp run` starts).
    Plannerd(plannerd::cli::Args),
    /// The Foxglove view stage (what `vctp run|demo --foxglove/--record` start):
    /// serves the pipeline's map, cost and routes on a Foxglove WebSocket / MCAP.
    Foxglove(viewer::cli::Args),
    /// A simulated vehicle stage (what `vctp run|demo|stress --vehicle-sim` start):
    /// drives the newest route, publishes vctp/vehicle/pose.
    SimVehicle(plannerd::sim::cli::Args),
}

impl Command {
    /// The stage name and default log filter of a stage subcommand.
    fn stage(&self) -> Option<(&'static str, &'static str)> {
        match self {
            Command::Replayer(_) => Some(("replayer", replayer::cli::DEFAULT_LOG)),
            Command::Mapper(_) => Some(("mapper", mapper::cli::DEFAULT_LOG)),
            Command::Costd(_) => Some(("costd", costd::cli::DEFAULT_LOG)),
            Command::Plannerd(_) => Some(("plannerd", plannerd::cli::DEFAULT_LOG)),
            Command::Foxglove(_) => Some(("foxglove", viewer::cli::DEFAULT_LOG)),
            Command::SimVehicle(_) => Some(("sim-vehicle", plannerd::sim::cli::DEFAULT_LOG)),
            _ => None,
        }
    }
}

/// Restores the default SIGPIPE action, so that `vctp ... | head` ends quietly
/// like any Unix tool instead of panicking in `println!` on a closed pipe. Not for
/// the stage subcommands: a stage whose launcher died writes its last log lines to
/// a broken pipe and must still shut down cleanly (and remove its files).
#[allow(unsafe_code)]
fn default_sigpipe() {
    // SAFETY: called in main right after parsing the arguments, before any thread
    // exists (argument parsing starts none); `signal` with
    // SIG_DFL installs no handler code and touches no Rust state.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stage = cli.command.stage();
    if stage.is_none() {
        default_sigpipe();
    }
    let default_log = stage.map_or("warn", |(_, level)| level);
    stage::init_logging(cli.log.as_deref(), default_log);
    // The launcher passes the filter on to the stages it starts through `VCTP_LOG`,
    // so `vctp --log info run ...` reaches replayer, costd and plannerd too.
    if let Some(log) = &cli.log {
        std::env::set_var(stage::LOG_ENV, log);
    }
    let result: anyhow::Result<()> = match cli.command {
        Command::Run(args) => launcher::cli::run::run(*args).map_err(Into::into),
        Command::Demo(args) => launcher::cli::demo::run(args).map_err(Into::into),
        // `vctp goal --wait` has its own exit codes per outcome class.
        Command::Goal(args) => match launcher::cli::goal::run(&args) {
            Ok(code) => return std::process::ExitCode::from(code),
            Err(e) => Err(e.into()),
        },
        Command::Status(args) => match launcher::cli::status::run(&args) {
            Ok(code) => return std::process::ExitCode::from(code),
            Err(e) => Err(e.into()),
        },
        Command::Watch(args) => launcher::cli::watch::run(&args)
            .map(|_| ())
            .map_err(Into::into),
        Command::Conform(args) => match tools::conform::run(&args) {
            Ok(code) => return std::process::ExitCode::from(code),
            Err(e) => Err(e.into()),
        },
        Command::Stress(args) => tools::stress::run(args),
        Command::Map { command } => offline::map_info::run(command).map_err(Into::into),
        Command::Catalogue(args) => offline::catalogue::run(args).map_err(Into::into),
        Command::Scenario(args) => offline::scenario::run(args).map_err(Into::into),
        Command::Field(args) => offline::field::run(args).map_err(Into::into),
        // `vctp plan` has its own exit codes per outcome class.
        Command::Plan(args) => return tools::plan::main(args),
        Command::Experiments(args) => tools::experiments::run(args),
        Command::Bench { command } => tools::bench::run(command),
        Command::Replayer(args) => replayer::cli::run(args),
        Command::Mapper(args) => mapper::cli::run(args),
        Command::Costd(args) => costd::cli::run(args),
        Command::Plannerd(args) => plannerd::cli::run(args),
        Command::Foxglove(args) => viewer::cli::run(args),
        Command::SimVehicle(args) => plannerd::sim::cli::run(args),
    };
    stage::exit_code(stage.map_or("vctp", |(name, _)| name), result)
}
