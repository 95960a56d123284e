//! Typed errors of the query-field compiler.

use terrain::ConfigError;

/// Why a compiler could not be built or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CostError {
    /// The grid resolution is outside the contract's range (0.01 m to 10 m).
    #[error("grid resolution_m {0} must be between 0.01 and 10 m")]
    InvalidResolution(f32),
    /// The inputs would need more memory or time than the documented limits
    /// (docs/design.md §11.1); the message names the inputs and the limit.
    #[error("inputs too large: {0}")]
    TooLarge(String),
    /// The vehicle parameters are impossible.
    #[error(transparent)]
    Vehicle(#[from] ConfigError),
    /// The policy is impossible (named field).
    #[error("policy: {0}")]
    Policy(String),
    /// The body-cost parameters are impossible.
    #[error("body cost: field `{field}` {problem}")]
    BodyCost {
        /// The offending field.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// The map's resolution differs from the one the compiler was built for.
    #[error("map resolution {map_m} m differs from the compiler's {compiler_m} m")]
    ResolutionMismatch {
        /// The map's resolution, m.
        map_m: f32,
        /// The compiler's resolution, m.
        compiler_m: f32,
    },
    /// An unknown method name.
    #[error("unknown method `{0}` (one of: baseline, no-surface, slope-magnitude, heading-average, center-cell, center-surface, body-center, body-contacts, vctp)")]
    UnknownMethod(String),
    /// An instruction-set level this CPU does not support was requested.
    #[error("SIMD level `{0}` is not available on this CPU (see SimdLevel::available)")]
    SimdUnavailable(&'static str),
    /// An unknown SIMD level name.
    #[error("unknown SIMD level `{0}` (one of: auto, scalar, avx2)")]
    UnknownSimdLevel(String),
}
