//! Parameters of the query-field compiler that are not vehicle or policy values.

use crate::CostError;

/// The RB-TRG-style body cost of the *Body cost + center / contacts* methods
/// (paper Sec. III-E), added to K of admissible pairs with fitted support:
///
/// B = weight · (c_fr + c_lat + c_int) / 3, with each term clipped to [0, 3]:
/// - c_fr = |z̄_front − z̄_rear| / (L · tan α_max): front/rear support variation, where
///   z̄_front (z̄_rear) is the mean over the contacts with p_x > 0 (p_x < 0) of each
///   contact's mean observed patch height;
/// - c_lat = |β| / (β_max / lateral_priority): lateral inclination;
/// - c_int = max(δ, 0) / interference_m: body interference (height departure).
///
/// **[decision]** the three terms are averaged (the paper names them but not how
/// they combine); pairs without fitted support get B = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyCostParams {
    /// Body-cost weight (dimensionless, ≥ 0; the paper sweeps 1, 4, 16).
    pub weight: f64,
    /// Lateral priority (dimensionless, > 0; the paper sweeps 1, 2, 4).
    pub lateral_priority: f64,
    /// Interference normaliser, m (Sec. III-E: 0.30 m).
    pub interference_m: f64,
    /// Clip of each normalised term (Sec. III-E: 3).
    pub term_clip: f64,
}

impl Default for BodyCostParams {
    fn default() -> Self {
        Self {
            weight: 1.0,
            lateral_priority: 1.0,
            interference_m: 0.30,
            term_clip: 3.0,
        }
    }
}

impl BodyCostParams {
    /// Rejects impossible values, naming the field.
    pub fn validate(&self) -> Result<(), CostError> {
        let check = |field: &'static str, v: f64, zero_ok: bool| {
            if v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)) {
                Ok(())
            } else {
                Err(CostError::BodyCost {
                    field,
                    problem: format!(
                        "must be finite and {}, got {v}",
                        if zero_ok { ">= 0" } else { "> 0" }
                    ),
                })
            }
        };
        check("weight", self.weight, true)?;
        check("lateral_priority", self.lateral_priority, false)?;
        check("interference_m", self.interference_m, false)?;
        check("term_clip", self.term_clip, false)
    }
}

/// Tunables of the compiler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompilerParams {
    /// Body cost (used by the body-cost methods only).
    pub body: BodyCostParams,
    /// Tolerance for "centre on the boundary" of the clearance rectangle, m: a cell
    /// whose centre lies within this of the expanded body rectangle counts as inside
    /// (boundary included, robust to rounding of `k · resolution`).
    pub boundary_tolerance_m: f64,
    /// An update whose changed cells exceed this fraction of the grid is done as a
    /// full rebuild (identical result, less bookkeeping).
    pub full_rebuild_fraction: f64,
}

impl Default for CompilerParams {
    fn default() -> Self {
        Self {
            body: BodyCostParams::default(),
            boundary_tolerance_m: 1e-6,
            full_rebuild_fraction: 0.25,
        }
    }
}
