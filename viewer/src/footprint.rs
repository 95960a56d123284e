//! The vehicle's footprint in the map frame (pure): the body rectangle of the
//! vehicle model (body frame x forward, y left, origin at the body centre;
//! docs/design.md §3) placed at a pose, optionally grown by a margin (the safe
//! clearance d_safe gives the rectangle costd's clearance check uses).

use terrain::VehicleParams;

/// A planar pose in the map frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarPose {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// Heading ψ, rad (0 = +x, counter-clockwise).
    pub psi_rad: f64,
}

/// The body rectangle of `vehicle` at `pose`, grown by `margin_m` on every side:
/// four corners counter-clockwise, starting front-left.
pub fn footprint(vehicle: &VehicleParams, pose: PlanarPose, margin_m: f64) -> [(f64, f64); 4] {
    let hl = 0.5 * vehicle.body_length_m + margin_m;
    let hw = 0.5 * vehicle.body_width_m + margin_m;
    let (s, c) = pose.psi_rad.sin_cos();
    let to_map = |bx: f64, by: f64| (pose.x_m + c * bx - s * by, pose.y_m + s * bx + c * by);
    [
        to_map(hl, hw),
        to_map(-hl, hw),
        to_map(-hl, -hw),
        to_map(hl, -hw),
    ]
}

/// The wheel contacts of `vehicle` at `pose`, in the map frame.
pub fn contacts(vehicle: &VehicleParams, pose: PlanarPose) -> Vec<(f64, f64)> {
    let (s, c) = pose.psi_rad.sin_cos();
    vehicle
        .contacts
        .iter()
        .map(|k| {
            (
                pose.x_m + c * k.x_m - s * k.y_m,
                pose.y_m + s * k.x_m + c * k.y_m,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9
    }

    #[test]
    fn the_footprint_is_the_body_rectangle_at_the_pose() {
        let v = VehicleParams::default();
        let at_origin = PlanarPose {
            x_m: 0.0,
            y_m: 0.0,
            psi_rad: 0.0,
        };
        let f = footprint(&v, at_origin, 0.0);
        assert!(
            close(f[0], (1.2, 0.7)) && close(f[2], (-1.2, -0.7)),
            "{f:?}"
        );
        // Facing +y (90°): the front is +y, the left side is −x.
        let up = PlanarPose {
            x_m: 5.0,
            y_m: 12.0,
            psi_rad: std::f64::consts::FRAC_PI_2,
        };
        let f = footprint(&v, up, 1.0);
        assert!(close(f[0], (5.0 - 1.7, 12.0 + 2.2)), "{f:?}");
        assert!(close(f[3], (5.0 + 1.7, 12.0 + 2.2)), "{f:?}");
        let c = contacts(&v, up);
        assert!(close(c[0], (5.0 - 0.6, 12.0 + 0.96)), "{c:?}");
    }

    proptest! {
        #[test]
        fn the_footprint_keeps_its_size_and_centre(
            x in -1e3f64..1e3, y in -1e3f64..1e3, psi in -7.0f64..7.0, margin in 0.0f64..3.0
        ) {
            let v = VehicleParams::default();
            let f = footprint(&v, PlanarPose { x_m: x, y_m: y, psi_rad: psi }, margin);
            let d = |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
            prop_assert!((d(f[0], f[1]) - (v.body_length_m + 2.0 * margin)).abs() < 1e-6);
            prop_assert!((d(f[1], f[2]) - (v.body_width_m + 2.0 * margin)).abs() < 1e-6);
            let cx = f.iter().map(|p| p.0).sum::<f64>() / 4.0;
            let cy = f.iter().map(|p| p.1).sum::<f64>() / 4.0;
            prop_assert!((cx - x).abs() < 1e-6 && (cy - y).abs() < 1e-6);
            // Counter-clockwise: positive signed area.
            let area: f64 = (0..4).map(|i| {
                let (a, b) = (f[i], f[(i + 1) % 4]);
                a.0 * b.1 - b.0 * a.1
            }).sum::<f64>() / 2.0;
            prop_assert!(area > 0.0);
        }
    }
}
