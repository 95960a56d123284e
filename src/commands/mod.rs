//! Subcommands of the `vctp` command, one module each.

pub mod catalogue;
pub mod scenario;
