//! The offline commands of `vctp`, on files and in one process: map recordings made
//! from a LAS/LAZ survey, a DEM, a ROS 2 bag (`vctp map from-las|from-dem|from-bag`)
//! or a simulation scenario (`vctp scenario`); their inspection (`vctp map info`);
//! the surface catalogue for a vehicle (`vctp catalogue`); the query field of a
//! recording and the selective-update check (`vctp field`); the pieces they share
//! (replaying a recording into its final map, refusing to overwrite an input); and
//! the one offline compile-the-field → plan → assess pipeline ([`pipeline`]) that
//! `vctp plan`, the experiments, the benchmarks and the tests' references use. Each
//! command is its clap `Args` and a `run`; `vctp` parses and calls them.
//!
//! It may depend on the libraries (`terrain`, `mapper`, `costd`, `plannerd`), the
//! contract and `stage` (shared flags), clap and thiserror: each command returns
//! a typed [`CommandError`] whose messages name the input; not on the launcher, the tools or any
//! process supervision. The tools and the launcher depend on it.

pub mod catalogue;
pub mod common;
mod error;
pub mod field;
pub mod map_from_bag;
pub mod map_from_dem;
pub mod map_from_las;
pub mod map_info;
pub mod map_output;
pub mod pipeline;
pub mod plan_field;
pub mod scenario;

pub use error::CommandError;
