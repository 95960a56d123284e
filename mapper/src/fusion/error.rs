//! Typed errors of fusion.

use terrain::MapError;

/// Why fusion refused its set-up or a batch. Every variant names what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FusionError {
    /// A parameter is out of range.
    #[error("fusion parameter {field} = {value} is invalid (expected {expected})")]
    InvalidParam {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
    /// The grid or a produced increment was refused by the map model.
    #[error("fusion map: {0}")]
    Map(#[from] MapError),
}
