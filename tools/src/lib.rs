//! The tooling of `vctp`: offline planning with its report and figure (`vctp plan`),
//! the paper's simulation studies (`vctp experiments`), the benchmarks (`vctp
//! bench`), the end-to-end stress test through the real processes (`vctp stress`)
//! and the figures they draw (`plot`, PNG through plotters with an embedded font).
//! Each command is its clap `Args` and a `run`; `vctp` parses and calls them.
//!
//! It may depend on every library of the workspace, the launcher (the stress test
//! and `bench fusion --live` start the stages) and `offline` (recordings, the
//! field); nothing depends on it but the `vctp` binary. Linking it installs the
//! counting global allocator of `alloc_count` (`vctp bench scale` reads it).
//! Errors: each command's `run` is a command body called only by `vctp` and returns
//! `anyhow::Result` (the binary prints the chain); [`conform::check`], the one entry
//! point meant for other callers, returns the typed `ConformError`, the figures a
//! typed `PlotError`, and the shared pipeline underneath is `offline::pipeline`'s.

pub mod alloc_count;
pub mod bench;
mod bench_field;
mod bench_fusion;
mod bench_fusion_live;
mod bench_ipc;
mod bench_plan;
mod bench_plan_bank;
mod bench_scale;
pub mod conform;
pub mod experiments;
pub mod plan;
mod plot;
pub mod stress;
