//! Start-up shared by the stage programs (`replayer`, `costd`, `plannerd`, `mapper`) and the
//! `vctp` command that also runs them as subcommands (`vctp costd …`): one log
//! set-up with a per-stage default filter, and one way to turn a stage's result
//! into an exit code.
//!
//! Signals need nothing here: iceoryx2 turns SIGINT/SIGTERM into a termination
//! request that every stage's WaitSet reports (`transport::Wake::Terminate`).

use clap::{Arg, ArgAction, Args, Command, FromArgMatches};
use std::fmt::Display;
use std::process::ExitCode;

/// The environment variable that carries the log filter to every stage.
pub const LOG_ENV: &str = "VCTP_LOG";

/// Installs the `tracing` subscriber (stderr) with `filter` (EnvFilter syntax),
/// or `default_filter` when `filter` is `None`. An unparsable filter falls back to
/// `default_filter`, with a warning naming it.
pub fn init_logging(filter: Option<&str>, default_filter: &str) {
    let wanted = filter.unwrap_or(default_filter);
    let (env_filter, refused) = match tracing_subscriber::EnvFilter::try_new(wanted) {
        Ok(f) => (f, false),
        Err(_) => (tracing_subscriber::EnvFilter::new(default_filter), true),
    };
    // A second call (a test harness, a host program) keeps the first subscriber.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(env_filter)
        .with_writer(std::io::stderr)
        // Colour only on a terminal: logs written to files stay plain text.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        // After a launcher's death stderr is a broken pipe: a failed log write
        // must not panic the stage in the middle of its clean shutdown.
        .log_internal_errors(false)
        .try_init();
    if refused {
        tracing::warn!(
            "log filter `{wanted}` is not valid EnvFilter syntax; using `{default_filter}`"
        );
    }
}

/// Exit code of a stage: success, or the error printed as `NAME: error: …` (with
/// its causes) and failure.
pub fn exit_code<E: Display>(name: &str, result: Result<(), E>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// The whole `main` of a stage program: parses the stage's flags `A` plus
/// `--log FILTER` (env [`LOG_ENV`], default `default_log`), sets up logging and
/// runs `run`. `vctp NAME …` parses the same `A` and calls the same `run`.
pub fn main<A, E, F>(name: &'static str, about: &'static str, default_log: &str, run: F) -> ExitCode
where
    A: Args + FromArgMatches,
    E: Display,
    F: FnOnce(A) -> Result<(), E>,
{
    let cmd = A::augment_args(
        Command::new(name)
            .version(env!("CARGO_PKG_VERSION"))
            .about(about),
    )
    .arg(
        Arg::new("log")
            .long("log")
            .env(LOG_ENV)
            .action(ArgAction::Set)
            .help(format!(
                "Log filter (tracing EnvFilter syntax), e.g. `info` or `{name}=debug` [default: {default_log}]"
            )),
    );
    let matches = cmd.get_matches();
    let args = match A::from_arg_matches(&matches) {
        Ok(a) => a,
        Err(e) => e.exit(),
    };
    init_logging(
        matches.get_one::<String>("log").map(String::as_str),
        default_log,
    );
    exit_code(name, run(args))
}
