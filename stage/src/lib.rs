//! Start-up of the VCTP stage programs (`costd`, `plannerd`, `replayer`, `mapper`)
//! and of the `vctp` command that also runs them as subcommands: the command-line
//! pieces they share. A runtime layer above the libraries: it may depend on the
//! terrain model (to load the files its flags name), clap and the logging set-up,
//! and nothing may depend on it but programs and their command-line modules — the
//! contract (`ipc-types`) and the algorithm libraries stay free of clap.

mod config_args;
mod start;

pub use config_args::{ConfigArgs, Configs};
pub use start::{exit_code, init_logging, main, LOG_ENV};
