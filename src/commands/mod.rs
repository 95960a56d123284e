//! Subcommands of the `vctp` command, one module each.

pub mod common;
pub mod map_info;
pub mod scenario;
pub mod bench;
pub mod field;
pub mod demo;
pub mod run;
pub mod stress;
pub mod plan;
pub mod bench_plan;
