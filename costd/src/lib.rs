//! costd: the eight-heading vehicle query field (docs/design.md §4–5).
//!
//! [`Compiler`] turns a [`terrain::TerrainMap`] into a [`QueryField`] for one vehicle,
//! policy and [`Method`] (Table I), and keeps it up to date selectively from the
//! [`terrain::ChangeSet`] of each increment (an example is on [`Compiler`]). Pure
//! library: no IPC, no file I/O.
//!
//! The field's decisions beyond docs/design.md §4 (stored terms, unknown support,
//! inadmissible pairs, missing labels, δ and ρ, slope magnitude, bilinear samples),
//! pinned by tests: docs/design.md §4.1.
//!
//! It may depend on the terrain model and the contract's cost layout (`ipc-types`);
//! the `cli` feature adds clap, anyhow and `stage` for the `costd` program. Never on
//! `mapper` or sensor formats (`.ci/run` checks it); plannerd does not depend on it.

pub mod bounds;
mod clearance;
#[cfg(feature = "cli")]
pub mod cli;
mod compiler;
pub mod daemon;
mod error;
mod kernel;
mod method;
mod params;
pub mod simd;
mod stencil;

pub use compiler::{Compiler, UpdateStats};
pub use error::CostError;
// The field's storage is the terrain model's (`terrain::query_field`), so that the
// planner reads it without depending on costd.
pub use method::{AttitudeTerm, Method, SurfaceQuery};
pub use params::{BodyCostParams, CompilerParams};
pub use simd::SimdLevel;
pub use terrain::{CellRect, QueryField};
