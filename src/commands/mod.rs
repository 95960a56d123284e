//! Subcommands of the `vctp` command, one module each.

pub mod bench;
pub mod bench_field;
pub mod bench_fusion;
pub mod bench_fusion_live;
pub mod bench_plan;
pub mod bench_plan_bank;
pub mod bench_scale;
pub mod catalogue;
pub mod experiments;
pub mod plan;
pub mod scenario;
pub mod stress;
