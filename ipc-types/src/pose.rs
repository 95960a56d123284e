//! The vehicle's pose: whatever localises the vehicle (a localiser, the simulated
//! vehicle `vctp sim-vehicle`) → plannerd and any client on `vctp/vehicle/pose`.
//! A fixed-size payload without user header, like [`crate::GoalRequest`]: the header
//! fields live in the payload itself (docs/ipc.md §4.9).

use iceoryx2::prelude::ZeroCopySend;

use crate::check::HeaderError;
use crate::codes::wire_enum;
use crate::header::wire_header;
use crate::PROTOCOL_VERSION;

/// Bits of [`VehiclePose::flags`]. None are defined in protocol v1 (must be 0).
pub mod pose_flags {
    /// All bits defined by protocol v1.
    pub const ALL: u32 = 0;
}

wire_enum! {
    /// Direction of travel ([`VehiclePose::direction`]). Codes are stable (i8).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum Direction: i8 {
        /// Driving backwards (the body's −x).
        Reverse = -1,
        /// Standing still (speed 0).
        Stopped = 0,
        /// Driving forwards (the body's +x).
        Forward = 1,
    }
}

wire_enum! {
    /// How far the localiser trusts the pose ([`VehiclePose::quality`]). Codes are stable (u8).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
    pub enum PoseQuality: u8 {
        /// The localiser has no fix: consumers must not use the pose (plannerd treats it
        /// like no pose at all).
        Invalid = 0,
        /// Usable but degraded (e.g. dead reckoning); `sigma_xy_m` says how much.
        Degraded = 1,
        /// A good fix.
        Good = 2,
    }
}

wire_header!(
    stamp,
    /// The vehicle's pose in the map frame (80 bytes, little-endian): the stamp prefix
    /// ([`crate::header`]) with `flags` = [`pose_flags`] (0 in v1), `stamp_ns` the time
    /// of the pose measurement in map time and `sent_ns` the send time plannerd judges
    /// a pose's age by.
    #[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
    #[type_name("vctp.VehiclePose.v1")]
    pub struct VehiclePose {
        /// Map the pose refers to; 0 = the current map. Offset 32.
        pub map_id: u64,
        /// x of the body centre (the vehicle model's body-frame origin, the point
        /// routes are planned for), m (map frame, east). Offset 40.
        pub x_m: f64,
        /// y, m (map frame, north). Offset 48.
        pub y_m: f64,
        /// Body heading ψ, rad (0 = +x, counter-clockwise). Offset 56.
        pub psi_rad: f64,
        /// Speed magnitude, m/s (≥ 0). Offset 64.
        pub speed_mps: f32,
        /// [`Direction`] code: +1 forward, −1 reverse, 0 stopped. Offset 68.
        pub direction: i8,
        /// [`PoseQuality`] code. Offset 69.
        pub quality: u8,
        /// Reserved, 0. Offset 70.
        pub reserved: u16,
        /// Position standard deviation (1σ, isotropic), m; 0 = not given. Offset 72.
        pub sigma_xy_m: f32,
        /// Heading standard deviation (1σ), rad; 0 = not given. Offset 76.
        pub sigma_psi_rad: f32,
    }
);

impl VehiclePose {
    /// Encoded size in bytes.
    pub const SIZE: usize = 80;

    /// A good-quality pose at (`x_m`, `y_m`, `psi_rad`) moving at `speed_mps` in
    /// `direction`; the publisher fills in the version and stamps.
    pub fn new(x_m: f64, y_m: f64, psi_rad: f64, speed_mps: f32, direction: Direction) -> Self {
        Self {
            x_m,
            y_m,
            psi_rad,
            speed_mps,
            direction: direction.code(),
            quality: PoseQuality::Good.code(),
            ..Self::default()
        }
    }

    /// Checks a received pose: version, flags, finite coordinates within
    /// ±[`crate::bounds::MAX_COORD_M`], a finite non-negative speed and
    /// non-negative sigmas, known direction and quality codes.
    pub fn check(&self) -> Result<(), HeaderError> {
        if self.schema_version != PROTOCOL_VERSION {
            return Err(HeaderError::SchemaVersion {
                found: self.schema_version,
                expected: PROTOCOL_VERSION,
            });
        }
        if self.flags & !pose_flags::ALL != 0 {
            return Err(HeaderError::UnknownFlags {
                flags: self.flags,
                known: pose_flags::ALL,
            });
        }
        let max = crate::bounds::MAX_COORD_M;
        for (name, v) in [("x_m", self.x_m), ("y_m", self.y_m)] {
            if !v.is_finite() || v.abs() > max {
                return Err(HeaderError::Geometry(format!(
                    "pose {name} = {v} must be finite and within ±{max} m"
                )));
            }
        }
        if !self.psi_rad.is_finite() || self.psi_rad.abs() > 64.0 {
            return Err(HeaderError::Geometry(format!(
                "pose psi_rad = {} must be finite and within ±64 rad",
                self.psi_rad
            )));
        }
        for (name, v) in [
            ("speed_mps", self.speed_mps),
            ("sigma_xy_m", self.sigma_xy_m),
            ("sigma_psi_rad", self.sigma_psi_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(HeaderError::Geometry(format!(
                    "pose {name} = {v} must be finite and ≥ 0"
                )));
            }
        }
        if Direction::from_code(self.direction).is_none() {
            return Err(HeaderError::UnknownCode {
                field: "direction",
                code: self.direction as u8 as u32,
            });
        }
        if PoseQuality::from_code(self.quality).is_none() {
            return Err(HeaderError::UnknownCode {
                field: "quality",
                code: u32::from(self.quality),
            });
        }
        Ok(())
    }

    /// Whether a consumer may use it (quality not [`PoseQuality::Invalid`]).
    pub fn is_usable(&self) -> bool {
        self.quality != PoseQuality::Invalid.code()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_pose_stamped_with_the_version_checks() {
        let mut p = VehiclePose::new(1.0, 2.0, 0.5, 1.5, Direction::Forward);
        assert!(p.check().is_err(), "version 0 is refused");
        p.schema_version = PROTOCOL_VERSION;
        assert_eq!(p.check(), Ok(()));
        assert!(p.is_usable());
    }

    #[test]
    fn bad_fields_are_refused() {
        let good = VehiclePose {
            schema_version: PROTOCOL_VERSION,
            ..VehiclePose::new(1.0, 2.0, 0.5, 1.5, Direction::Reverse)
        };
        let bad = [
            VehiclePose { flags: 1, ..good },
            VehiclePose {
                x_m: f64::NAN,
                ..good
            },
            VehiclePose { y_m: 1e9, ..good },
            VehiclePose {
                psi_rad: f64::INFINITY,
                ..good
            },
            VehiclePose {
                speed_mps: -1.0,
                ..good
            },
            VehiclePose {
                sigma_xy_m: f32::NAN,
                ..good
            },
            VehiclePose {
                direction: 2,
                ..good
            },
            VehiclePose { quality: 3, ..good },
        ];
        for p in bad {
            assert!(p.check().is_err(), "{p:?}");
        }
        let lost = VehiclePose {
            quality: PoseQuality::Invalid.code(),
            ..good
        };
        assert_eq!(lost.check(), Ok(()));
        assert!(!lost.is_usable());
    }
}
