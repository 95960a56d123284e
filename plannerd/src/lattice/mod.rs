//! The vehicle-state lattice: motion primitives, the exact-endpoint connections and
//! the (x, y, ψ, d) search.

pub mod connect;
pub mod primitives;
pub mod rejoin;
pub mod search;
mod shortcut;

pub use connect::{connect_point, connect_pose, ConnPose, ConnSample, Connector, Piece};
pub use primitives::{Direction, Primitive, PrimitiveParams, PrimitiveSet, Shape};
pub use search::{search, SearchInputs, SearchResult, SearchStop, Workspace};
