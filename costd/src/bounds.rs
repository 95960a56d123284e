//! Pre-flight resource bounds of the query-field compiler (docs/design.md §11.1).
//!
//! Each heading's clearance stencil is found by visiting the square of cells
//! around the body rectangle expanded by d_safe, and every compiled cell then walks
//! the stencil's rows; both grow with (body + 2·d_safe) / resolution.
//! [`check_stencil`] estimates that square from the inputs before anything is
//! allocated and refuses it beyond [`MAX_STENCIL_REACH_CELLS`].

use crate::error::CostError;
use terrain::VehicleParams;

/// Largest accepted reach of a clearance stencil, cells (half the side of the
/// visited square): 1000 cells, i.e. 8 × 2001² ≈ 32 M cell visits for the eight
/// headings' stencils. The Table II vehicle stays under it down to the smallest
/// contract resolution (0.01 m: 279 cells).
pub const MAX_STENCIL_REACH_CELLS: f64 = 1000.0;

/// The reach (cells) of the clearance stencil of `vehicle` at `resolution_m`.
pub fn stencil_reach_cells(vehicle: &VehicleParams, resolution_m: f64) -> f64 {
    let ex = vehicle.body_length_m / 2.0 + vehicle.d_safe_m;
    let ey = vehicle.body_width_m / 2.0 + vehicle.d_safe_m;
    (ex.hypot(ey) / resolution_m).ceil() + 1.0
}

/// Refuses a vehicle/resolution whose stencils would exceed
/// [`MAX_STENCIL_REACH_CELLS`], naming the inputs and the limit.
pub fn check_stencil(vehicle: &VehicleParams, resolution_m: f64) -> Result<(), CostError> {
    let reach = stencil_reach_cells(vehicle, resolution_m);
    if reach.is_finite() && reach <= MAX_STENCIL_REACH_CELLS {
        return Ok(());
    }
    Err(CostError::TooLarge(format!(
        "a {} × {} m body with d_safe {} m at {} m resolution reaches {reach} cells from \
         its centre (limit {MAX_STENCIL_REACH_CELLS}): use a coarser resolution or a \
         smaller body or clearance",
        vehicle.body_length_m, vehicle.body_width_m, vehicle.d_safe_m, resolution_m
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_iii_fits_at_every_contract_resolution() {
        let v = VehicleParams::default();
        assert!(check_stencil(&v, 0.01).is_ok());
        assert_eq!(stencil_reach_cells(&v, 0.01), 280.0);
    }

    #[test]
    fn huge_bodies_are_refused_by_name() {
        let v = VehicleParams {
            body_length_m: 49.0,
            body_width_m: 49.0,
            d_safe_m: 49.0,
            ..VehicleParams::default()
        };
        let e = check_stencil(&v, 0.05).unwrap_err().to_string();
        assert!(e.contains("49 × 49 m body"), "{e}");
    }
}
