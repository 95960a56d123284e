//! costd: the eight-heading vehicle query field (SPEC §4–5).
//!
//! [`Compiler`] turns a [`mapper::TerrainMap`] into a [`QueryField`] for one vehicle,
//! policy and [`Method`] (Table IV), and keeps it up to date selectively from the
//! [`mapper::ChangeSet`] of each increment. Pure library: no IPC, no file I/O.
//!
//! Decisions beyond SPEC §4 (documented here, pinned by tests):
//! - Stored F, T, U are the terms the method uses (0 for terms it omits), so
//!   K = 1 + w_a·F + w_s·T + w_u·U (+ body cost B for the body-cost methods, which is
//!   not stored separately). Unknown support: F = T = 0, and U = 1 for methods with
//!   a surface term (U = 0 for methods without one).
//! - Inadmissible pairs keep their F, T, U, pitch, roll, ρ, δ; only K is +∞.
//! - A surface label is missing (γ = 0, c = 0) when the cell's surface is not
//!   observed, the contact lies outside the grid, or the ID is not in the catalogue.
//! - δ is 0 when no body sample is observed; ρ over observed contact samples.
//!   Pitch, roll, ρ and δ are 0 for pairs without fitted support.
//! - Slope magnitude uses heading 0's plane, or the first fitted heading's when
//!   heading 0 is not fitted; heading average averages F over the fitted headings.
//! - A bilinear sample is unobserved when any corner is; unobserved heights are
//!   NaN in the map, so a non-finite blend is read as unobserved.

mod clearance;
mod compiler;
pub mod daemon;
mod error;
pub mod field;
mod kernel;
mod method;
mod params;
mod stencil;

pub use compiler::{Compiler, UpdateStats};
pub use error::CostError;
pub use field::{CellRect, QueryField};
pub use method::{AttitudeTerm, Method, SurfaceQuery};
pub use params::{BodyCostParams, CompilerParams};
