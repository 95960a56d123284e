//! Typed errors of the planner library.

/// Why a planner could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Vehicle or grid values with which no primitive set can be built.
    #[error("cannot build motion primitives: {0}")]
    Primitives(String),
    /// The field and the obstruction layer describe different grids.
    #[error("field grid {field} does not match obstruction grid {obstacles}")]
    GeometryMismatch {
        /// The field's grid.
        field: String,
        /// The obstruction layer's grid.
        obstacles: String,
    },
}
