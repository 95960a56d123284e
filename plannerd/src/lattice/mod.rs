//! The vehicle-state lattice: motion primitives, the exact-endpoint connections and
//! the (x, y, ψ, d) search.

mod candidate;
pub(crate) mod connect;
mod fine_step;
pub(crate) mod primitives;
pub(crate) mod rejoin;
pub(crate) mod search;
mod shortcut;

pub(crate) use connect::{connect_point, connect_pose, ConnSample};
pub use connect::{Connector, Piece};
pub use primitives::{Direction, Primitive, PrimitiveParams, PrimitiveSet, Shape};
pub(crate) use search::{search, SearchInputs, SearchStop, Workspace};
