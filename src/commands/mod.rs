//! Subcommands of the `vctp` command, one module each.
