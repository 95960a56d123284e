//! Pre-flight resource bounds of the planner (docs/design.md §11.1).
//!
//! The motion primitives' swept cell sets are built by visiting, at every sample
//! of every primitive, the square of cells around the inflated body rectangle. The
//! work and the transient memory therefore grow with the number of samples (turning
//! radius / sample spacing) times the body's cell footprint (body + d_safe over the
//! resolution, squared). [`check_primitive_work`] estimates both from the inputs
//! *before* anything is allocated and refuses sets beyond the documented limits,
//! naming the inputs and the limit.

use crate::error::PlanError;
use crate::params::PlannerParams;
use terrain::{Heading, VehicleParams};

/// Largest accepted estimate of swept-set candidate entries (before de-duplication)
/// of one primitive set: 24 M entries ≈ 200 MB transient and a few seconds of
/// set-up. The Table II vehicle reaches it at ≈ 0.035 m resolution.
pub const MAX_SWEPT_ENTRIES: f64 = 24.0e6;

/// Largest accepted estimate of cells visited while building the swept sets.
pub const MAX_SWEPT_VISITS: f64 = 400.0e6;

/// The estimate of one primitive set's build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrimitiveWork {
    /// Samples over all primitives.
    pub samples: f64,
    /// Swept-set candidate entries (samples × body cells).
    pub entries: f64,
    /// Cells visited (samples × square around the body).
    pub visits: f64,
}

/// Estimates the build of the primitive set for a vehicle at `resolution_m`.
pub fn primitive_work(
    vehicle: &VehicleParams,
    params: &PlannerParams,
    resolution_m: f64,
) -> PrimitiveWork {
    let res = resolution_m;
    let hl = 0.5 * vehicle.body_length_m + vehicle.d_safe_m;
    let hw = 0.5 * vehicle.body_width_m + vehicle.d_safe_m;
    let rho = hl.hypot(hw);
    let arc_sp = params.arc_spacing_m.max(1e-6);
    let straight_sp = params.straight_spacing_m.max(1e-6);
    // The sweep margin of the swept sets: ds + ρ·Δψ between adjacent samples.
    let margin = arc_sp.max(straight_sp) + rho * arc_sp / vehicle.turning_radius_m.max(1e-6);
    let (ehl, ehw) = (hl + margin, hw + margin);
    // A 45° turn plus tangents of at most a few cells; a straight of one grid step.
    let turn = (vehicle.turning_radius_m * std::f64::consts::FRAC_PI_4 / arc_sp).ceil()
        + 2.0 * (3.0 * res * std::f64::consts::SQRT_2 / straight_sp).ceil()
        + 1.0;
    let straight = (res * std::f64::consts::SQRT_2 / straight_sp).ceil() + 1.0;
    // Per heading and direction: a straight, a left and a right turn.
    let samples = (Heading::COUNT as f64) * 2.0 * (straight + 2.0 * turn);
    let reach = (ehl.hypot(ehw) / res).ceil() + 1.0;
    let square = (2.0 * reach + 1.0).powi(2);
    let body = (2.0 * ehl / res + 1.0) * (2.0 * ehw / res + 1.0);
    PrimitiveWork {
        samples,
        entries: samples * body,
        visits: samples * square,
    }
}

/// Refuses a vehicle/resolution whose primitive set would exceed
/// [`MAX_SWEPT_ENTRIES`] or [`MAX_SWEPT_VISITS`], naming the inputs.
pub(crate) fn check_primitive_work(
    vehicle: &VehicleParams,
    params: &PlannerParams,
    resolution_m: f64,
) -> Result<PrimitiveWork, PlanError> {
    let w = primitive_work(vehicle, params, resolution_m);
    if !(w.entries.is_finite() && w.visits.is_finite())
        || w.entries > MAX_SWEPT_ENTRIES
        || w.visits > MAX_SWEPT_VISITS
    {
        return Err(PlanError::TooLarge(format!(
            "a {} × {} m body with d_safe {} m and turning radius {} m at {} m resolution \
             needs ≈ {:.0} M swept-cell entries and {:.0} M cell visits to build its motion \
             primitives (limits {:.0} M and {:.0} M): use a coarser resolution, a smaller \
             body or clearance, or a smaller turning radius",
            vehicle.body_length_m,
            vehicle.body_width_m,
            vehicle.d_safe_m,
            vehicle.turning_radius_m,
            resolution_m,
            w.entries / 1e6,
            w.visits / 1e6,
            MAX_SWEPT_ENTRIES / 1e6,
            MAX_SWEPT_VISITS / 1e6,
        )));
    }
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_iii_at_the_default_resolution_is_small() {
        let w = primitive_work(&VehicleParams::default(), &PlannerParams::default(), 0.2);
        assert!(w.entries < 2e6, "{w:?}");
    }

    #[test]
    fn tiny_resolution_and_huge_radius_are_refused() {
        let p = PlannerParams::default();
        let v = VehicleParams::default();
        let e = check_primitive_work(&v, &p, 0.01).unwrap_err().to_string();
        assert!(e.contains("0.01 m resolution"), "{e}");
        let mut big = v.clone();
        big.turning_radius_m = 1000.0;
        assert!(check_primitive_work(&big, &p, 0.2).is_err());
        let mut wide = v;
        wide.body_length_m = 49.0;
        wide.body_width_m = 49.0;
        wide.d_safe_m = 49.0;
        assert!(check_primitive_work(&wide, &p, 0.2).is_err());
    }
}
