//! Typed errors of the planner library.

/// Why a planner could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Vehicle or grid values with which no primitive set can be built.
    #[error("cannot build motion primitives: {0}")]
    Primitives(String),
    /// The inputs would need more memory or time than the documented limits
    /// (docs/design.md §11.1); the message names the inputs and the limit.
    #[error("inputs too large: {0}")]
    TooLarge(String),
    /// The field and the obstruction layer describe different grids.
    #[error("field grid {field} does not match obstruction grid {obstacles}")]
    GeometryMismatch {
        /// The field's grid.
        field: String,
        /// The obstruction layer's grid.
        obstacles: String,
    },
}

/// Why a route could not be assessed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssessError {
    /// The map, the query field and the obstruction layer do not share one grid
    /// (cell indices of one would be read in another).
    #[error("grids differ: map {map}, field {field}, obstructions {obstacles}")]
    GeometryMismatch {
        /// The terrain map's grid.
        map: String,
        /// The query field's grid.
        field: String,
        /// The obstruction layer's grid.
        obstacles: String,
    },
}
