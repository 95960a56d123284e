//! costd: the eight-heading vehicle query field (docs/design.md §4–5).
//!
//! [`Compiler`] turns a [`terrain::TerrainMap`] into a [`QueryField`] for one vehicle,
//! policy and [`Method`] (Table I), and keeps it up to date selectively from the
//! [`terrain::ChangeSet`] of each increment. Pure library: no IPC, no file I/O.
//!
//! ```
//! use costd::{Compiler, Method};
//! use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
//! use terrain::{GridGeometry, Heading, MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};
//!
//! let g = GridGeometry::new(0.0, 0.0, 0.2, 40, 30).unwrap();
//! let mut map = TerrainMap::new(g, 1, MapParams::default()).unwrap();
//! let flat = MapCell { z_support_m: 0.0, z_upper_m: 0.0, confidence: 1.0, surface: 1,
//!     flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED, reserved: 0 };
//! let header = MapIncrementHeader { flags: increment_flags::NEW_MAP, patch_w: 40, patch_h: 30,
//!     ..map.header_template() };
//! let changes = map.apply(&header, &vec![flat; 1200]).unwrap();
//! let mut compiler = Compiler::new(&VehicleParams::default(), &Policy::default(), Method::Vctp,
//!     &SurfaceCatalogue::builtin(), 0.2).unwrap();
//! let mut field = compiler.full(&map).unwrap();
//! assert_eq!(field.k(g.index(20, 15), Heading::new(0)), Some(1.0)); // flat pavement
//! // Later increments: recompute only the affected pairs.
//! let stats = compiler.update(&map, &changes, &mut field).unwrap();
//! assert!(stats.full_rebuild); // a NEW_MAP increment rebuilds everything
//! ```
//!
//! Decisions beyond docs/design.md §4 (documented here, pinned by tests):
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
