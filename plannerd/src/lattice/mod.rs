//! The vehicle-state lattice: motion primitives and the (x, y, ψ, d) search.

pub mod primitives;
pub mod search;

pub use primitives::{Direction, Primitive, PrimitiveParams, PrimitiveSet, Shape};
pub use search::{search, SearchInputs, SearchResult, SearchStop, Workspace};
